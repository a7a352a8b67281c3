// The outlier rules of the outlier-fraction metric, exposed for tests and plots.
#pragma once

#include <opencv2/core.hpp>

#include "stereoloop/observation.h"

namespace stereoloop::metrics {

// A speckle: a 4-connected region of valid pixels whose neighbours differ by at most
// kOutlierSpeckleRangePx, with at most kOutlierSpeckleSize pixels (cv::filterSpeckles' rule,
// at 1/16 px resolution).
inline constexpr int kOutlierSpeckleSize = 100;
inline constexpr int kOutlierSpeckleRangePx = 1;
// A jump: |d - median of the valid disparities in the 3x3 window| above this [px].
inline constexpr double kOutlierJumpPx = 2.0;

// CV_8UC1, 255 at valid ROI pixels that are in a speckle or jump.
cv::Mat OutlierMask(const Observation& observation);

}  // namespace stereoloop::metrics
