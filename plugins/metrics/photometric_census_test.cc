#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "metrics/metric_test_util.h"

namespace stereoloop::metrics {
namespace {

using testing::ConstantDisparity;
using testing::Evaluate;

// Random texture in [0, 200); the right view shows left x at x - 3, brightened by `offset`.
StereoPair Shifted(int offset) {
  cv::RNG rng(11);
  cv::Mat wide(30, 63, CV_8UC1);
  rng.fill(wide, cv::RNG::UNIFORM, 0, 200);
  StereoPair pair;
  pair.name = "shifted";
  pair.left = wide.colRange(0, 60).clone();
  pair.right = wide.colRange(3, 63).clone() + offset;
  return pair;
}

TEST(PhotometricCensusTest, TrueDisparityHasZeroDistanceEvenUnderABrightnessOffset) {
  const cv::Size size(60, 30);
  for (int offset : {0, 40}) {
    const StereoPair pair = Shifted(offset);
    const MetricValue v = Evaluate("photometric-census", Observation(pair, ConstantDisparity(size, 3.0f)));
    ASSERT_TRUE(v.defined()) << v.undefined_reason;
    EXPECT_EQ(v.value, 0.0) << "offset " << offset;
  }
  // The absolute difference sees the offset; the census does not.
  EXPECT_NEAR(Evaluate("photometric-error", Observation(Shifted(40), ConstantDisparity(size, 3.0f))).value,
              40.0, 1e-4);
}

TEST(PhotometricCensusTest, WrongDisparityOnRandomTextureIsAboutHalfTheBits) {
  const StereoPair pair = Shifted(0);
  const MetricValue v =
      Evaluate("photometric-census", Observation(pair, ConstantDisparity(cv::Size(60, 30), 7.0f)));
  ASSERT_TRUE(v.defined());
  // Independent textures: each of the 24 bits differs with probability about 1/2.
  EXPECT_GT(v.value, 9.0);
  EXPECT_LT(v.value, 15.0);
}

TEST(PhotometricCensusTest, UndefinedWithoutAMatchInside) {
  const StereoPair pair = Shifted(0);
  EXPECT_FALSE(Evaluate("photometric-census", Observation(pair, ConstantDisparity(cv::Size(60, 30), 70.0f)))
                   .defined());
}

}  // namespace
}  // namespace stereoloop::metrics
