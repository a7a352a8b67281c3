// fast-bm stage 3: BM's per-pixel decisions on a stored search result: texture, uniqueness,
// the left-right check, the invalid borders and the speckle filter, in OpenCV 4.6's order.
#pragma once

#include "matchers/fast_bm_params.h"
#include "matchers/fast_bm_search.h"
#include "stereoloop/disparity.h"

namespace stereoloop::matchers::fast_bm {

// The valid mask and valid values of Disparity::FromFixedPoint on cv::StereoBM's output with these
// parameters, plus uniqueness_margin. Reads only the stage-3 parameters of `p` (the others must be
// those `search` was made with). The value and margin maps are `search`'s buffers, shared
// read-only (their invalid pixels hold the search's values, which Disparity leaves unspecified).
// Without the left-right check and the speckle filter, which need BM's 16-bit map, only the valid
// mask is written, in one pass.
Disparity Decide(const SearchResult& search, const BmParams& p);

}  // namespace stereoloop::matchers::fast_bm
