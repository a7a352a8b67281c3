#include "stereoloop/experiments/report_summary.h"

#include <cmath>

#include "report_model.h"
#include "stereoloop/experiments/csv.h"

namespace stereoloop::experiments {

namespace {

using report::NumberOrNull;

double Rate(int wins, int n) { return n == 0 ? SummaryRow::kNone : static_cast<double>(wins) / n; }

SummaryRow GroupRow(const report::Group& g, const std::string& metric) {
  SummaryRow row;
  row.kind = SummaryRowKind::kTuning;
  row.matcher = g.matcher;
  row.actuators = g.actuators;
  row.objective = g.objective;
  row.controller = g.controller;
  row.jobs = g.jobs;
  row.failed = g.failed;
  row.metric = metric;
  row.mean = report::Mean(g.gt);
  row.median = report::Median(g.gt);
  row.win_rate_vs_opencv = Rate(g.wins_opencv, g.compared_opencv);
  row.win_rate_vs_ros = Rate(g.wins_ros, g.compared_ros);
  row.mean_improvement_vs_opencv = report::Mean(g.vs_opencv);
  row.mean_improvement_vs_ros = report::Mean(g.vs_ros);
  row.mean_gap_to_oracle = report::Mean(g.gap);
  row.mean_evaluations = report::Mean(g.evaluations);
  row.mean_wall_seconds = report::Mean(g.seconds);
  row.denser_no_more_outliers_vs_opencv = Rate(g.denser_opencv, g.compared_density);
  row.wins_vs_opencv = g.wins_opencv;
  row.compared_vs_opencv = g.compared_opencv;
  row.wins_vs_ros = g.wins_ros;
  row.compared_vs_ros = g.compared_ros;
  row.denser_vs_opencv = g.denser_opencv;
  row.compared_density = g.compared_density;
  return row;
}

SummaryRow SeriesRow(const std::string& name, const report::Series& series,
                     const std::string& metric) {
  const report::PerScene& per_scene = series.per_scene;
  SummaryRow row;
  row.kind = series.kind;
  row.controller = name;
  const std::vector<double> all = report::AllValues(per_scene);
  row.jobs = static_cast<int>(all.size());
  row.scenes = static_cast<int>(per_scene.size());
  row.metric = metric;
  row.mean = report::Mean(all);
  row.median = report::Median(all);
  return row;
}

}  // namespace

const char* ToString(SummaryRowKind kind) {
  switch (kind) {
    case SummaryRowKind::kTuning:
      return "tuning";
    case SummaryRowKind::kBaseline:
      return "baseline";
    case SummaryRowKind::kOracle:
      return "oracle";
  }
  return "?";
}

Json SummaryRow::ToJson() const {
  return {{"kind", ToString(kind)},
          {"matcher", matcher},
          {"actuators", actuators},
          {"objective", objective},
          {"controller", controller},
          {"jobs", jobs},
          {"failed", failed},
          {"metric", metric},
          {"mean", NumberOrNull(mean)},
          {"median", NumberOrNull(median)},
          {"win_rate_vs_opencv", NumberOrNull(win_rate_vs_opencv)},
          {"win_rate_vs_ros", NumberOrNull(win_rate_vs_ros)},
          {"mean_improvement_vs_opencv", NumberOrNull(mean_improvement_vs_opencv)},
          {"mean_improvement_vs_ros", NumberOrNull(mean_improvement_vs_ros)},
          {"mean_gap_to_oracle", NumberOrNull(mean_gap_to_oracle)},
          {"mean_evaluations", NumberOrNull(mean_evaluations)},
          {"mean_wall_seconds", NumberOrNull(mean_wall_seconds)},
          {"denser_no_more_outliers_vs_opencv", NumberOrNull(denser_no_more_outliers_vs_opencv)},
          {"scenes", scenes},
          {"wins_vs_opencv", wins_vs_opencv},
          {"compared_vs_opencv", compared_vs_opencv},
          {"wins_vs_ros", wins_vs_ros},
          {"compared_vs_ros", compared_vs_ros},
          {"denser_vs_opencv", denser_vs_opencv},
          {"compared_density", compared_density}};
}

std::vector<SummaryRow> SummarizeJobs(const std::vector<JobRecord>& records,
                                      const std::string& metric, Direction direction) {
  const report::ReportModel model = report::MakeReportModel(records, metric, direction);
  return report::SummaryRows(model, report::GroupRecords(model));
}

namespace report {

std::vector<SummaryRow> SummaryRows(const ReportModel& model, const Grouping& grouping) {
  std::vector<SummaryRow> rows;
  for (const auto& g : grouping.groups) rows.push_back(GroupRow(g, model.metric));
  for (const auto& [name, series] : grouping.series) {
    rows.push_back(SeriesRow(name, series, model.metric));
  }
  return rows;
}

std::string SummaryCsv(const std::vector<SummaryRow>& rows) {
  const auto cell = [](double v) { return std::isfinite(v) ? FormatNumber(v) : std::string(); };
  std::string csv =
      CsvRow({"matcher", "actuators", "objective", "controller", "jobs", "failed", "metric", "mean",
              "median", "win_rate_vs_opencv", "win_rate_vs_ros", "mean_improvement_vs_opencv",
              "mean_improvement_vs_ros", "mean_gap_to_oracle", "mean_evaluations",
              "mean_wall_seconds", "denser_no_more_outliers_vs_opencv"});
  for (const auto& r : rows) {
    csv += CsvRow({r.matcher, r.actuators, r.objective, r.controller, std::to_string(r.jobs),
                   std::to_string(r.failed), r.metric, cell(r.mean), cell(r.median),
                   cell(r.win_rate_vs_opencv), cell(r.win_rate_vs_ros),
                   cell(r.mean_improvement_vs_opencv), cell(r.mean_improvement_vs_ros),
                   cell(r.mean_gap_to_oracle), cell(r.mean_evaluations), cell(r.mean_wall_seconds),
                   cell(r.denser_no_more_outliers_vs_opencv)});
  }
  return csv;
}

}  // namespace report

}  // namespace stereoloop::experiments
