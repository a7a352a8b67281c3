// The one result type every controller returns, so comparing controllers is a loop over names.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "stereoloop/metric.h"
#include "stereoloop/parameter.h"

namespace stereoloop {

enum class TerminationType {
  kConvergence,    // The controller's own convergence test passed.
  kNoConvergence,  // A budget (evaluations, time, iterations) ran out first.
  kFailure,        // The controller could not run (bad configuration, numerical failure).
  kUserSuccess,    // A callback asked to stop; the result is usable.
  kUserFailure,    // A callback aborted the run.
};
const char* ToString(TerminationType type);  // "CONVERGENCE", "NO_CONVERGENCE", ...

// One controller iteration (what an iteration is depends on the controller: an ES period, an
// NLopt objective call, a surrogate fit, a sweep level).
struct IterationRecord {
  int iteration = 0;
  int evaluations = 0;        // Matcher runs so far.
  double cost = 0.0;          // Cost at this iteration's point.
  double best_cost = 0.0;     // Best cost so far.
  std::vector<double> x;      // This iteration's normalised point.
  double wall_seconds = 0.0;  // Since the start of Minimize.
};

struct Summary {
  std::string controller;  // Registered name, e.g. "nlopt:LN_SBPLX".
  TerminationType termination = TerminationType::kFailure;
  std::string message;  // Why it stopped, in words.

  std::vector<double> best_x;      // Normalised best point.
  ParameterSet best_parameters;    // Every matcher parameter at the best (fixed ones included).
  double best_cost = 0.0;
  std::map<std::string, MetricValue> best_metrics;  // At the best point.
  int evaluations = 0;    // Matcher runs (memo hits excluded).
  int calls = 0;          // Plant evaluations including memo hits.
  double wall_seconds = 0.0;
  // Of wall_seconds, the time the plant spent measuring and the rest, the controller's own
  // (its models, its bookkeeping) [s]. Set by RunController; -1 when the run was not timed so.
  double measuring_seconds = -1.0;
  double controller_seconds = -1.0;
  std::vector<IterationRecord> iterations;

  bool IsSolutionUsable() const {
    return termination == TerminationType::kConvergence ||
           termination == TerminationType::kNoConvergence ||
           termination == TerminationType::kUserSuccess;
  }
  std::string BriefReport() const;  // One line.
  std::string FullReport() const;   // Several lines: parameters, metrics, counters.
};

}  // namespace stereoloop
