// fast-bm against opencv-bm (cv::StereoBM of OpenCV 4.6), pixel for pixel: real pairs from the
// data folder and synthetic scenes, a seeded random matrix of parameter vectors over the whole
// spec, and the corners of the domain. Required: identical valid masks and identical values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "matchers/fast_bm.h"
#include "stereoloop/matcher.h"
#include "stereoloop/registry.h"
#include "stereoloop/simd.h"
#include "stereoloop/scene.h"
#include "test_util.h"

namespace stereoloop {
namespace {

struct Scene {
  std::string label;
  StereoPair pair;
};

// Loaded once: the real pairs as stored (no downscaling) and synthetic ones, among them an odd
// width and an odd height (BM's pre-filter and cost layout both have odd-size cases).
const std::vector<Scene>& Scenes() {
  static const std::vector<Scene> scenes = [] {
    std::vector<Scene> s;
    for (const char* folder :
         {"middlebury2001_2003/teddy", "middlebury2001_2003/cones", "middlebury2006/Aloe",
          "middlebury2006/Bowling1", "middlebury2006/Midd1", "kitti2012/000070",
          "middlebury2014_Q/Motorcycle"}) {
      s.push_back({folder, LoadScene(testing::DataPath(folder).string())});
    }
    s.push_back({"synthetic", LoadScene("synthetic")});
    s.push_back({"synthetic-odd", LoadScene("synthetic:width=203,height=151,seed=5")});
    return s;
  }();
  return scenes;
}

struct Comparison {
  long pixels = 0;
  long differing = 0;  // Pixels whose validity or value differ.
  std::string first;   // Where the first difference is, for the failure message.
};

Comparison Compare(const Disparity& expected, const Disparity& actual) {
  Comparison c;
  c.pixels = static_cast<long>(expected.value.total());
  for (int y = 0; y < expected.value.rows; ++y) {
    for (int x = 0; x < expected.value.cols; ++x) {
      const bool ve = expected.valid.at<uchar>(y, x) != 0;
      const bool va = actual.valid.at<uchar>(y, x) != 0;
      const float de = expected.value.at<float>(y, x), da = actual.value.at<float>(y, x);
      if (ve != va || (ve && de != da)) {
        if (c.differing == 0) {
          c.first = "(" + std::to_string(x) + "," + std::to_string(y) + "): opencv-bm " +
                    (ve ? std::to_string(de) : "invalid") + ", fast-bm " +
                    (va ? std::to_string(da) : "invalid");
        }
        ++c.differing;
      }
    }
  }
  return c;
}

// The one case that cannot match: OpenCV 4.6's 32-bit search kernel (taken unless
// preFilterCap <= 31 and blockSize <= 21) stores each pixel's cost through an int pointer into
// its CV_16S cost matrix, with the row step of a 32-bit matrix. Its left-right check
// (disp12MaxDiff >= 0) then compares half-words of neighbouring pixels' costs, costs spilled
// from other rows and, where nothing was written, whatever the buffer held, while stripes
// written by other threads race for the shared rows: its result even changes with
// cv::setNumThreads. fast-bm gives the check the true best SAD, as the 16-bit kernel does; the
// two agree on all but a few pixels next to occlusions.
bool OpenCvCostLayoutCase(const ParameterSet& complete) {
  const bool shorts = complete.at("preFilterCap") <= 31 && complete.at("blockSize") <= 21;
  return !shorts && complete.at("disp12MaxDiff") >= 0;
}
// Measured over the matrix below (2 threads): 93 of 95 such vectors identical, the worst
// 0.99255 of its pixels (Bowling1, minDisparity 151, blockSize 141).
constexpr double kCostLayoutMinShare = 0.99;

struct Tally {
  int exact_cases = 0;       // Required to be identical, and were (else the test failed).
  int layout_cases = 0;      // The cost-layout case ...
  int layout_identical = 0;  // ... and how many of those came out identical anyway.
  double worst_layout_share = 1.0;
};

// Runs both matchers and expects the same map (or, in the cost-layout case, nearly the same).
void ExpectSame(const Scene& scene, const ParameterSet& params, Matcher* fast, Tally* tally) {
  const auto reference = MatcherRegistry::Instance().Create("opencv-bm");
  const Disparity expected = reference->Compute(scene.pair, params);
  const Disparity actual = fast->Compute(scene.pair, params);
  ASSERT_EQ(actual.value.size(), expected.value.size());
  const Comparison c = Compare(expected, actual);
  const ParameterSet complete = fast->Spec().Complete(params);
  const std::string what = scene.label + " with " + FormatParameters(fast->Spec(), complete) +
                           ": " + std::to_string(c.differing) + " of " + std::to_string(c.pixels) +
                           " pixels differ, first at " + c.first;
  if (OpenCvCostLayoutCase(complete)) {
    const double share = 1.0 - static_cast<double>(c.differing) / static_cast<double>(c.pixels);
    ++tally->layout_cases;
    if (c.differing == 0) ++tally->layout_identical;
    tally->worst_layout_share = std::min(tally->worst_layout_share, share);
    EXPECT_GE(share, kCostLayoutMinShare) << "(OpenCV cost-layout case) " << what;
  } else {
    ++tally->exact_cases;
    EXPECT_EQ(c.differing, 0) << what;
  }
}

// A uniformly drawn legal value of every parameter, redrawn until the spec's rules hold for
// the image.
ParameterSet DrawParameters(const ParameterSpec& spec, cv::Size image, std::mt19937* rng) {
  for (;;) {
    ParameterSet v;
    for (const Parameter& p : spec.parameters()) {
      if (p.kind == ParameterKind::kChoice) {
        std::uniform_int_distribution<std::size_t> pick(0, p.choices.size() - 1);
        v[p.name] = p.choices[pick(*rng)].first;
        continue;
      }
      const long n = p.LatticeSize();
      std::uniform_int_distribution<long> pick(0, n - 1);
      v[p.name] = p.Snap(p.lo + static_cast<double>(pick(*rng)) * p.LatticeStep());
    }
    std::string why;
    if (spec.Validate(v, image, &why)) return v;
  }
}

// A test at one SIMD level (stereoloop/simd.h), LevelOf(its parameter), and the level before
// restored after it: fast-bm's search has a 128-bit and an AVX2 path, and both must give
// cv::StereoBM's maps. Each test makes its own matchers, so no stage cache carries a map from
// one level to the other.
template <typename Param, SimdLevel (*LevelOf)(const Param&)>
class AtSimdLevel : public ::testing::TestWithParam<Param> {
 protected:
  void SetUp() override {
    previous_ = ActiveSimdLevel();
    const SimdLevel level = LevelOf(this->GetParam());
    ASSERT_EQ(SetSimdLevel(level), level);
  }
  void TearDown() override { SetSimdLevel(previous_); }

