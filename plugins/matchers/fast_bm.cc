#include "matchers/fast_bm.h"

#include <tbb/parallel_invoke.h>

#include "matchers/fast_bm_batch.h"
#include "matchers/fast_bm_decide.h"
#include "matchers/fast_bm_params.h"
#include "matchers/fast_bm_prefilter.h"
#include "matchers/fast_bm_search.h"
#include "matchers/opencv_common.h"
#include "stereoloop/registry.h"

namespace stereoloop::matchers {
namespace {

constexpr const char* kFastBmName = "fast-bm";

const ParameterSpec& FastBmSpec() {
  static const ParameterSpec spec = MakeBmSpec(kFastBmName);
  return spec;
}

fast_bm::PrefilteredPair Prefilter(const StereoPair& pair, const fast_bm::BmParams& p,
                                   const fast_bm::PrefilteredPair* reuse) {
  fast_bm::PrefilteredPair out;
  if (reuse != nullptr) out = *reuse;  // Shares the buffers; create() keeps them.
  auto run = [&p](const cv::Mat& src, cv::Mat* dst) {
    if (p.prefilter_type == 0) {
      fast_bm::PrefilterNormalized(src, p.prefilter_size, p.prefilter_cap, dst);
    } else {
      fast_bm::PrefilterXSobel(src, p.prefilter_cap, dst);
    }
  };
  tbb::parallel_invoke([&] { run(pair.left, &out.left); }, [&] { run(pair.right, &out.right); });
  return out;
}

}  // namespace

FastBm::FastBm() : FastBm(std::make_shared<fast_bm::StageCache>()) {}

FastBm::FastBm(std::shared_ptr<fast_bm::StageCache> cache) : cache_(std::move(cache)) {
  if (!cache_) cache_ = std::make_shared<fast_bm::StageCache>();
}

const ParameterSpec& FastBm::Spec() const { return FastBmSpec(); }

std::shared_ptr<const fast_bm::SearchResult> FastBm::Search(const StereoPair& pair,
                                                            const fast_bm::BmParams& p) {
  const auto image = static_cast<int64_t>(fast_bm::HashPair(pair.left, pair.right));
  fast_bm::OnceCache<fast_bm::PrefilteredPair>::Key key = {image,
                                                             pair.size().width,
                                                             pair.size().height,
                                                             p.prefilter_type,
                                                             p.EffectivePrefilterSize(),
                                                             p.prefilter_cap};
  bool computed = false;
  const auto prefiltered = cache_->prefiltered.Get(
      key, [&](const fast_bm::PrefilteredPair* spare) { return Prefilter(pair, p, spare); },
      &computed);
  if (computed) ++stats_.prefilter_runs;

  key.insert(key.end(), {p.min_disparity, p.num_disparities, p.block_size, cost_right_view_ ? 1 : 0});
  auto search = cache_->searches.Get(
      key,
      [&](const fast_bm::SearchResult* spare) {
        return fast_bm::Search(prefiltered->left, prefiltered->right, p, spare, cost_right_view_);
      },
      &computed);
  if (computed) ++stats_.search_runs;
  return search;
}

Disparity FastBm::Compute(const StereoPair& pair, const ParameterSet& params) {
  const ParameterSpec& spec = Spec();
  const ParameterSet v = spec.Complete(params);
  CheckPairForOpenCv(kFastBmName, pair);
  spec.CheckValid(v, pair.size());
  const fast_bm::BmParams p = fast_bm::BmParams::From(v);
  Disparity out = fast_bm::Decide(*Search(pair, p), p);
  ++stats_.decide_runs;
  ++stats_.computes;
  return out;
}

std::vector<std::string> FastBm::DecisionParameters() const {
  return {"textureThreshold", "uniquenessRatio", "disp12MaxDiff", "speckleWindowSize",
          "speckleRange"};
}

ParameterSet FastBm::Undecided(const ParameterSet& params) const {
  ParameterSet out = params;
  out["textureThreshold"] = 0;   // Every texture sum passes.
  out["uniquenessRatio"] = 0;    // BM keeps every pixel at 0.
  out["disp12MaxDiff"] = -1;     // No left-right check.
  out["speckleWindowSize"] = 0;  // No speckle filter.
  return out;
}

std::unique_ptr<DecisionBatch> FastBm::DecideBatch(const StereoPair& pair,
                                                   const std::vector<ParameterSet>& points) {
  CheckPairForOpenCv(kFastBmName, pair);
  const std::vector<ParameterSet> complete = CompleteBatchPoints(*this, pair.size(), points);
  std::vector<fast_bm::BmParams> p;
  p.reserve(complete.size());
  for (const auto& v : complete) p.push_back(fast_bm::BmParams::From(v));
  auto batch = std::make_unique<fast_bm::SearchDecisionBatch>(Search(pair, p.front()), std::move(p));
  ++stats_.batches;
  stats_.computes += batch->size();
  return batch;
}

std::unique_ptr<Matcher> FastBm::Clone() const {
  auto clone = std::make_unique<FastBm>(cache_);
  clone->cost_right_view_ = cost_right_view_;
  return clone;
}

bool FastBm::WriteOpenCvYaml(const ParameterSet& params, const std::filesystem::path& path) const {
  Spec().CheckValid(Spec().Complete(params), cv::Size());
  return MatcherRegistry::Instance().Create("opencv-bm")->WriteOpenCvYaml(params, path);
}

std::vector<RosParameter> FastBm::Ros2Parameters(const ParameterSet& params) const {
  Spec().CheckValid(Spec().Complete(params), cv::Size());
  return MatcherRegistry::Instance().Create("opencv-bm")->Ros2Parameters(params);
}

}  // namespace stereoloop::matchers

STEREOLOOP_REGISTER_MATCHER(stereoloop::matchers::FastBm, "fast-bm",
                            "Staged block matcher: exactly OpenCV 4.6 StereoBM's disparities "
                            "(same parameters), with cached stages so that decision-only "
                            "changes (uniqueness, texture, speckle, LR) cost a fraction")
