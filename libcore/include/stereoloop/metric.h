// The metric plugin interface: an Observation in, one number out.
#pragma once

#include <functional>
#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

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

// A metric written as a function of sums over the valid pixels of the evaluation ROI, of per-pixel
// terms that depend on the disparity's values but not on which pixels are valid: the density,
// the ground-truth errors. A batch of decisions whose points differ only in their masks
// (DecisionBatch::MasksOnly) then evaluates it for every point from one pass
// (DecisionBatch::SumValid), without making a map per point.
struct MaskedSums {
  // Per-pixel terms of the disparity's size, each summed over the valid ROI pixels: CV_64FC1
  // values, or CV_8UC1 indicators (non-zero counts 1; a mask the observation already holds).
  std::vector<cv::Mat> terms;
  // The metric's value from those sums (in the order of `terms`) and the count of valid ROI
  // pixels: what Evaluate returns for an observation with that mask.
  std::function<MetricValue(const std::vector<double>& sums, double valid_count)> finish;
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
  // The metric as MaskedSums over `observation`'s values (its valid mask is not read), or none
  // when it is not such a function (the default: neighbourhoods, right views, entropies). For
  // any valid mask on the same values, finish(sums over it) equals Evaluate (to rounding; tests
  // check it per metric). Called only where Applicable.
  virtual std::optional<MaskedSums> Decompose(const Observation& observation) const;
};

}  // namespace stereoloop
