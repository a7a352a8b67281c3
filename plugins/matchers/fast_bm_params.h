// fast-bm: cv::StereoBM's parameters as plain integers, and the geometry they imply.
#pragma once

#include <opencv2/core.hpp>

#include "stereoloop/parameter.h"

namespace stereoloop::matchers::fast_bm {

// The values of the BM spec (MakeBmSpec), complete and valid. Grouped by the stage that reads
// them: a change in a later group never invalidates an earlier stage.
struct BmParams {
  // Stage 1, pre-filter.
  int prefilter_type = 1;  // 0 NORMALIZED_RESPONSE, 1 XSOBEL.
  int prefilter_size = 9;  // NORMALIZED_RESPONSE window [px], odd 5..255; unused with XSOBEL.
  int prefilter_cap = 31;  // Clip of the pre-filtered values, 1..63.
  // Stage 2, SAD search.
  int min_disparity = 0;     // Smallest disparity searched [px].
  int num_disparities = 64;  // Width of the search range [px], multiple of 16.
  int block_size = 21;       // SAD window side [px], odd 5..255.
  // Stage 3, decisions.
  int texture_threshold = 10;   // Minimum window texture sum; 0 disables.
  int uniqueness_ratio = 15;    // [%]; 0 disables.
  int speckle_window_size = 0;  // [px]; 0 disables the speckle filter.
  int speckle_range = 0;        // [1/16 px].
  int disp12_max_diff = -1;     // [px]; < 0 disables the left-right check.

  static BmParams From(const ParameterSet& complete_values);

  // Pre-filter parameters that matter: preFilterSize is ignored with XSOBEL.
  int EffectivePrefilterSize() const { return prefilter_type == 0 ? prefilter_size : 0; }
  // OpenCV's choice between its 16-bit and 32-bit search kernels (StereoBMParams::useShorts).
  // The two differ only in how the left-right check reads the matching cost (see Decide).
  bool UseShorts() const { return prefilter_cap <= 31 && block_size <= 21; }
};

// Where BM computes something, in OpenCV 4.6's terms (StereoBM::compute, getValidDisparityROI).
struct BmGeometry {
  int width = 0, height = 0;
  int max_disparity = 0;  // minDisparity + numDisparities - 1.
  int lofs = 0;           // max(maxD, 0): first column the search loop writes.
  int half = 0;           // blockSize / 2.
  int search_x0 = 0;      // Columns [search_x0, search_x1) get a search result ...
  int search_x1 = 0;
  int rows_y0 = 0;  // ... in the rows [rows_y0, rows_y1) (the valid ROI's rows).
  int rows_y1 = 0;
  cv::Rect roi;  // Pixels that may end valid (getValidDisparityROI, clipped).

  BmGeometry(cv::Size size, const BmParams& p);
  short Filtered(const BmParams& p) const { return static_cast<short>((p.min_disparity - 1) * 16); }
};

}  // namespace stereoloop::matchers::fast_bm
