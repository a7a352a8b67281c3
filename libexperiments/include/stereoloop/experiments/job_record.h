// The record of one job of `stereoloop compare` (a baseline, a GT oracle sweep or a tuning loop),
// as the runner writes it into DIR/jobs/<id>.json and the reports read it back.
//
// ToJson(FromJson(json)) gives back the file's JSON key for key, in the same order and with the
// same numbers, for every record the runner writes: existing output folders resume and merge.
// Numbers that are null in the file (undefined metrics, non-finite costs) are NaN here.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "stereoloop/experiments/json_output.h"

namespace stereoloop::experiments {

enum class JobKind { kBaseline, kOracle, kLoop };
const char* ToString(JobKind kind);  // "baseline", "oracle", "loop" (JobSpec::kind).

// Metric values by name in the order they were measured (the registry's); NaN = undefined.
struct MetricValues {
  std::vector<std::pair<std::string, double>> values;

  // The value of `name`; NaN when missing or undefined.
  double Get(const std::string& name) const;
  bool Has(const std::string& name) const;
};

// One matcher run with every applicable registered metric (the runner's EvaluateAll), or the
// reason the matcher refused the parameters.
struct EvaluationRecord {
  Json parameters = Json::object();    // {name: value} in the spec's order.
  std::optional<std::string> invalid;  // Why the parameters were refused; then nothing else.
  MetricValues metrics;
  std::vector<std::pair<std::string, std::string>> undefined;  // {metric: why it has no value}.
  double seconds = 0.0;                                        // Matcher wall time [s].

  bool IsEvaluated() const { return !invalid.has_value(); }
  static EvaluationRecord FromJson(const Json& json);
  Json ToJson() const;
};

// A table of the measured evaluations of a plant: actuator values, recorded metrics, cost; one
// row per evaluation in the order they ran (a loop's trace, the oracle's grid). NaN = null.
struct EvaluationTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;

  // Index of `name` in columns, -1 when absent.
  int Column(const std::string& name) const;
  static EvaluationTable FromJson(const Json& json);
  Json ToJson() const;
};

// The labels of a job's inputs, which the reports group and match by. Empty when the job kind
// has none (a baseline has no actuators, objective, controller or seed).
struct JobLabels {
  std::string scene;
  std::string matcher;
  std::string actuators;
  std::vector<std::string> actuator_list;  // "NAME=LO:HI" of the actuator set.
  std::string objective;
  std::string controller;
  std::optional<std::uint64_t> seed;

  // Throws InvalidArgument naming the key when `inputs` lacks a label its kind has.
  static JobLabels FromInputs(JobKind kind, const Json& inputs);
};

// Everything a job record holds. Fields after `wall_seconds` belong to one kind each and are set
// in the order the runner measures them: an "ok" record has all of its kind's; a failed one
// those set before the failure (the rest nullopt).
struct JobRecord {
  std::string id;  // "<kind>-<16 hex digits>" (JobSpec::id).
  JobKind kind = JobKind::kLoop;
  Json inputs = Json::object();  // The JobSpec's inputs, verbatim (resume compares them).
  JobLabels labels;              // Read from `inputs`.
  bool ok = false;               // "status": "ok", else "error".
  std::string error;             // The failure's message (failed records only).
  double wall_seconds = 0.0;     // The whole job [s].

  // Baseline: the experiment's fixed parameters and the defaults' evaluations by name
  // ("opencv-default", "ros-default") in the order they ran.
  std::optional<Json> fixed;
  std::optional<std::vector<std::pair<std::string, EvaluationRecord>>> baselines;

  // Oracle: points of the grid, the lowest oracle-metric cost on it.
  std::optional<long long> grid_points;
  std::optional<double> best_cost;
  // Loop: how and why the controller stopped, the objective as run.
  std::optional<std::string> termination, message, objective_resolved, objective_note;
  // Oracle and loop: measured evaluations; loop: plant calls (memo hits included), iterations.
  std::optional<long long> evaluations, calls, iterations;
  std::optional<EvaluationTable> trace;  // Loop: every measured evaluation.
  // Loop: the controller ended without a usable point; the file then has "best": null.
  bool no_usable_point = false;
  std::optional<double> cost;  // Loop: the objective's cost at the best point.
  // Oracle and loop: the best point's actuator values, and its evaluation with every metric.
  std::optional<Json> best_actuators;
  std::optional<EvaluationRecord> best;
  std::optional<EvaluationTable> grid;  // Oracle: every grid point.

  // The metric at the best point; NaN without one.
  double BestMetric(const std::string& metric) const;
  // The evaluation of baseline `name`, nullptr when there is none.
  const EvaluationRecord* Baseline(const std::string& name) const;

  // Throws InvalidArgument naming the key when `json` is not a job record ("key 'inputs.scene
  // .label': missing", "key 'best': expected an object or null").
  static JobRecord FromJson(const Json& json);
  Json ToJson() const;
};

// The record in `path`. Throws IoError when it cannot be read or is not JSON, InvalidArgument
// when it is not a job record; both messages start with the path.
JobRecord ReadJobRecordFile(const std::filesystem::path& path);

}  // namespace stereoloop::experiments
