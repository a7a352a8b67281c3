// What the parts of a compare report share: the records indexed the way the report looks them up
// (each tuning job's baselines and oracle), each tuning job judged against them, and the tuning
// groups and baseline/oracle series that summary.csv, summary.md and the plots are made of.
#pragma once

#include <cmath>
#include <cstddef>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "stereoloop/experiments/job_record.h"
#include "stereoloop/experiments/json_output.h"
#include "stereoloop/experiments/report_summary.h"
#include "stereoloop/metric.h"

namespace stereoloop::experiments::report {

// A number as JSON, null when it is not finite (JSON has no NaN).
inline Json NumberOrNull(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// The report's records (in matrix order) and their lookups.
struct ReportModel {
  std::string metric;  // The report metric.
  Direction direction = Direction::kMinimize;
  std::vector<JobRecord> records;
  // Indices into records of the "ok" baselines by (scene, matcher) and oracles by (scene,
  // matcher, actuator set).
  std::map<std::pair<std::string, std::string>, std::size_t> baselines;
  std::map<std::string, std::size_t> oracles;
  // Matcher and actuator-set labels of the "ok" records (actuator sets of oracles and loops).
  std::set<std::string> matchers, actuator_sets;

  // How much better `a` is than `b` in the metric's direction (positive = `a` is better).
  double BetterBy(double a, double b) const;
  const JobRecord* BaselineOf(const JobRecord& r) const;  // nullptr when none.
  const JobRecord* OracleOf(const JobRecord& r) const;    // nullptr when none.
  // `metric_name` of default `which` on r's scene and matcher; NaN when not measured.
  double DefaultMetric(const JobRecord& r, const std::string& which,
                       const std::string& metric_name) const;
  // A baseline or oracle series' name: `base`, with the actuator set (if `with_actuators`) and
  // the matcher in parentheses when the experiment has several: "oracle (two, opencv-bm)".
  std::string SeriesName(const std::string& base, const JobRecord& r, bool with_actuators) const;
};

ReportModel MakeReportModel(std::vector<JobRecord> records, std::string metric,
                            Direction direction);

// A finished tuning job against its scene's defaults and oracle: the report metric at the job's
// best, at each default and at the oracle's best (NaN when not measured).
struct LoopComparison {
  double gt, opencv, ros, oracle;
};
LoopComparison CompareLoop(const ReportModel& model, const JobRecord& loop);

// Per scene label, the values of a series or group (one per record).
using PerScene = std::map<std::string, std::vector<double>>;

// The tuning jobs of one matcher x actuator set x objective x controller.
struct Group {
  std::string matcher, actuators, objective, controller;
  int jobs = 0, failed = 0;
  // Per finished job: the metric at the best, the improvements over the defaults, the gap to the
  // oracle (only where measured), measured evaluations and wall time [s].
  std::vector<double> gt, vs_opencv, vs_ros, gap, evaluations, seconds;
  int wins_opencv = 0, compared_opencv = 0, wins_ros = 0, compared_ros = 0;
  // Denser than OpenCV's default (gt-density) without more outliers (gt-err-2), on scenes where
  // both are measured for the pick and the default.
  int denser_opencv = 0, compared_density = 0;
  PerScene per_scene;
  std::vector<std::vector<double>> curves;  // The metric at the incumbent, per evaluation.
};

// A default's or the oracle's values, per scene.
struct Series {
  SummaryRowKind kind = SummaryRowKind::kBaseline;
  PerScene per_scene;
};

struct Grouping {
  std::vector<Group> groups;             // In the order of their first record.
  std::map<std::string, Series> series;  // Baseline and oracle series by name.
  // Labels over the groups: a group label names the actuator set and matcher when they vary.
  std::set<std::string> actuator_sets, matchers;
};
Grouping GroupRecords(const ReportModel& model);

// "controller / objective", with the actuator set and matcher when the experiment has several.
std::string GroupLabel(const Grouping& grouping, const Group& group);

// The summary.csv rows: the groups, then the series.
std::vector<SummaryRow> SummaryRows(const ReportModel& model, const Grouping& grouping);

// The files of the report.
struct ReportCounts {
  int jobs = 0;     // In the matrix.
  int present = 0;  // With a record.
  int failed = 0;   // Of those, with status "error".
};
// The line of results.jsonl for one record: the record without its trace and grid, with the
// report metric at the best ("gt") and, for tuning jobs, "vs_default", "oracle", "gap_to_oracle".
Json ResultsLine(const ReportModel& model, const JobRecord& record);
std::string SummaryCsv(const std::vector<SummaryRow>& rows);
// `matrix` is experiment.json (name, file, scenes).
std::string SummaryMarkdown(const Json& matrix, const ReportModel& model, const Grouping& grouping,
                            const std::vector<SummaryRow>& rows, const ReportCounts& counts);
// plot_data.json, what plots/compare_*.py draw: per-scene series, convergence curves and the
// oracle panels (grid, picks and defaults per scene, matcher and actuator set).
Json PlotData(const Json& matrix, const ReportModel& model, const Grouping& grouping);

// The mean of the finite values (NaN without one), and their median.
double Mean(const std::vector<double>& values);
double Median(std::vector<double> values);
// All values of a series, scene by scene.
std::vector<double> AllValues(const PerScene& per_scene);

}  // namespace stereoloop::experiments::report