 private:
  SimdLevel previous_ = SimdLevel::kBaseline;
};

SimdLevel TheLevel(const SimdLevel& level) { return level; }

// Every SIMD level this machine has.
class FastBmParity : public AtSimdLevel<SimdLevel, TheLevel> {};

std::vector<SimdLevel> SupportedLevels() {
  std::vector<SimdLevel> levels = {SimdLevel::kBaseline};
  if (SupportedSimdLevel() == SimdLevel::kAvx2) levels.push_back(SimdLevel::kAvx2);
  return levels;
}

INSTANTIATE_TEST_SUITE_P(Simd, FastBmParity, ::testing::ValuesIn(SupportedLevels()),
                         [](const ::testing::TestParamInfo<SimdLevel>& info) {
                           return std::string(SimdLevelName(info.param));
                         });

// The random matrix in parts of kPartVectors, each a test of its own, so that the shards of the
// suite share them (under the sanitizers one part of 200 vectors ran 150 s, a third of its shard
// time); each part replays the generator's draws before it, so the parts together are the one
// sequence of kVectors.
constexpr int kVectors = 200;
constexpr int kParts = 4;
constexpr int kPartVectors = kVectors / kParts;

SimdLevel LevelOfPart(const std::tuple<SimdLevel, int>& level_and_part) {
  return std::get<0>(level_and_part);
}

// Every SIMD level this machine has, times the parts.
class FastBmParityPart : public AtSimdLevel<std::tuple<SimdLevel, int>, LevelOfPart> {};

INSTANTIATE_TEST_SUITE_P(
    Simd, FastBmParityPart,
    ::testing::Combine(::testing::ValuesIn(SupportedLevels()), ::testing::Range(0, kParts)),
    [](const ::testing::TestParamInfo<std::tuple<SimdLevel, int>>& info) {
      return std::string(SimdLevelName(std::get<0>(info.param))) + "_part" +
             std::to_string(std::get<1>(info.param));
    });

// Even-numbered vectors are drawn from the whole domain; odd-numbered ones from the box where
// OpenCV runs its 16-bit kernel (blockSize <= 21, preFilterCap <= 31), which uniform draws over
// the whole domain would visit only once in ~40 draws although it holds the usual settings.
TEST_P(FastBmParityPart, RandomParameterMatrixOnRealAndSyntheticPairs) {
  const int part = std::get<1>(GetParam());
  const int first = part * kPartVectors, end = first + kPartVectors;
  const auto& scenes = Scenes();
  std::mt19937 rng(20261213);
  std::map<std::string, std::unique_ptr<Matcher>> fast;
  Tally tally;
  for (int i = 0; i < end; ++i) {
    const Scene& scene = scenes[static_cast<std::size_t>(i) % scenes.size()];
    auto& m = fast[scene.label];
    if (!m) m = MatcherRegistry::Instance().Create("fast-bm");
    ParameterSet v = DrawParameters(m->Spec(), scene.pair.size(), &rng);
    while (i % 2 == 1 && (v.at("blockSize") > 21 || v.at("preFilterCap") > 31)) {
      v = DrawParameters(m->Spec(), scene.pair.size(), &rng);
    }
    if (i < first) continue;  // Another part's vector: drawn only to keep the sequence.
    // Every fourth vector without the two filters that need BM's 16-bit map, which fast-bm
    // then skips (uniform draws almost never turn both off).
    if (i % 4 == 3) {
      v["speckleWindowSize"] = 0;
      v["disp12MaxDiff"] = -1;
    }
    ExpectSame(scene, v, m.get(), &tally);
  }
  EXPECT_EQ(tally.exact_cases + tally.layout_cases, kPartVectors);
  EXPECT_GE(tally.exact_cases, kPartVectors / 2);
  std::printf(
      "fast-bm parity, vectors %d-%d: %d of %d in the exact domain, all identical; %d OpenCV "
      "cost-layout cases, %d of them identical, worst share of identical pixels %.5f\n",
      first, end - 1, tally.exact_cases, kPartVectors, tally.layout_cases,
      tally.layout_identical, tally.worst_layout_share);
}

// The largest odd blockSize the spec's rules allow on `pair` with the other values of `v`.
int LargestBlock(const ParameterSpec& spec, const StereoPair& pair, ParameterSet v) {
  for (int b = 255; b >= 5; b -= 2) {
    v["blockSize"] = b;
    std::string why;
    if (spec.Validate(spec.Complete(v), pair.size(), &why)) return b;
  }
  return 5;
}

// The corners of the domain and the settings with a special path in BM, on pairs of even and
// odd widths and heights. The decision-only corners run after one another on one fast-bm, so
// they also exercise the stage caches.
TEST_P(FastBmParity, CornersOfTheDomain) {
  const std::vector<ParameterSet> corners = {
      {},
      {{"blockSize", 5}},
      {{"blockSize", 5}, {"preFilterCap", 1}},
      {{"preFilterCap", 63}},
      {{"preFilterCap", 63}, {"blockSize", 5}, {"textureThreshold", 0}},
      {{"preFilterCap", 1}, {"uniquenessRatio", 0}, {"textureThreshold", 0}},
      {{"uniquenessRatio", 0}},
      {{"uniquenessRatio", 100}},
      {{"uniquenessRatio", 1}, {"textureThreshold", 0}},
      {{"textureThreshold", 10000}},
      {{"speckleWindowSize", 200}, {"speckleRange", 16}},
      {{"speckleWindowSize", 1000}, {"speckleRange", 0}},
      {{"speckleWindowSize", 30}, {"speckleRange", 256}, {"uniquenessRatio", 0}},
      {{"disp12MaxDiff", 0}},
      {{"disp12MaxDiff", 1}, {"speckleWindowSize", 100}, {"speckleRange", 32}},
      {{"disp12MaxDiff", 128}, {"uniquenessRatio", 0}, {"textureThreshold", 0}},
      {{"minDisparity", -16}, {"numDisparities", 32}},
      {{"minDisparity", -64}, {"numDisparities", 64}, {"disp12MaxDiff", 2}},
      {{"minDisparity", -100}, {"numDisparities", 48}, {"blockSize", 7}},
      {{"minDisparity", 17}, {"numDisparities", 16}, {"disp12MaxDiff", 0}},
      {{"minDisparity", 60}, {"numDisparities", 32}, {"blockSize", 5}},
      {{"numDisparities", 16}, {"blockSize", 11}},
      {{"numDisparities", 128}, {"blockSize", 15}, {"disp12MaxDiff", 3}},
      // A range without a loop of its own in the AVX2 kernels (their generic path).
      {{"minDisparity", 3}, {"numDisparities", 80}, {"blockSize", 9}},
      {{"preFilterType", 0}},
      {{"preFilterType", 0}, {"preFilterSize", 5}, {"preFilterCap", 63}},
      {{"preFilterType", 0}, {"preFilterSize", 101}, {"blockSize", 7}},
      {{"preFilterType", 0}, {"preFilterSize", 255}, {"preFilterCap", 1}},
  };
  Tally tally;
  int skipped = 0;
  for (const char* label :
       {"middlebury2001_2003/teddy", "middlebury2006/Bowling1", "synthetic-odd"}) {
    const Scene* scene = nullptr;
    for (const Scene& s : Scenes()) {
      if (s.label == label) scene = &s;
    }
    ASSERT_NE(scene, nullptr) << label;
    const auto fast = MatcherRegistry::Instance().Create("fast-bm");
    std::vector<ParameterSet> cases = corners;
    // The largest block that fits, with the narrowest range, and with the default one.
    for (ParameterSet v : {ParameterSet{{"numDisparities", 16}}, ParameterSet{}}) {
      v["blockSize"] = LargestBlock(fast->Spec(), scene->pair, v);
      cases.push_back(v);
      v["uniquenessRatio"] = 0;
      v["speckleWindowSize"] = 100;
      v["speckleRange"] = 16;
      cases.push_back(v);
    }
    for (const ParameterSet& v : cases) {
      std::string why;
      if (!fast->Spec().Validate(fast->Spec().Complete(v), scene->pair.size(), &why)) {
        ++skipped;  // E.g. preFilterSize 255 above the height of a small pair.
        continue;
      }
      ExpectSame(*scene, v, fast.get(), &tally);
    }
  }
  EXPECT_LE(skipped, 3);
  EXPECT_GT(tally.exact_cases, 80);
  std::printf(
      "fast-bm corners: %d exact cases identical; %d cost-layout cases, %d identical, "
      "worst share %.5f; %d skipped (outside the spec for the pair)\n",
      tally.exact_cases, tally.layout_cases, tally.layout_identical, tally.worst_layout_share,
      skipped);
}

}  // namespace
}  // namespace stereoloop
