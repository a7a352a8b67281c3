// The warp both photometric metrics share.
#pragma once

#include <opencv2/core.hpp>

#include "stereoloop/observation.h"

namespace stereoloop::metrics {

struct PhotometricWarp {
  cv::Mat warped;  // CV_32FC1: I_R(x - d(x, y), y), linearly interpolated; garbage off `mask`.
  cv::Mat mask;    // CV_8UC1, 255 where the pixel is valid and x - d lies in [0, width - 1].
};

// The right image warped into the left view by the observation's disparity.
PhotometricWarp WarpRightIntoLeft(const Observation& observation);

}  // namespace stereoloop::metrics
