#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "metrics/metric_test_util.h"

namespace stereoloop::metrics {
namespace {

using testing::ConstantDisparity;
using testing::Evaluate;

// I_L(x) = 10 x and I_R(x) = 10 x + 25: right pixel x shows what the left shows at x + 2.5.
StereoPair Ramps(cv::Size size) {
  StereoPair pair;
  pair.name = "ramps";
  pair.left.create(size, CV_8UC1);
  pair.right.create(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      pair.left.at<uchar>(y, x) = static_cast<uchar>(10 * x);
      pair.right.at<uchar>(y, x) = static_cast<uchar>(10 * x + 25);
    }
  }
  return pair;
}

TEST(PhotometricErrorTest, SubPixelWarpOfALinearRampIsExact) {
  const cv::Size size(20, 3);
  const StereoPair pair = Ramps(size);
  Disparity d = ConstantDisparity(size, 2.5f);
  // An invalid pixel with a wrong value does not count.
  d.value.at<float>(1, 10) = 7.0f;
  d.valid.at<uchar>(1, 10) = 0;
  const MetricValue v = Evaluate("photometric-error", Observation(pair, d));
  ASSERT_TRUE(v.defined()) << v.undefined_reason;
  EXPECT_NEAR(v.value, 0.0, 1e-4);
}

TEST(PhotometricErrorTest, WrongDisparityGivesTheRampOffset) {
  const cv::Size size(20, 3);
  const StereoPair pair = Ramps(size);
  // d = 2: I_R(x - 2) = 10 x + 5, off by 5 grey levels wherever x - 2 is inside the image.
  EXPECT_NEAR(Evaluate("photometric-error", Observation(pair, ConstantDisparity(size, 2.0f))).value, 5.0,
              1e-4);
  // Mixed: half the pixels at 2.5 (error 0), half at 3.5 (I_R(x - 3.5) = 10 x - 10: error 10).
  Disparity d = ConstantDisparity(size, 2.5f);
  d.value.colRange(10, 20).setTo(3.5f);
  EXPECT_NEAR(Evaluate("photometric-error", Observation(pair, d)).value, 10.0 * 30 / (30 + 21),
              1e-4);  // Columns 3..9 (7 x 3 px) at 0, columns 10..19 (30 px) at 10.
}

TEST(PhotometricErrorTest, MatchesOutsideTheRightImageAreNotCounted) {
  const cv::Size size(6, 1);
  const StereoPair pair = Ramps(size);
  EXPECT_FALSE(Evaluate("photometric-error", Observation(pair, ConstantDisparity(size, 9.0f))).defined());
  Disparity none = ConstantDisparity(size, 1.0f);
  none.valid.setTo(0);
  EXPECT_FALSE(Evaluate("photometric-error", Observation(pair, none)).defined());
}

TEST(PhotometricErrorTest, Info) {
  const MetricInfo info = MetricRegistry::Instance().Create("photometric-error")->Info();
  EXPECT_EQ(info.direction, Direction::kMinimize);
  EXPECT_FALSE(info.needs_ground_truth);
}

}  // namespace
}  // namespace stereoloop::metrics
