// Unit tests of fast-bm's stages and caches. Pixel parity with opencv-bm over the whole domain is
// tests/fast_bm_parity_test.cc; here a few comparisons check that caching never changes a map.
#include "matchers/fast_bm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "stereoloop/observation.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"
#include "stereoloop/simd.h"

namespace stereoloop::matchers {
namespace {

const StereoPair& Pair() {
  static const StereoPair pair = LoadScene("synthetic:width=160,height=120");
  return pair;
}

// Same valid pixels with the same values (values at invalid pixels are unspecified).
bool SameMap(const Disparity& a, const Disparity& b) {
  if (a.value.size() != b.value.size() || cv::countNonZero(a.valid != b.valid) != 0) return false;
  const cv::Mat differ = (a.value != b.value) & a.valid;
  return cv::countNonZero(differ) == 0;
}

Disparity Reference(const StereoPair& pair, const ParameterSet& params) {
  return MatcherRegistry::Instance().Create("opencv-bm")->Compute(pair, params);
}

struct Runs {
  long prefilter, search, decide;
};

Runs RunsOf(const FastBm& m) {
  return {m.stats().prefilter_runs, m.stats().search_runs, m.stats().decide_runs};
}

#define EXPECT_RUNS(m, p, s, d)               \
  do {                                        \
    const Runs r = RunsOf(m);                 \
    EXPECT_EQ(r.prefilter, p) << "prefilter"; \
    EXPECT_EQ(r.search, s) << "search";       \
    EXPECT_EQ(r.decide, d) << "decide";       \
  } while (0)

TEST(FastBmTest, SharesOpenCvBmsSpecUnderItsOwnName) {
  FastBm m;
  const ParameterSpec& bm = MatcherRegistry::Instance().Create("opencv-bm")->Spec();
  EXPECT_EQ(m.Spec().owner(), "fast-bm");
  ASSERT_EQ(m.Spec().parameters().size(), bm.parameters().size());
  for (std::size_t i = 0; i < bm.parameters().size(); ++i) {
    EXPECT_EQ(m.Spec().parameters()[i].name, bm.parameters()[i].name);
    EXPECT_EQ(m.Spec().parameters()[i].default_value, bm.parameters()[i].default_value);
  }
  EXPECT_EQ(m.Spec().rules().size(), bm.rules().size());
}

TEST(FastBmTest, DecisionOnlyChangesRerunOnlyStageThree) {
  FastBm m;
  ParameterSet v;
  m.Compute(Pair(), v);
  EXPECT_RUNS(m, 1, 1, 1);
  for (const auto& [name, value] :
       std::vector<std::pair<std::string, double>>{{"uniquenessRatio", 30},
                                                   {"textureThreshold", 200},
                                                   {"speckleWindowSize", 50},
                                                   {"speckleRange", 32},
                                                   {"disp12MaxDiff", 1}}) {
    v[name] = value;
    const Disparity d = m.Compute(Pair(), v);
    EXPECT_TRUE(SameMap(d, Reference(Pair(), v))) << name;
  }
  EXPECT_RUNS(m, 1, 1, 6);
  // preFilterSize is unused with XSOBEL: nothing to redo.
  v["preFilterSize"] = 21;
  m.Compute(Pair(), v);
  EXPECT_RUNS(m, 1, 1, 7);
  // Stage-2 parameters redo the search only.
  v["blockSize"] = 9;
  m.Compute(Pair(), v);
  EXPECT_RUNS(m, 1, 2, 8);
  v["numDisparities"] = 32;
  m.Compute(Pair(), v);
  EXPECT_RUNS(m, 1, 3, 9);
  // Stage-1 parameters redo everything.
  v["preFilterCap"] = 40;
  m.Compute(Pair(), v);
  EXPECT_RUNS(m, 2, 4, 10);
  v["preFilterType"] = 0;
  m.Compute(Pair(), v);
  EXPECT_RUNS(m, 3, 5, 11);
  // Back to an earlier setting: both stages come from the cache.
  v["preFilterType"] = 1;
  v["uniquenessRatio"] = 5;
  // preFilterCap 40 takes OpenCV's 32-bit kernel, whose left-right check is not reproducible
  // (see the parity test): compare without it.
  v["disp12MaxDiff"] = -1;
  const Disparity d = m.Compute(Pair(), v);
  EXPECT_RUNS(m, 3, 5, 12);
  EXPECT_TRUE(SameMap(d, Reference(Pair(), v)));
}

TEST(FastBmTest, NewImageContentInvalidatesTheCache) {
  FastBm m;
  StereoPair pair = Pair();
  m.Compute(pair, {});
  // Same content in new buffers: still cached (the key is the content, not the address).
  StereoPair copy = pair;
  copy.left = pair.left.clone();
  copy.right = pair.right.clone();
  m.Compute(copy, {});
  EXPECT_RUNS(m, 1, 1, 2);
  // One pixel edited in place: a new frame.
  copy.right.at<uchar>(60, 80) ^= 0x55;
  const Disparity d = m.Compute(copy, {});
  EXPECT_RUNS(m, 2, 2, 3);
  EXPECT_TRUE(SameMap(d, Reference(copy, {})));
  // A different scene of another size.
  const StereoPair other = LoadScene("synthetic:width=128,height=96,seed=9");
  EXPECT_TRUE(SameMap(m.Compute(other, {}), Reference(other, {})));
  EXPECT_RUNS(m, 3, 3, 4);
}

// A TBB sweep over uniquenessRatio with one clone per thread, as MatcherPlant runs it: the
// clones share stages 1-2 (computed once in total) and give exactly the serial maps.
TEST(FastBmTest, ClonesShareTheCacheAndMatchASerialSweep) {
  const FastBm prototype;
  constexpr int kValues = 101;
  std::vector<Disparity> parallel(kValues);
  tbb::enumerable_thread_specific<std::unique_ptr<Matcher>> clones(
      [&prototype] { return prototype.Clone(); });
  tbb::parallel_for(0, kValues, [&](int u) {
    parallel[static_cast<std::size_t>(u)] =
        clones.local()->Compute(Pair(), {{"uniquenessRatio", u}, {"textureThreshold", 20}});
  });
  long searches = 0, prefilters = 0;
  for (const auto& c : clones) {
    searches += static_cast<const FastBm&>(*c).stats().search_runs;
    prefilters += static_cast<const FastBm&>(*c).stats().prefilter_runs;
  }
  EXPECT_EQ(searches, 1);
  EXPECT_EQ(prefilters, 1);
  EXPECT_EQ(prototype.cache()->searches.size(), 1u);

  FastBm serial;
  for (int u = 0; u < kValues; u += 10) {
    const ParameterSet v = {{"uniquenessRatio", u}, {"textureThreshold", 20}};
    const Disparity s = serial.Compute(Pair(), v);
    EXPECT_TRUE(SameMap(parallel[static_cast<std::size_t>(u)], s)) << "uniquenessRatio " << u;
    EXPECT_TRUE(SameMap(s, Reference(Pair(), v))) << "uniquenessRatio " << u;
  }
}

TEST(FastBmTest, ExposesTheUniquenessMarginOfValidPixels) {
  FastBm m;
  const Disparity d = m.Compute(Pair(), {{"uniquenessRatio", 15}});
  ASSERT_EQ(d.uniqueness_margin.type(), CV_32FC1);
  ASSERT_EQ(d.uniqueness_margin.size(), d.value.size());
  long valid = 0;
  for (int y = 0; y < d.value.rows; ++y) {
    for (int x = 0; x < d.value.cols; ++x) {
      const float margin = d.uniqueness_margin.at<float>(y, x);
      if (d.valid.at<uchar>(y, x) != 0) {
        ++valid;
        // Accepted with ratio 15: the runner-up exceeds best + floor(0.15 best) > best.
        EXPECT_GT(margin, 1.0f) << x << "," << y;
      }
    }
  }
  EXPECT_GT(valid, 1000);
  EXPECT_TRUE(Reference(Pair(), {}).uniqueness_margin.empty());
}

// Decisions on one search share its value and margin maps (Disparity is read-only), and a later
// decision never changes an earlier result's mask.
TEST(FastBmTest, DecisionsShareTheSearchMapsAndKeepTheirOwnMasks) {
  FastBm m;
  const Disparity strict = m.Compute(Pair(), {{"uniquenessRatio", 40}});
  const cv::Mat strict_valid = strict.valid.clone();
  const Disparity loose = m.Compute(Pair(), {{"uniquenessRatio", 0}});
  EXPECT_EQ(strict.value.data, loose.value.data);
  EXPECT_EQ(strict.uniqueness_margin.data, loose.uniqueness_margin.data);
  EXPECT_NE(strict.valid.data, loose.valid.data);
  EXPECT_EQ(cv::countNonZero(strict.valid != strict_valid), 0);
  EXPECT_GT(cv::countNonZero(loose.valid), cv::countNonZero(strict.valid));
  EXPECT_TRUE(SameMap(strict, Reference(Pair(), {{"uniquenessRatio", 40}})));
}

TEST(FastBmTest, ExportsAsOpenCvBm) {
  FastBm m;
  const ParameterSet v = {{"blockSize", 9}, {"uniquenessRatio", 7}};
  const auto bm = MatcherRegistry::Instance().Create("opencv-bm");
  const auto a = m.Ros2Parameters(v), b = bm->Ros2Parameters(v);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, b[i].name);
    EXPECT_EQ(a[i].value, b[i].value);
  }
}

