// summary.md: the experiment's tables for people, section by section.
#include <cmath>
#include <cstdio>

#include "report_model.h"

namespace stereoloop::experiments::report {

namespace {

// Failed jobs listed by name; the rest are in results.jsonl.
constexpr int kMaxListedFailures = 20;

std::string Md(double v, int decimals = 2) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string Percent(int wins, int n) {
  if (n == 0) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f %% (%d/%d)", 100.0 * wins / n, wins, n);
  return buf;
}

std::string Better(Direction direction) {
  return direction == Direction::kMinimize ? "lower" : "higher";
}

std::string Header(const Json& matrix, const ReportModel& model, const ReportCounts& counts) {
  return "# " + matrix.at("name").get<std::string>() + "\n\n" + "Experiment file `" +
         matrix.at("file").get<std::string>() + "`; ground-truth metric `" + model.metric + "` (" +
         Better(model.direction) + " is better) at each job's best point. " +
         std::to_string(counts.present) + " of " + std::to_string(counts.jobs) +
         " jobs have a record" +
         (counts.failed > 0 ? ", " + std::to_string(counts.failed) + " failed" : "") + ".\n\n";
}

std::string MarkdownGroupRow(const SummaryRow& r) {
  return "| " + r.matcher + " | " + r.actuators + " | " + r.objective + " | " + r.controller +
         " | " + std::to_string(r.jobs) +
         (r.failed ? " (" + std::to_string(r.failed) + " failed)" : "") + " | " + Md(r.mean) +
         " | " + Md(r.median) + " | " + Percent(r.wins_vs_opencv, r.compared_vs_opencv) + " | " +
         Percent(r.wins_vs_ros, r.compared_vs_ros) + " | " + Md(r.mean_improvement_vs_opencv) +
         " | " + Md(r.mean_gap_to_oracle) + " | " +
         Percent(r.denser_vs_opencv, r.compared_density) + " | " + Md(r.mean_evaluations, 1) +
         " | " + Md(r.mean_wall_seconds, 2) + " |\n";
}

std::string GroupTable(const ReportModel& model, const std::vector<SummaryRow>& rows) {
  const std::string better = Better(model.direction);
  std::string md =
      "## Per controller and objective\n\n"
      "Win rate: share of jobs whose " +
      model.metric + " is strictly " + better + " than the " +
      "default's on the same scene. Improvement: how much better than the default (positive " +
      "= better). Gap to oracle: how much worse than the GT oracle's best over the same search " +
      "space (0 = as good). Denser: share of jobs whose pick has more gt-density than "
      "OpenCV's default without a higher gt-err-2 (more of the image filled, no more "
      "outliers).\n\n"
      "| matcher | actuators | objective | controller | jobs | mean | median | win vs OpenCV "
      "| win vs ROS | impr. vs OpenCV | gap to oracle | denser vs OpenCV | evaluations "
      "| time [s] |\n"
      "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows) {
    if (r.kind == SummaryRowKind::kTuning) md += MarkdownGroupRow(r);
  }
  return md;
}

std::string SeriesTable(const std::vector<SummaryRow>& rows) {
  std::string md =
      "\n## Baselines\n\n| baseline | scenes | mean | median |\n|---|---:|---:|---:|\n";
  for (const auto& r : rows) {
    if (r.kind == SummaryRowKind::kTuning) continue;
    md += "| " + r.controller + " | " + std::to_string(r.scenes) + " | " + Md(r.mean) + " | " +
          Md(r.median) + " |\n";
  }
  return md;
}

// The mean of a scene's values, "–" without any.
std::string SceneCell(const PerScene& per_scene, const std::string& scene) {
  const auto it = per_scene.find(scene);
  return " " + (it == per_scene.end() ? std::string("–") : Md(Mean(it->second))) + " |";
}

std::string PerSceneTable(const Json& matrix, const ReportModel& model, const Grouping& grouping) {
  std::string md =
      "\n## Per scene (" + model.metric + ", mean over seeds and set-ups)\n\n| scene |";
  for (const auto& [name, series] : grouping.series) md += " " + name + " |";
  for (const auto& g : grouping.groups) md += " " + GroupLabel(grouping, g) + " |";
  md += "\n|---|";
  for (std::size_t i = 0; i < grouping.series.size() + grouping.groups.size(); ++i) md += "---:|";
  md += "\n";
  for (const auto& scene : matrix.at("scenes")) {
    const std::string s = scene.get<std::string>();
    md += "| " + s + " |";
    for (const auto& [name, series] : grouping.series) md += SceneCell(series.per_scene, s);
    for (const auto& g : grouping.groups) md += SceneCell(g.per_scene, s);
    md += "\n";
  }
  return md;
}

std::string FailedJobs(const ReportModel& model) {
  std::string md;
  int listed = 0;
  for (const auto& r : model.records) {
    if (r.ok) continue;
    if (listed++ == 0) md += "\n## Failed jobs\n\n";
    if (listed > kMaxListedFailures) break;
    md += "- `" + r.id + "` (" + r.labels.scene + "): " + r.error + "\n";
  }
  return md;
}

std::string MissingRecords(const ReportCounts& counts) {
  if (counts.present >= counts.jobs) return "";
  return "\n" + std::to_string(counts.jobs - counts.present) +
         " jobs have no record yet (a shard of the experiment, or an interrupted run: rerun "
         "the same command to finish, or merge the shards with --merge).\n";
}

}  // namespace

std::string SummaryMarkdown(const Json& matrix, const ReportModel& model, const Grouping& grouping,
                            const std::vector<SummaryRow>& rows, const ReportCounts& counts) {
  return Header(matrix, model, counts) + GroupTable(model, rows) + SeriesTable(rows) +
         PerSceneTable(matrix, model, grouping) + FailedJobs(model) + MissingRecords(counts);
}

}  // namespace stereoloop::experiments::report
