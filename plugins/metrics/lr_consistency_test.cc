#include <gtest/gtest.h>

#include <memory>
#include <opencv2/core.hpp>

#include "metrics/metric_test_util.h"
#include "stereoloop/matcher.h"

namespace stereoloop::metrics {
namespace {

using testing::ConstantDisparity;
using testing::Evaluate;
using testing::MakePair;

// Returns a fixed map for any pair: given the right view's disparity it wants the observation to
// see, it returns that map mirrored (what a real matcher gives on the mirrored, swapped pair).
class ScriptedMatcher : public Matcher {
 public:
  explicit ScriptedMatcher(Disparity right) {
    cv::flip(right.value, mirrored_.value, 1);
    cv::flip(right.valid, mirrored_.valid, 1);
    mirrored_.roi = cv::Rect(0, 0, right.value.cols, right.value.rows);
  }
  const ParameterSpec& Spec() const override { return spec_; }
  Disparity Compute(const StereoPair&, const ParameterSet&) override {
    Disparity out;
    out.value = mirrored_.value.clone();
    out.valid = mirrored_.valid.clone();
    out.roi = mirrored_.roi;
    return out;
  }
  std::unique_ptr<Matcher> Clone() const override {
    Disparity right;
    cv::flip(mirrored_.value, right.value, 1);
    cv::flip(mirrored_.valid, right.valid, 1);
    return std::make_unique<ScriptedMatcher>(right);
  }

 private:
  ParameterSpec spec_;
  Disparity mirrored_;
};

TEST(LrConsistencyTest, ShareOfLeftPixelsConfirmedByTheRightView) {
  const cv::Size size(20, 1);
  const StereoPair pair = MakePair(size);
  Disparity left = ConstantDisparity(size, 5.0f);  // x = 0..4 match outside the image: inconsistent.
  left.valid.at<uchar>(0, 19) = 0;        // 19 valid left pixels.
  Disparity right = ConstantDisparity(size, 5.0f);
  right.value.at<float>(0, 3) = 6.0f;  // Left x = 8: |5 - 6| = 1 px, still consistent.
  right.value.at<float>(0, 4) = 6.5f;  // Left x = 9: 1.5 px off.
  right.valid.at<uchar>(0, 10) = 0;    // Left x = 15: no right match.
  ScriptedMatcher matcher(right);
  const Observation obs(pair, left, std::nullopt, MatchSource{&matcher, {}});
  const MetricValue v = Evaluate("lr-consistency", obs);
  ASSERT_TRUE(v.defined()) << v.undefined_reason;
  // Valid x = 0..18; consistent: 5..18 except 9 and 15 -> 12.
  EXPECT_DOUBLE_EQ(v.value, 12.0 / 19.0);
}

TEST(LrConsistencyTest, SubPixelDisparityMatchesTheNearestRightPixel) {
  const cv::Size size(10, 1);
  const StereoPair pair = MakePair(size);
  Disparity left = ConstantDisparity(size, 2.4f);  // x - 2.4 rounds to x - 2.
  Disparity right = ConstantDisparity(size, 2.0f);
  right.value.at<float>(0, 5) = 4.0f;  // Left x = 7 lands on it: inconsistent.
  ScriptedMatcher matcher(right);
  const Observation obs(pair, left, std::nullopt, MatchSource{&matcher, {}});
  // Valid x = 0..9; x = 0, 1 match outside (x - 2.4 rounds below 0); x = 7 disagrees.
  EXPECT_DOUBLE_EQ(Evaluate("lr-consistency", obs).value, 7.0 / 10.0);
}

TEST(LrConsistencyTest, NeedsASourceAndAValidPixel) {
  const cv::Size size(6, 2);
  const StereoPair pair = MakePair(size);
  const auto metric = MetricRegistry::Instance().Create("lr-consistency");
  std::string why;
  EXPECT_FALSE(metric->Applicable(Observation(pair, ConstantDisparity(size, 1.0f)), &why));
  EXPECT_NE(why.find("matcher"), std::string::npos) << why;

  Disparity empty = ConstantDisparity(size, 1.0f);
  empty.valid.setTo(0);
  ScriptedMatcher matcher(ConstantDisparity(size, 1.0f));
  const Observation obs(pair, empty, std::nullopt, MatchSource{&matcher, {}});
  EXPECT_TRUE(metric->Applicable(obs, nullptr));
  EXPECT_FALSE(metric->Evaluate(obs).defined());
}

TEST(LrConsistencyTest, GenuineCheckWithOpenCvBmOnATexturedShift) {
  // A random texture shifted by 8 px: BM on the mirrored pair confirms nearly every pixel.
  cv::RNG rng(3);
  StereoPair pair;
  pair.name = "shift";
  cv::Mat wide(60, 140, CV_8UC1);
  rng.fill(wide, cv::RNG::UNIFORM, 0, 256);
  // left(x) = wide(x), right(x) = wide(x + 8): left x matches right x - 8, disparity 8.
  pair.left = wide.colRange(0, 120).clone();
  pair.right = wide.colRange(8, 128).clone();
  const auto matcher = MatcherRegistry::Instance().Create("opencv-bm");
  const ParameterSet params = {{"numDisparities", 16}, {"blockSize", 9}};
  const Disparity left = matcher->Compute(pair, params);
  const Observation obs(pair, left, std::nullopt, MatchSource{matcher.get(), params});
  const MetricValue v = Evaluate("lr-consistency", obs);
  ASSERT_TRUE(v.defined()) << v.undefined_reason;
  // Only the left pixels whose match lies in the right view's invalid right border (about the
  // last numDisparities / 2 + 8 columns of the valid ones) are unconfirmed.
  EXPECT_GT(v.value, 0.85);
  EXPECT_NEAR(obs.RightDisparity().value.at<float>(30, 60), 8.0f, 0.25);

  // Corrupt the upper half of the left map by 3 px: the right view no longer confirms it.
  Disparity corrupted = left;
  corrupted.value = left.value.clone();
  corrupted.value.rowRange(0, 30) += 3.0f;
  const Observation bad(pair, corrupted, std::nullopt, MatchSource{matcher.get(), params});
  const MetricValue w = Evaluate("lr-consistency", bad);
  ASSERT_TRUE(w.defined());
  EXPECT_LT(w.value, 0.55 * v.value + 0.05);
  EXPECT_GT(w.value, 0.4 * v.value);
}

TEST(LrConsistencyTest, Info) {
  const MetricInfo info = MetricRegistry::Instance().Create("lr-consistency")->Info();
  EXPECT_EQ(info.direction, Direction::kMaximize);
  EXPECT_EQ(info.unit, "fraction");
  EXPECT_FALSE(info.needs_ground_truth);
}

}  // namespace
}  // namespace stereoloop::metrics
