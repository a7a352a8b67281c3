// Choosing the metrics a run reports: every applicable one, or the ones named.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stereoloop/metric.h"
#include "stereoloop/observation.h"

namespace stereoloop {

struct SelectedMetric {
  std::string name;
  MetricInfo info;
  std::unique_ptr<Metric> metric;
};

// The metrics named (in the given order, duplicates dropped), or every registered metric that is
// applicable to observations of `pair` when `names` is empty. An unknown name throws NotFound
// listing the known ones; a named metric that is not applicable (a GT metric on a scene without
// ground truth) throws InvalidArgument with the reason. Applicability is decided on an empty
// disparity map of the pair, before any matching, so a bad --metric fails fast. `matcher` is
// the matcher whose disparities the metrics will see: metrics that ask it again (lr-consistency)
// apply only when it is given; the probe never runs it.
std::vector<SelectedMetric> SelectMetrics(const std::vector<std::string>& names,
                                          const StereoPair& pair, const cv::Rect& roi,
                                          const std::optional<Horopter>& horopter,
                                          const Matcher* matcher = nullptr);

// Fresh instances of the same metrics (one set per thread).
std::vector<SelectedMetric> CloneMetrics(const std::vector<SelectedMetric>& metrics);

const char* DirectionName(Direction direction);  // "minimize" / "maximize".

// The reason a value cannot be written as a number: its undefined reason, "+inf", "-inf" or
// "nan" for a non-finite value; empty for a finite defined value.
std::string NonNumberReason(const MetricValue& value);

}  // namespace stereoloop
