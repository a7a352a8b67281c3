// fast-bm stage 2: the SAD search over the disparity range, keeping per pixel what the
// decisions of stage 3 need, so that a change of a decision parameter never repeats it.
#pragma once

#include <opencv2/core.hpp>

#include "matchers/fast_bm_params.h"

namespace stereoloop::matchers::fast_bm {

// Per pixel of the searched region (BmGeometry: rows [rows_y0, rows_y1), columns
// [search_x0, search_x1)); full image size, unspecified elsewhere except where said. SADs are
// over the blockSize x blockSize window of the pre-filtered images, with OpenCV's column
// clamping at the left and right edges.
struct SearchResult {
  cv::Mat disparity16;  // CV_16SC1: BM's sub-pixel disparity of the best match, 16 * px.
  // CV_32FC1: the same in px (disparity16 / 16, exact), 0 outside the searched region. Stage 3
  // hands this very buffer out as Disparity::value (read-only, shared by every decision on this
  // search), so a decision-only change writes no value map.
  cv::Mat value;
  cv::Mat best;         // CV_32SC1: the smallest SAD (first, i.e. largest disparity, on ties).
  // CV_16UC1: sum of |left pre-filtered - preFilterCap| over the window, saturated at 65535
  // (exact for every textureThreshold the spec allows, <= 10000).
  cv::Mat texture;
  // CV_8UC1: the smallest uniquenessRatio >= 1 that rejects the pixel, i.e. the least u with
  // second <= best + floor(best * u / 100), saturated at 255 (the spec's u is <= 100). BM keeps
  // the pixel iff u < rejecting_ratio (u = 0 always keeps it, as the ratio is >= 1).
  cv::Mat rejecting_ratio;
  // CV_32FC1: second / best, where second is the smallest SAD outside best±1 (the SAD the
  // uniqueness test compares), 0 outside the searched region; shared as
  // Disparity::uniqueness_margin like `value`.
  cv::Mat margin;
  // CV_32SC1: SAD(d - 1) + SAD(d + 1) - 2 SAD(d) at the best d (the sub-pixel fit's neighbours,
  // mirrored at the ends of the range), shared as Disparity::cost_curvature.
  cv::Mat curvature;
  // CV_32FC1: the right view's winner-take-all disparity from the same costs [px, integer]: per
  // right pixel (x_r, y), the disparity of the least SAD over the left pixels that match it
  // (ties: the larger disparity), where the search covered all of them on unclamped costs
  // (maxD + half - minD <= x_r < search_x1 - half - maxD), NaN elsewhere. Shared as
  // Disparity::cost_right_disparity. Empty unless Search was asked for it.
  cv::Mat right_value;

  std::size_t Bytes() const;
};

// Runs the search on the pre-filtered pair (CV_8UC1, one size) for the stage-2 parameters of
// `p` (min/numDisparities, blockSize; preFilterCap for the texture sum). Parallel over row
// bands with TBB; the result does not depend on the number of threads.
// `reuse` (may be null): an old result whose buffers are reused where sizes match.
// `right_view`: also find the right view's winners (right_value); otherwise right_value is empty.
SearchResult Search(const cv::Mat& left, const cv::Mat& right, const BmParams& p,
                    const SearchResult* reuse = nullptr, bool right_view = false);

}  // namespace stereoloop::matchers::fast_bm