TEST(FastBmTest, RejectsWhatOpenCvBmRejects) {
  FastBm m;
  EXPECT_ANY_THROW(m.Compute(Pair(), {{"blockSize", 4}}));
  EXPECT_ANY_THROW(m.Compute(Pair(), {{"blockSize", 121}}));  // >= image height 120.
  StereoPair colour = Pair();
  cv::cvtColor(colour.left, colour.left, cv::COLOR_GRAY2BGR);
  EXPECT_ANY_THROW(m.Compute(colour, {}));
}

TEST(FastBm, AnObservationRunsTheRightViewOnTheMatcherItIsGiven) {
  const ParameterSet p = {{"numDisparities", 32}, {"blockSize", 9}};
  FastBm left;
  const Disparity d = left.Compute(Pair(), p);
  const Observation fresh(Pair(), d, std::nullopt, MatchSource{&left, p});
  FastBm right;
  const Observation reused(Pair(), d, std::nullopt, MatchSource{&left, p, &right});
  const Disparity& a = fresh.RightDisparity();
  const Disparity& b = reused.RightDisparity();
  EXPECT_EQ(right.stats().computes, 1) << "the given matcher ran the mirrored pair";
  EXPECT_EQ(left.stats().computes, 1) << "the left matcher ran only its own map";
  EXPECT_TRUE(SameMap(a, b));
}

