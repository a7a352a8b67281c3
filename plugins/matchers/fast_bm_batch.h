// fast-bm's batch decisions (stereoloop/decision_batch.h): the points of one batch share a
// stored search, so a point's map is stage 3 alone (Decide), and when no point runs the
// left-right check or the speckle filter every point keeps the search's values and differs only
// in its mask. Then a pixel's fate for every point is told by two small numbers, the rank of its
// texture sum among the batch's textureThreshold values and its rejecting uniquenessRatio: one
// pass sorts the pixels into those cells, and a point's sums are the sums of the cells it
// accepts (a 2-D suffix sum). With the speckle filter (and no left-right check), one pass per
// textureThreshold grows the filter's components as uniquenessRatio falls
// (fast_bm_speckle_sums.h).
#pragma once

#include <memory>
#include <vector>

#include "matchers/fast_bm_params.h"
#include "matchers/fast_bm_search.h"
#include "stereoloop/decision_batch.h"

namespace stereoloop::matchers::fast_bm {

class SearchDecisionBatch final : public DecisionBatch {
 public:
  // `points` are complete, valid and share the stage-1/2 parameters `search` was made with.
  SearchDecisionBatch(std::shared_ptr<const SearchResult> search, std::vector<BmParams> points);

  int size() const override { return static_cast<int>(points_.size()); }
  Disparity Map(int k) const override;
  bool MasksOnly() const override { return masks_only_; }
  // BM's decisions only reject pixels: a valid pixel's value is the search's whatever they are.
  bool SharesValues() const override { return true; }
  // The undecided map: no texture or uniqueness test, no check, no filter.
  Disparity Values() const override;
  ValidSums SumValid(const cv::Rect& region, const std::vector<cv::Mat>& terms) const override;

 private:
  std::shared_ptr<const SearchResult> search_;
  std::vector<BmParams> points_;
  bool masks_only_ = true;
  bool speckle_sums_ = false;  // !masks_only_, and SpeckleRemovedSums answers (no LR check).

  // Per point, the pixels of `area` (inside the decisions' rows and columns) that its texture
  // and uniqueness thresholds keep, and the terms' sums over them: one pass sorting the pixels
  // into (texture rank, rejecting ratio) cells, then a 2-D suffix sum.
  ValidSums ThresholdSums(const cv::Rect& area, const std::vector<cv::Mat>& terms) const;
};

}  // namespace stereoloop::matchers::fast_bm
