// The objective: the one scalar cost a controller minimises, built from metrics.
#pragma once

#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "stereoloop/metric.h"

namespace stereoloop {

// One weighted term of the cost.
struct ObjectiveTerm {
  double weight = 1.0;  // > 0; relative importance after normalisation.
  std::string metric;   // Registered metric name.
};

// "voxel-count>=20000": the metric must satisfy `op bound` (in the metric's own unit). The bound
// may be relative to the start point's value of the metric, "predicted-err-2<=start+0.5" or
// "voxel-count>=0.5*start": bound = start_scale * (value at the start) + start_offset, fixed
// once the loop has measured the start (ResolveAtStart; `tune`, `track` and `compare` do, before
// the search).
struct Constraint {
  enum class Op { kGreaterEqual, kLessEqual };
  std::string metric;
  Op op = Op::kGreaterEqual;
  double bound = 0.0;
  bool relative_to_start = false;  // Until resolved, `bound` is meaningless.
  double start_scale = 1.0;
  double start_offset = 0.0;

  // "voxel-count>=20000", "gt-err-2<=5", "predicted-err-2<=start+0.25", "voxel-count>=0.5*start";
  // throws InvalidArgument naming the expected form.
  static Constraint Parse(const std::string& text);
  std::string ToString() const;
  // The absolute constraint for the start's value of the metric.
  Constraint ResolveAtStart(double start_value) const;
};

// The default GT-free objective of the closed loop (tune, the Python module, AdaptiveMatcher):
// the paper's p8 entropy of the horopter segmentation, subject to voxel-count >=
// kDefaultVoxelFraction x the voxel count measured at the start, so that emptying the
// segmentation cannot look like an improvement. docs/results.md measures alternatives.
inline constexpr const char* kDefaultObjectiveMetric = "p8-entropy";
inline constexpr double kDefaultVoxelFraction = 0.5;
// The rest of the built-in default loop, the paper's: its controller (always built, offline and
// online, on integer lattices) and its actuator (over the parameter's whole domain). `tune`
// replaces all three by a matcher's recommended preset when it has one (stereoloop/preset.h).
inline constexpr const char* kDefaultController = "es";
inline constexpr const char* kDefaultActuator = "uniquenessRatio";
// The default objective's constraint for the voxel count measured at the start; nullopt when that
// count is undefined, not finite or zero (then the default objective has no constraint).
std::optional<Constraint> DefaultVoxelConstraint(const MetricValue& start_voxels);

// Information about how one metric enters the cost.
struct MetricScale {
  Direction direction = Direction::kMinimize;
  double scale = 1.0;  // Divisor that makes the metric O(1) (see Objective).
};

// cost = sum_i w_i * s_i * m_i / scale_i  +  penalty_weight * sum_j violation_j / scale_j
//
// where s_i = +1 for a metric that is minimised and -1 for one that is maximised, and scale_i is
// the metric's natural range: 100 for percentages, 1 for fractions and bits, the ROI's pixel count
// for point counts, 1 px for pixel errors. So "0.7*p8-entropy+0.3*gt-bad-2" weighs a bit of
// entropy like a 100 % error rate. A violated constraint adds its violation, normalised the same
// way, times penalty_weight (default 10: one full range of violation outweighs every term).
//
// Degenerate observations — a term or constraint metric that is undefined (nothing segmented, no
// valid pixel) or not finite — get the fixed cost kDegenerateCost, worse than any regular cost,
// so that the paper's im(0) = 0 can never look like an optimum, and NaN never reaches a
// controller.
class Objective {
 public:
  static constexpr double kDegenerateCost = 1e3;
  static constexpr double kDefaultPenaltyWeight = 10.0;

  // Parses "p8-entropy", "0.7*p8-entropy+0.3*photometric-error", "2*gt-bad-2 + density".
  // Metric names must be registered (NotFound otherwise); weights positive and finite.
  static Objective Parse(const std::string& expression,
                         const std::vector<std::string>& constraints = {});

  const std::vector<ObjectiveTerm>& terms() const { return terms_; }
  const std::vector<Constraint>& constraints() const { return constraints_; }
  double penalty_weight() const { return penalty_weight_; }
  void set_penalty_weight(double w);

  // Every metric the cost needs, terms first, without repeats.
  std::vector<std::string> MetricNames() const;
  // True while a constraint is relative to the start point (Evaluate refuses such an objective).
  bool HasRelativeConstraints() const;
  // Fixes every relative constraint's bound from the start's metrics. A relative constraint whose
  // metric is undefined or not finite at the start is dropped; `notes` (may be null) gets one
  // line per constraint saying what happened.
  void ResolveRelativeConstraints(const std::map<std::string, MetricValue>& start,
                                  std::vector<std::string>* notes);
  // The expression in canonical form, e.g. "0.7*p8-entropy+0.3*gt-bad-2".
  std::string ToString() const;

  struct Cost {
    double value = kDegenerateCost;
    bool degenerate = false;  // An input metric was undefined or not finite.
    bool feasible = true;     // Every constraint holds.
    std::string note;         // Why it is degenerate / which constraint failed.
  };
  // `values` must hold every name of MetricNames(); `roi_pixels` normalises point counts.
  Cost Evaluate(const std::map<std::string, MetricValue>& values, double roi_pixels) const;

 private:
  std::vector<ObjectiveTerm> terms_;
  std::vector<Constraint> constraints_;
  double penalty_weight_ = kDefaultPenaltyWeight;
};

// The normalisation the objective uses for a metric (from its MetricInfo unit and direction).
MetricScale ScaleOf(const std::string& metric, double roi_pixels);

}  // namespace stereoloop
