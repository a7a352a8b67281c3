#include "matchers/fast_bm_params.h"

#include <algorithm>

#include "matchers/opencv_common.h"

namespace stereoloop::matchers::fast_bm {

BmParams BmParams::From(const ParameterSet& v) {
  BmParams p;
  p.prefilter_type = IntValue(v, "preFilterType");
  p.prefilter_size = IntValue(v, "preFilterSize");
  p.prefilter_cap = IntValue(v, "preFilterCap");
  p.min_disparity = IntValue(v, "minDisparity");
  p.num_disparities = IntValue(v, "numDisparities");
  p.block_size = IntValue(v, "blockSize");
  p.texture_threshold = IntValue(v, "textureThreshold");
  p.uniqueness_ratio = IntValue(v, "uniquenessRatio");
  p.speckle_window_size = IntValue(v, "speckleWindowSize");
  p.speckle_range = IntValue(v, "speckleRange");
  p.disp12_max_diff = IntValue(v, "disp12MaxDiff");
  return p;
}

BmGeometry::BmGeometry(cv::Size size, const BmParams& p) {
  width = size.width;
  height = size.height;
  max_disparity = p.min_disparity + p.num_disparities - 1;
  lofs = std::max(max_disparity, 0);
  half = p.block_size / 2;
  // The search loop covers width1 = width - rofs - numDisparities + 1 columns from lofs, i.e. up
  // to width + minDisparity; with minDisparity > 0 that runs past the row (OpenCV's overrun),
  // which nothing visible reads.
  search_x0 = lofs;
  search_x1 = std::min(width, width + p.min_disparity);
  // getValidDisparityROI of the whole image: x in [max(maxD, 0) + h, width - h),
  // y in [h, height - h).
  const cv::Rect valid(lofs + half, half, width - 2 * half - lofs, height - 2 * half);
  roi =
      (valid.width > 0 && valid.height > 0) ? (valid & cv::Rect(0, 0, width, height)) : cv::Rect();
  rows_y0 = roi.y;
  rows_y1 = roi.y + roi.height;
}

}  // namespace stereoloop::matchers::fast_bm
