// "fast-bm": the project's own block matcher. It computes exactly cv::StereoBM's disparities
// (OpenCV 4.6, as the opencv-bm plugin runs it) with the same parameter spec, in three stages
// whose results are cached by the parameters they read:
//   1. pre-filter (preFilterType, preFilterSize with NORMALIZED_RESPONSE, preFilterCap);
//   2. SAD search (minDisparity, numDisparities, blockSize): per pixel the best disparity with
//      its sub-pixel step, the best SAD, the best SAD outside best±1 and the texture sum;
//   3. decisions (textureThreshold, uniquenessRatio, disp12MaxDiff, speckleWindowSize,
//      speckleRange), run on every call.
// So a uniqueness or texture sweep costs about one search. It also exposes the per-pixel
// uniqueness margin (Disparity::uniqueness_margin).
#pragma once

#include <memory>

#include "matchers/fast_bm_cache.h"
#include "stereoloop/matcher.h"

namespace stereoloop::matchers {

class FastBm final : public Matcher {
 public:
  // What this instance ran (not counting what it found in the cache).
  struct Stats {
    long computes = 0;        // Compute() calls that returned a map.
    long prefilter_runs = 0;  // Stage 1 computed.
    long search_runs = 0;     // Stage 2 computed.
    long decide_runs = 0;     // Stage 3 computed (not counting batch maps).
    long batches = 0;         // DecideBatch() calls.
  };

  FastBm();
  // Shares `cache` (Clone() does this); never null.
  explicit FastBm(std::shared_ptr<fast_bm::StageCache> cache);

  const ParameterSpec& Spec() const override;
  Disparity Compute(const StereoPair& pair, const ParameterSet& params) override;
  // The stage-3 parameters. A batch on one search (fast_bm_batch.h) makes each map by stage 3
  // alone, and sums per-pixel terms for all its points in one pass when none runs the
  // left-right check or the speckle filter.
  std::vector<std::string> DecisionParameters() const override;
  std::unique_ptr<DecisionBatch> DecideBatch(const StereoPair& pair,
                                             const std::vector<ParameterSet>& points) override;
  // textureThreshold 0, uniquenessRatio 0, disp12MaxDiff -1, speckleWindowSize 0.
  ParameterSet Undecided(const ParameterSet& params) const override;
  // A fresh instance sharing this one's stage cache (thread-safe), with zeroed stats.
  std::unique_ptr<Matcher> Clone() const override;
  // Every decision path shares stage 2's margin map into the Disparity.
  bool ProvidesUniquenessMargin() const override { return true; }
  // cv::StereoBM's maps, bit for bit: BM's models, and the cost model for best_cost/margin.
  std::string ConfidenceFamily() const override { return "bm"; }
  // The right view's winner from the search's own costs (fast_bm::SearchResult::right_value):
  // off by default, as it adds about 40 % to a search.
  bool SetCostRightView(bool on) override {
    cost_right_view_ = on;
    return true;
  }
  bool cost_right_view() const { return cost_right_view_; }
  // The same files and parameters as opencv-bm: the maps are identical.
  bool WriteOpenCvYaml(const ParameterSet& params,
                       const std::filesystem::path& path) const override;
  std::vector<RosParameter> Ros2Parameters(const ParameterSet& params) const override;

  const Stats& stats() const { return stats_; }
  const std::shared_ptr<fast_bm::StageCache>& cache() const { return cache_; }

 private:
  // Stages 1 and 2 for `p` on `pair`, from the cache or computed (counted in stats_).
  std::shared_ptr<const fast_bm::SearchResult> Search(const StereoPair& pair,
                                                      const fast_bm::BmParams& p);

  std::shared_ptr<fast_bm::StageCache> cache_;
  Stats stats_;
  bool cost_right_view_ = false;
};

}  // namespace stereoloop::matchers
