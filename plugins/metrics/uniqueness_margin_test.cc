#include <gtest/gtest.h>

#include <limits>
#include <opencv2/core.hpp>

#include "metrics/metric_test_util.h"
#include "stereoloop/scene.h"

namespace stereoloop::metrics {
namespace {

using testing::DisparityFromMask;
using testing::Evaluate;
using testing::MakePair;

TEST(UniquenessMarginTest, ShareOfValidPixelsAtOrAboveTheLevel) {
  const cv::Size size(10, 4);
  const StereoPair pair = MakePair(size);
  cv::Mat valid(size, CV_8UC1, cv::Scalar(255));
  valid.row(3).setTo(0);  // 30 valid pixels.
  Disparity d = DisparityFromMask(valid, 8.0f);
  d.uniqueness_margin = cv::Mat(size, CV_32FC1, cv::Scalar(1.2f));
  d.uniqueness_margin.row(0).setTo(1.5f);  // At the level: counts.
  d.uniqueness_margin.at<float>(1, 0) = std::numeric_limits<float>::infinity();  // Best SAD 0.
  d.uniqueness_margin.at<float>(1, 1) = 1.4999f;                                 // Just below.
  d.uniqueness_margin.row(3).setTo(9.0f);  // Invalid pixels never count.
  const MetricValue v = Evaluate("uniqueness-margin", Observation(pair, d));
  ASSERT_TRUE(v.defined()) << v.undefined_reason;
  EXPECT_DOUBLE_EQ(v.value, 100.0 * 11.0 / 30.0);

  // Only the ROI counts: row 0 alone is all confident.
  d.roi = cv::Rect(0, 0, 10, 1);
  EXPECT_DOUBLE_EQ(Evaluate("uniqueness-margin", Observation(pair, d)).value, 100.0);
}

TEST(UniquenessMarginTest, NotApplicableWithoutCostsAndUndefinedWithoutValidPixels) {
  const cv::Size size(6, 6);
  const StereoPair pair = MakePair(size);
  const auto metric = MetricRegistry::Instance().Create("uniqueness-margin");
  EXPECT_FALSE(metric->Info().needs_ground_truth);

  const Disparity plain = DisparityFromMask(cv::Mat(size, CV_8UC1, cv::Scalar(255)), 3.0f);
  std::string why;
  EXPECT_FALSE(metric->Applicable(Observation(pair, plain), &why));
  EXPECT_NE(why.find("does not expose"), std::string::npos) << why;
  EXPECT_FALSE(metric->Evaluate(Observation(pair, plain)).defined());

  Disparity none = DisparityFromMask(cv::Mat::zeros(size, CV_8UC1), 3.0f);
  none.uniqueness_margin = cv::Mat::zeros(size, CV_32FC1);
  EXPECT_TRUE(metric->Applicable(Observation(pair, none), nullptr));
  const MetricValue v = metric->Evaluate(Observation(pair, none));
  EXPECT_FALSE(v.defined());
  EXPECT_NE(v.undefined_reason.find("no valid pixel"), std::string::npos);
}

// On a real run: opencv-bm gives no margin; fast-bm's grows with the uniqueness ratio (pixels
// with small margins are the ones a higher ratio removes) and stays defined.
TEST(UniquenessMarginTest, FollowsTheMatchersUniquenessRatio) {
  const StereoPair pair = LoadScene("synthetic:width=160,height=120");
  const auto metric = MetricRegistry::Instance().Create("uniqueness-margin");
  const auto bm = MatcherRegistry::Instance().Create("opencv-bm");
  std::string why;
  EXPECT_FALSE(metric->Applicable(Observation(pair, bm->Compute(pair, {})), &why));

  const auto fast = MatcherRegistry::Instance().Create("fast-bm");
  double previous = -1.0;
  for (double u : {0.0, 15.0, 40.0}) {
    const Observation o(pair, fast->Compute(pair, {{"uniquenessRatio", u}}));
    ASSERT_TRUE(metric->Applicable(o, &why)) << why;
    const MetricValue v = metric->Evaluate(o);
    ASSERT_TRUE(v.defined()) << v.undefined_reason;
    EXPECT_GE(v.value, previous) << "uniquenessRatio " << u;
    previous = v.value;
  }
  // At uniquenessRatio 50 every surviving pixel has margin > 1.5: all confident.
  const Observation strict(pair, fast->Compute(pair, {{"uniquenessRatio", 50.0}}));
  const MetricValue v = metric->Evaluate(strict);
  ASSERT_TRUE(v.defined()) << v.undefined_reason;
  EXPECT_DOUBLE_EQ(v.value, 100.0);
}

}  // namespace
}  // namespace stereoloop::metrics
