// The summary of a set of job records: one row per matcher x actuator set x objective x
// controller of tuning jobs, and one per baseline and oracle series, the rows of summary.csv.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "stereoloop/experiments/job_record.h"
#include "stereoloop/experiments/json_output.h"
#include "stereoloop/metric.h"

namespace stereoloop::experiments {

enum class SummaryRowKind {
  kTuning,    // Tuning jobs of one matcher x actuator set x objective x controller.
  kBaseline,  // A default ("opencv-default", "ros-default"), per matcher when there are several.
  kOracle,    // The GT oracle, per actuator set and matcher when there are several.
};
const char* ToString(SummaryRowKind kind);  // "tuning", "baseline", "oracle".

// One row of summary.csv. Values are of the report metric (its unit) at each job's best point;
// NaN where the row has no such value (an empty cell). Improvements and gaps are signed so that
// positive is better for improvements and worse for the gap to the oracle, whatever the metric's
// direction. Rates are in [0, 1] and count strict improvements (ties of < 1e-9 do not win).
struct SummaryRow {
  SummaryRowKind kind = SummaryRowKind::kTuning;
  std::string matcher, actuators, objective;  // Labels; empty for baseline and oracle rows.
  std::string controller;                     // Label, or the series name ("oracle (two)").
  int jobs = 0;        // Tuning: jobs with a record; series: values (scenes x records).
  int failed = 0;      // Tuning jobs whose record has status "error".
  int scenes = 0;      // Scenes with a value (series only; summary.md's "scenes").
  std::string metric;  // The report metric, e.g. "gt-bad-2".
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  double mean = kNone, median = kNone;
  double win_rate_vs_opencv = kNone, win_rate_vs_ros = kNone;
  double mean_improvement_vs_opencv = kNone, mean_improvement_vs_ros = kNone;
  double mean_gap_to_oracle = kNone;
  double mean_evaluations = kNone;   // Measured matcher runs per job.
  double mean_wall_seconds = kNone;  // Per job [s].
  // Share of jobs whose pick has more gt-density than OpenCV's default and no higher gt-err-2.
  double denser_no_more_outliers_vs_opencv = kNone;
  // The counts behind the rates: jobs that won, and jobs compared (a measured default).
  int wins_vs_opencv = 0, compared_vs_opencv = 0;
  int wins_vs_ros = 0, compared_vs_ros = 0;
  int denser_vs_opencv = 0, compared_density = 0;

  // {"kind", then the summary.csv columns by name, "scenes" and the counts}; NaN as null.
  Json ToJson() const;
};

// The rows for `records` (in matrix order), as summary.csv lists them: the tuning groups in the
// order of their first record, then the baseline and oracle series by name. `metric` is the
// report metric, `direction` whether lower or higher values of it are better.
std::vector<SummaryRow> SummarizeJobs(const std::vector<JobRecord>& records,
                                      const std::string& metric, Direction direction);

}  // namespace stereoloop::experiments
