// What BM's speckle filter removes from batch points, summed without making their maps. A point's
// mask is the decisions' (texture and uniqueness thresholds on stored per-pixel numbers), then
// cv::filterSpeckles: the kept pixels fall into 4-connected components whose neighbours differ by
// at most speckleRange (16ths of a pixel), and a component of at most speckleWindowSize pixels
// goes invalid. The values of kept pixels are the search's whatever the decisions, so only the
// vertex set of that graph depends on the point, and it grows as uniquenessRatio falls: for one
// textureThreshold, adding the pixels in order of their rejecting ratio to a union-find gives
// every uniquenessRatio's components in one pass, and the sums of the components no larger than
// the largest window, kept by size as they merge, give what each window removes. One pass per textureThreshold of the batch
// (thresholds that reject the same pixels share one), instead of a map and a filter per point;
// a point's sums are its thresholds' sums (one pass over cells, fast_bm_batch.cc) less these.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "matchers/fast_bm_params.h"
#include "matchers/fast_bm_search.h"
#include "stereoloop/decision_batch.h"

namespace stereoloop::matchers::fast_bm {

// Rejecting ratios (SearchResult::rejecting_ratio) above the spec's largest uniquenessRatio
// (100) reject no point: they share one cell of the batch's passes.
inline constexpr int kRatioCells = 102;

// Whether SpeckleSums can answer for `points`: none runs the left-right check, and those that
// filter speckles share one speckleRange.
bool SpeckleSummable(const std::vector<BmParams>& points);

// For each point: the pixels in `region` that its decisions keep and its speckle filter removes,
// and the sums of `terms` over them (zero for a point without the filter). `area`: the pixels
// any point may keep (rows [rows_y0, rows_y1), columns of the valid ROI the search reached).
// Needs SpeckleSummable(points). Terms as DecisionBatch::SumValid's (CV_64FC1 or CV_8UC1, the
// image's size, checked by the caller). Exact for integer terms; the same whatever the number
// of threads (the passes run in parallel, each summing in its own fixed order).
ValidSums SpeckleRemovedSums(const SearchResult& search, const std::vector<BmParams>& points,
                             const cv::Rect& area, const cv::Rect& region,
                             const std::vector<cv::Mat>& terms);

}  // namespace stereoloop::matchers::fast_bm
