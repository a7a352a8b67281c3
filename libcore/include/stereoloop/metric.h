// The metric plugin interface: an Observation in, one number out.
#pragma once

#include <limits>
#include <string>

#include "stereoloop/observation.h"

namespace stereoloop {

enum class Direction { kMinimize, kMaximize };

struct MetricInfo {
  std::string unit;        // "bits", "%", "px", "points", "fraction".
  Direction direction = Direction::kMinimize;  // Which way is better.
  bool needs_ground_truth = false;
  // Reads the confidence's cost features, whose left-right difference is best taken from the
  // matcher's own costs (Matcher::SetCostRightView): the loops turn that on for such metrics.
  bool uses_cost_right_view = false;
};

// A metric's value, or the reason it has none. An undefined value (nothing segmented, no valid
// pixel) is never reported as a number: an objective gives it a defined bad cost instead.
struct MetricValue {
  double value = std::numeric_limits<double>::quiet_NaN();
  std::string undefined_reason;  // Empty iff the value is defined.

  bool defined() const { return undefined_reason.empty(); }
  static MetricValue Of(double v) { return {v, {}}; }
  static MetricValue Undefined(std::string reason) {
    return {std::numeric_limits<double>::quiet_NaN(), std::move(reason)};
  }
};

class Metric {
 public:
  virtual ~Metric() = default;
  virtual MetricInfo Info() const = 0;
  // False, with the reason, when the observation lacks what the metric needs (ground truth, a
  // camera). Callers that evaluate "every applicable metric" skip these.
  virtual bool Applicable(const Observation& observation, std::string* why) const;
  // Pure: the same observation gives the same value.
  virtual MetricValue Evaluate(const Observation& observation) const = 0;
};

}  // namespace stereoloop
