// A disparity map as the rest of the loop sees it.
#pragma once

#include <opencv2/core.hpp>

namespace stereoloop {

// Read-only by contract: a matcher may hand out maps that share memory with its caches
// (fast-bm's value and uniqueness_margin are the same buffers for every decision on one search),
// and copying a Disparity copies cv::Mat headers, not pixels. clone() a map before editing it in
// place.
struct Disparity {
  cv::Mat value;  // CV_32FC1, disparity of the left view [px]; meaningful only where valid.
  cv::Mat valid;  // CV_8UC1, 255 where the matcher produced a disparity.
  // The fixed evaluation region metrics count over. It does not move with the matcher's
  // parameters, so a larger blockSize or numDisparities, which widens the invalid border, is not
  // rewarded for shrinking the image. Default: the whole image.
  cv::Rect roi;
  // Optional per-pixel confidence from matchers that keep their matching costs (fast-bm):
  // CV_32FC1, the best SAD outside best±1 divided by the best SAD (>= 1; +inf when the best SAD
  // is 0 and the runner-up is not); meaningful only where valid. Empty when the matcher
  // does not expose its costs (opencv-bm, opencv-sgbm).
  cv::Mat uniqueness_margin;
  // Optional, from the same matchers: CV_32SC1, the best SAD of the pixel over its block (of the
  // pre-filtered images); meaningful only where valid. The cost features of the confidence model
  // read it (stereoloop/confidence_features.h).
  cv::Mat best_cost;
  // Optional, from the same matchers: CV_32SC1, the cost curve's curvature at its minimum,
  // SAD(d - 1) + SAD(d + 1) - 2 SAD(d) over the block (>= 0; the ends of the range mirrored as in
  // the sub-pixel fit); meaningful only where valid. A flat minimum is an ambiguous match.
  cv::Mat cost_curvature;
  // Optional, from the same matchers: CV_32FC1, the right view's winner-take-all disparity taken
  // from the same costs (the least SAD over the left pixels matching each right pixel; integer
  // px, NaN where no searched pixel reaches it), with no uniqueness, texture or speckle test.
  // The cost features' left-right difference reads it instead of a second matcher run.
  cv::Mat cost_right_disparity;

  cv::Size size() const { return value.size(); }
  // All four cost maps above are there (best_cost, uniqueness_margin, cost_curvature,
  // cost_right_disparity): what the confidence's cost features read.
  bool HasCostMaps() const {
    return !best_cost.empty() && !uniqueness_margin.empty() && !cost_curvature.empty() &&
           !cost_right_disparity.empty();
  }
  int ValidCount() const;  // Valid pixels inside roi.

  // From OpenCV's 16-bit fixed-point output (value = 16·d; (minDisparity-1)·16 or less = none).
  static Disparity FromFixedPoint(const cv::Mat& disp16s, int min_disparity);
  // From float pixels where non-finite or < min_valid means none.
  static Disparity FromFloat(const cv::Mat& disp32f, float min_valid);
};

}  // namespace stereoloop
