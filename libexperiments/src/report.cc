// WriteReport: reads the job records back and writes the report's files, each from the typed
// records and their grouping (report_model.h).
#include "stereoloop/experiments/report.h"

#include <cmath>
#include <utility>

#include "report_model.h"
#include "stereoloop/error.h"
#include "stereoloop/experiments/plot.h"
#include "stereoloop/io.h"
#include "stereoloop/registry.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

using report::NumberOrNull;

using report::ReportCounts;
using report::ReportModel;


// The records of the matrix's jobs that `jobs_dir` holds, in matrix order. A missing record, or
// one of other inputs (an earlier matrix's), is no record; an unreadable or malformed one is
// none either and gets a warning.
std::vector<JobRecord> ReadRecords(const Json& matrix, const fs::path& jobs_dir,
                                   ReportCounts* counts, std::vector<std::string>* warnings) {
  std::vector<JobRecord> records;
  for (const auto& job : matrix.at("jobs")) {
    ++counts->jobs;
    const fs::path path = jobs_dir / (job.at("id").get<std::string>() + ".json");
    if (!fs::is_regular_file(path)) continue;
    try {
      JobRecord record = ReadJobRecordFile(path);
      if (record.inputs != job.at("inputs")) continue;
      ++counts->present;
      if (!record.ok) ++counts->failed;
      records.push_back(std::move(record));
    } catch (const Error& e) {
      warnings->push_back(std::string("skipped a job record: ") + e.what());
    }
  }
  return records;
}

// The judgement of a tuning job against OpenCV's and ROS's defaults, where they were measured.
Json VersusDefaults(const ReportModel& model, const report::LoopComparison& c) {
  Json vs = Json::object();
  const auto add = [&](const char* name, double def) {
    if (!std::isfinite(def)) return;
    vs[name] = {
        {"value", def},
        {"improvement", std::isfinite(c.gt) ? Json(model.BetterBy(c.gt, def)) : Json(nullptr)}};
  };
  add("opencv-default", c.opencv);
  add("ros-default", c.ros);
  return vs;
}

std::string ResultsJsonl(const ReportModel& model) {
  std::string jsonl;
  for (const auto& r : model.records) jsonl += report::ResultsLine(model, r).dump() + "\n";
  return jsonl;
}

// Draws the plots of plot_data.json (`data`) that have something to show.
void DrawPlots(const Json& data, const fs::path& data_path, const fs::path& out_dir,
               ReportStats* stats) {
  const std::vector<std::pair<std::string, std::string>> plots = {
      {"per_scene", "per_scene.png"},
      {"convergence", "convergence.png"},
      {"io_curves", "io_curves.png"},
      {"pareto", "pareto.png"}};
  for (const auto& [kind, file] : plots) {
    if ((kind == "io_curves" || kind == "pareto") && data.at("oracles").empty()) continue;
    if (kind == "convergence" && data.at("convergence").empty()) continue;
    const std::string why = RunPlot("compare_" + kind, data_path, out_dir / file);
    if (why.empty()) {
      stats->written.push_back(file);
    } else {
      stats->warnings.push_back("no " + file + ": " + why);
    }
  }
}

}  // namespace

namespace report {

Json ResultsLine(const ReportModel& model, const JobRecord& r) {
  Json line = r.ToJson();
  line.erase("trace");
  line.erase("grid");
  if (!r.ok || r.kind == JobKind::kBaseline) return line;
  if (r.kind == JobKind::kOracle) {
    line["gt"] = r.BestMetric(model.metric);  // NaN is written as null.
    return line;
  }
  const LoopComparison c = CompareLoop(model, r);
  line["gt"] = NumberOrNull(c.gt);
  line["vs_default"] = VersusDefaults(model, c);
  line["oracle"] = NumberOrNull(c.oracle);
  line["gap_to_oracle"] = std::isfinite(c.gt) && std::isfinite(c.oracle)
                              ? Json(model.BetterBy(c.oracle, c.gt))
                              : Json(nullptr);
  return line;
}

}  // namespace report

ReportStats WriteReport(const Json& matrix, const fs::path& jobs_dir, const fs::path& out_dir,
                        const ReportOptions& options) {
  ReportStats stats;
  ReportCounts counts;
  std::vector<JobRecord> records = ReadRecords(matrix, jobs_dir, &counts, &stats.warnings);
  stats.jobs = counts.jobs;
  stats.present = counts.present;
  stats.failed = counts.failed;
  const std::string metric = matrix.at("report_metric");
  const ReportModel model = report::MakeReportModel(
      std::move(records), metric, MetricRegistry::Instance().Create(metric)->Info().direction);
  const report::Grouping grouping = report::GroupRecords(model);
  stats.rows = report::SummaryRows(model, grouping);

  WriteTextAtomically(out_dir / "results.jsonl", ResultsJsonl(model));
  stats.written.push_back("results.jsonl");
  WriteTextAtomically(out_dir / "summary.csv", report::SummaryCsv(stats.rows));
  stats.written.push_back("summary.csv");
  WriteTextAtomically(out_dir / "summary.md",
                      report::SummaryMarkdown(matrix, model, grouping, stats.rows, counts));
  stats.written.push_back("summary.md");
  if (!options.plots) return stats;

  const Json data = report::PlotData(matrix, model, grouping);
  const fs::path data_path = out_dir / "plot_data.json";
  WriteTextAtomically(data_path, data.dump());
  stats.written.push_back("plot_data.json");
  DrawPlots(data, data_path, out_dir, &stats);
  return stats;
}

}  // namespace stereoloop::experiments