TEST(FastBm, RightViewFromTheCostsIsTheMirroredSearchsWinner) {
  // With the mirror-symmetric pre-filter (normalised response) and no decision tests, the right
  // view's winner taken from the left search's costs is the winner of a search on the mirrored,
  // swapped pair (whose sub-pixel step moves it by at most 9/16 px: BM rounds up by 15/256).
  const ParameterSet p = {{"numDisparities", 32}, {"blockSize", 9}, {"preFilterType", 0},
                          {"uniquenessRatio", 0}, {"textureThreshold", 0},
                          {"speckleWindowSize", 0}};
  FastBm m;
  EXPECT_TRUE(m.Compute(Pair(), p).cost_right_disparity.empty()) << "off by default";
  ASSERT_TRUE(m.SetCostRightView(true));
  const Disparity d = m.Compute(Pair(), p);
  ASSERT_EQ(d.cost_right_disparity.type(), CV_32FC1);
  ASSERT_EQ(d.cost_right_disparity.size(), Pair().size());
  StereoPair mirrored;
  cv::flip(Pair().right, mirrored.left, 1);
  cv::flip(Pair().left, mirrored.right, 1);
  FastBm other;
  const Disparity r = other.Compute(mirrored, p);
  cv::Mat value, valid;
  cv::flip(r.value, value, 1);
  cv::flip(r.valid, valid, 1);
  long compared = 0, agree = 0;
  for (int y = 0; y < value.rows; ++y) {
    for (int x = 0; x < value.cols; ++x) {
      const float mine = d.cost_right_disparity.at<float>(y, x);
      if (!valid.at<uchar>(y, x) || !std::isfinite(mine)) continue;
      ++compared;
      EXPECT_EQ(mine, std::round(mine)) << "an integer disparity at (" << x << ", " << y << ")";
      if (std::abs(value.at<float>(y, x) - mine) <= 0.5625f) ++agree;
    }
  }
  EXPECT_GT(compared, static_cast<long>(value.total() / 3));
  EXPECT_EQ(agree, compared);
}

