// fast-bm's batch decisions: every map of a batch is Compute's, and the one-pass sums are the sums
// over each point's own valid mask.
#include "matchers/fast_bm_batch.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <vector>

#include "matchers/fast_bm.h"
#include "stereoloop/error.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace stereoloop::matchers {
namespace fast_bm_batch_test {
namespace {

const StereoPair& Pair() {
  static const StereoPair pair = LoadScene("synthetic:width=200,height=150");
  return pair;
}

bool SameMap(const Disparity& a, const Disparity& b) {
  if (a.value.size() != b.value.size() || cv::countNonZero(a.valid != b.valid) != 0) return false;
  return cv::countNonZero((a.value != b.value) & a.valid) == 0;
}

// A uniquenessRatio x textureThreshold grid at blockSize 9, with the ends of both domains.
std::vector<ParameterSet> Grid(ParameterSet base) {
  std::vector<ParameterSet> points;
  for (int t : {0, 1, 5, 20, 100, 400, 10000}) {
    for (int u : {0, 1, 7, 15, 40, 99, 100}) {
      ParameterSet p = base;
      p["textureThreshold"] = t;
      p["uniquenessRatio"] = u;
      points.push_back(p);
    }
  }
  return points;
}

const ParameterSet kBase = {{"numDisparities", 32}, {"blockSize", 9}};

TEST(FastBmBatch, EveryMapIsComputesMap) {
  FastBm batched, single;
  std::vector<ParameterSet> points = Grid(kBase);
  // Points with the left-right check and the speckle filter: their values differ.
  ParameterSet lr = kBase, speckle = kBase;
  lr["disp12MaxDiff"] = 1;
  speckle["speckleWindowSize"] = 50;
  speckle["speckleRange"] = 2;
  points.push_back(lr);
  points.push_back(speckle);
  const auto batch = batched.DecideBatch(Pair(), points);
  ASSERT_EQ(batch->size(), static_cast<int>(points.size()));
  EXPECT_FALSE(batch->MasksOnly());
  for (int k = 0; k < batch->size(); ++k) {
    EXPECT_TRUE(SameMap(batch->Map(k), single.Compute(Pair(), points[static_cast<std::size_t>(k)])))
        << "point " << k;
  }
  EXPECT_EQ(batched.stats().search_runs, 1);
  EXPECT_EQ(batched.stats().batches, 1);
  EXPECT_THROW(batch->Map(batch->size()), InvalidArgument);
}

// The pair with noise on the right view (sigma 6 grey levels, seeded): its maps have speckles
// of every size, so that the filter removes some components and keeps others.
const StereoPair& NoisyPair() {
  static const StereoPair pair = [] {
    StereoPair p = Pair();
    cv::Mat noise(p.right.size(), CV_16SC1);
    cv::theRNG().state = 11;
    cv::randn(noise, 0.0, 6.0);
    cv::Mat right;
    p.right.convertTo(right, CV_16S);
    right += noise;
    cv::Mat noisy;  // A buffer of its own: p.right still shares Pair()'s.
    right.convertTo(noisy, CV_8U);
    p.right = noisy;
    return p;
  }();
  return pair;
}

// The terms every sums test adds up: ones (the count again), uniform noise in [-1, 1) (seeded)
// and an indicator of its positive pixels (CV_8UC1: non-zero counts 1).
struct Terms {
  cv::Mat ones, noise, positive;
  std::vector<cv::Mat> all() const { return {ones, noise, positive}; }
};
Terms MakeTerms(cv::Size size, int seed) {
  Terms t;
  t.ones = cv::Mat(size, CV_64FC1, cv::Scalar::all(1.0));
  t.noise.create(size, CV_64FC1);
  cv::theRNG().state = static_cast<uint64>(seed);
  cv::randu(t.noise, -1.0, 1.0);
  cv::compare(t.noise, 0.0, t.positive, cv::CMP_GT);
  return t;
}

// Expects the batch's SumValid over `region` to be, for each point, the count of its own map's
// valid pixels there and the sums of the terms over them.
void ExpectSumsOverMasks(const StereoPair& pair, const std::vector<ParameterSet>& points,
                         const DecisionBatch& batch, const cv::Rect& region, const Terms& terms) {
  const ValidSums sums = batch.SumValid(region, terms.all());
  FastBm single;
  ASSERT_EQ(sums.count.size(), points.size());
  cv::Mat in_region = cv::Mat::zeros(pair.size(), CV_8UC1);
  in_region(region & cv::Rect(cv::Point(0, 0), pair.size())).setTo(255);
  for (std::size_t k = 0; k < points.size(); ++k) {
    const Disparity d = single.Compute(pair, points[k]);
    const cv::Mat valid = d.valid & in_region;
    EXPECT_EQ(sums.count[k], cv::countNonZero(valid)) << "point " << k;
    EXPECT_EQ(sums.sums[k][0], sums.count[k]) << "an integer term sums exactly";
    cv::Mat weight;
    valid.convertTo(weight, CV_64FC1, 1.0 / 255.0);
    EXPECT_NEAR(sums.sums[k][1], cv::sum(terms.noise.mul(weight))[0], 1e-9) << "point " << k;
    EXPECT_EQ(sums.sums[k][2], cv::countNonZero(terms.positive & valid)) << "point " << k;
  }
}

TEST(FastBmBatch, SumsAreTheSumsOverEachPointsMask) {
  FastBm batched;
  const std::vector<ParameterSet> points = Grid(kBase);
  const auto batch = batched.DecideBatch(Pair(), points);
  ASSERT_TRUE(batch->MasksOnly());
  const cv::Size size = Pair().size();
  const Terms terms = MakeTerms(size, 7);
  // A region that cuts through the valid area, and the whole image.
  for (const cv::Rect region : {cv::Rect(13, 7, 150, 120), cv::Rect(0, 0, size.width, size.height)}) {
    ExpectSumsOverMasks(Pair(), points, *batch, region, terms);
  }
  // The smallest uniqueness and texture keep more pixels than the largest.
  const ValidSums all = batch->SumValid(cv::Rect(0, 0, size.width, size.height), {});
  EXPECT_GT(all.count.front(), all.count.back());
  EXPECT_THROW(batch->SumValid(cv::Rect(0, 0, 10, 10), {cv::Mat(size, CV_32FC1)}),
               InvalidArgument);
  EXPECT_THROW(batch->SumValid(cv::Rect(0, 0, 10, 10), {cv::Mat(10, 10, CV_8UC1)}),
               InvalidArgument);
}

TEST(FastBmBatch, SpeckleFilterSumsAreTheSumsOverEachPointsMask) {
  const StereoPair& pair = NoisyPair();
  const cv::Size size = pair.size();
  const Terms terms = MakeTerms(size, 5);
  // speckleRange 0 (equal values only), 2 and 32 (two pixels); windows from 1 pixel to the
  // largest the spec allows, and 0 (no filter) in the same batch.
  for (int range : {0, 2, 32}) {
    std::vector<ParameterSet> points;
    for (int window : {0, 1, 4, 50, 200, 1000}) {
      // 0 and 1 reject the same pixels, and share a pass, unless some window is flat (a texture
      // sum of 0).
      for (int t : {0, 1, 20, 400}) {
        for (int u : {0, 5, 15, 60, 100}) {
          ParameterSet p = kBase;
          p["speckleWindowSize"] = window;
          p["speckleRange"] = range;
          p["textureThreshold"] = t;
          p["uniquenessRatio"] = u;
          points.push_back(p);
        }
      }
    }
    FastBm batched;
    const auto batch = batched.DecideBatch(pair, points);
    ASSERT_FALSE(batch->MasksOnly());
    for (const cv::Rect region : {cv::Rect(13, 7, 150, 120), cv::Rect(0, 0, size.width, size.height)}) {
      SCOPED_TRACE("speckleRange " + std::to_string(range));
      ExpectSumsOverMasks(pair, points, *batch, region, terms);
    }
    // The filter removed something: a window keeps fewer pixels than no filter.
    const ValidSums whole = batch->SumValid(cv::Rect(0, 0, size.width, size.height), {});
    EXPECT_LT(whole.count[3 * 20], whole.count[0]) << "window 50 at u = 0, t = 0";
  }
}

TEST(FastBmBatch, SumsWithTheLeftRightCheckAreMadeMapByMap) {
  // The left-right check's mask is not a threshold on stored numbers, nor are two speckle
  // ranges' components one union-find's: such batches are summed over each point's map.
  const StereoPair& pair = NoisyPair();
  const cv::Size size = pair.size();
  const Terms terms = MakeTerms(size, 9);
  ParameterSet lr = kBase, speckle2 = kBase, speckle8 = kBase;
  lr["disp12MaxDiff"] = 1;
  speckle2["speckleWindowSize"] = speckle8["speckleWindowSize"] = 20;
  speckle2["speckleRange"] = 2;
  speckle8["speckleRange"] = 8;
  for (const std::vector<ParameterSet>& points :
       {std::vector<ParameterSet>{kBase, lr, speckle2}, std::vector<ParameterSet>{speckle2, speckle8}}) {
    FastBm batched;
    const auto batch = batched.DecideBatch(pair, points);
    const cv::Rect region(3, 4, 170, 130);
    ExpectSumsOverMasks(pair, points, *batch, region, terms);
    EXPECT_THROW(batch->SumValid(region, {cv::Mat(size, CV_32FC1)}), InvalidArgument);
  }
}

TEST(FastBmBatch, RefusesPointsOfAnotherSearch) {
  FastBm m;
  ParameterSet other = kBase;
  other["blockSize"] = 11;
  try {
    m.DecideBatch(Pair(), {kBase, other});
    FAIL() << "points of two searches were accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("blockSize"), std::string::npos) << e.what();
  }
  EXPECT_THROW(m.DecideBatch(Pair(), {}), InvalidArgument);
  ParameterSet bad = kBase;
  bad["blockSize"] = 4;  // Even.
  EXPECT_THROW(m.DecideBatch(Pair(), {bad}), InvalidArgument);
  // A matcher without batch decisions says so.
  EXPECT_THROW(MatcherRegistry::Instance().Create("opencv-bm")->DecideBatch(Pair(), {kBase}),
               InvalidArgument);
}

}  // namespace
}  // namespace fast_bm_batch_test
}  // namespace stereoloop::matchers