// fast-bm's AVX2 search loops give the 128-bit loops' maps bit for bit: the disparity, its
// validity, and every cost map (best SAD, margin, curvature, the right view from the costs), on
// ranges of one and of several 32-disparity vectors, one that the AVX2 kernels run on their
// generic path (80: no loop of its own), and an odd image size.
TEST(FastBm, EverySimdLevelGivesTheSameMapsBitForBit) {
  if (SupportedSimdLevel() != SimdLevel::kAvx2) GTEST_SKIP() << "this CPU has no AVX2";
  const SimdLevel previous = ActiveSimdLevel();
  const StereoPair odd = LoadScene("synthetic:width=203,height=151,seed=5");
  for (const ParameterSet& p :
       {ParameterSet{{"numDisparities", 16}, {"blockSize", 9}},
        ParameterSet{{"numDisparities", 48}, {"blockSize", 15}, {"uniquenessRatio", 0}},
        ParameterSet{{"numDisparities", 64}, {"blockSize", 21}, {"minDisparity", -8}},
        ParameterSet{{"numDisparities", 80}, {"blockSize", 11}}}) {
    Disparity maps[2];
    for (int level = 0; level < 2; ++level) {
      SetSimdLevel(level == 0 ? SimdLevel::kBaseline : SimdLevel::kAvx2);
      FastBm m;  // A fresh cache: no map carried over from the other level.
      m.SetCostRightView(true);
      maps[level] = m.Compute(odd, p);
    }
    SetSimdLevel(previous);
    const Disparity& a = maps[0];
    const Disparity& b = maps[1];
    auto same = [](const cv::Mat& x, const cv::Mat& y) {
      if (x.size() != y.size() || x.type() != y.type()) return false;
      // NaN-aware (the right view has NaN where no pixel reaches it): compare the bytes.
      for (int r = 0; r < x.rows; ++r) {
        if (std::memcmp(x.ptr(r), y.ptr(r), x.cols * x.elemSize()) != 0) return false;
      }
      return true;
    };
    EXPECT_TRUE(same(a.value, b.value)) << p.at("numDisparities");
    EXPECT_TRUE(same(a.valid, b.valid));
    EXPECT_TRUE(same(a.uniqueness_margin, b.uniqueness_margin));
    // The integer cost maps are meaningful where the pixel is valid (outside the searched region
    // they are not written): compared there.
    auto same_where_valid = [&](const cv::Mat& x, const cv::Mat& y) {
      for (int r = 0; r < x.rows; ++r) {
        for (int c = 0; c < x.cols; ++c) {
          if (a.valid.at<uchar>(r, c) && x.at<int>(r, c) != y.at<int>(r, c)) return false;
        }
      }
      return true;
    };
    EXPECT_TRUE(same_where_valid(a.best_cost, b.best_cost));
    EXPECT_TRUE(same_where_valid(a.cost_curvature, b.cost_curvature));
    EXPECT_TRUE(same(a.cost_right_disparity, b.cost_right_disparity));
    EXPECT_GT(cv::countNonZero(a.valid), static_cast<int>(a.valid.total() / 4));
  }
}

// The search's row bands and the texture's stripes follow the thread count; the maps do not:
// 1, 2, 3 and 5 threads (one band, a band per thread, and counts that split 3 or 5 ways) give
// the same disparity, validity and texture-dependent decisions bit for bit, cv::StereoBM's. The
// synthetic pair's texture sums at blockSize 11 lie near 3300 (its gradients saturate the
// pre-filter cap), so the threshold there rejects about a quarter of the pixels on texture alone.
TEST(FastBm, TheThreadCountDoesNotChangeTheMaps) {
  const StereoPair pair = LoadScene("synthetic:width=317,height=263,seed=3");
  const ParameterSet p = {{"numDisparities", 48},
                          {"blockSize", 11},
                          {"textureThreshold", 3300},
                          {"uniquenessRatio", 5}};
  std::vector<Disparity> maps;
  for (int threads : {1, 2, 3, 5}) {
    tbb::task_arena arena(threads);
    arena.execute([&] {
      FastBm m;
      m.SetCostRightView(true);
      maps.push_back(m.Compute(pair, p));
    });
  }
  // Between a quarter and three quarters valid: the texture test decides many pixels.
  EXPECT_GT(cv::countNonZero(maps[0].valid), static_cast<int>(maps[0].valid.total() / 4));
  EXPECT_LT(cv::countNonZero(maps[0].valid), static_cast<int>(maps[0].valid.total() * 3 / 4));
  EXPECT_TRUE(SameMap(maps[0], Reference(pair, p))) << "not cv::StereoBM's map";
  for (std::size_t i = 1; i < maps.size(); ++i) {
    EXPECT_TRUE(SameMap(maps[0], maps[i])) << "thread count #" << i;
    // The best SAD is meaningful where the pixel is valid (elsewhere it may be unwritten).
    EXPECT_EQ(cv::countNonZero((maps[0].best_cost != maps[i].best_cost) & maps[0].valid), 0);
  }
}

}  // namespace
}  // namespace stereoloop::matchers
