#include "stereoloop/adaptive_matcher.h"

#include <atomic>
#include <cmath>
#include <set>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "stereoloop/error.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"
#include "stereoloop/sequence.h"

namespace stereoloop {
namespace {

using ::testing::HasSubstr;

RunConfig BmConfig(AdaptiveConfig::Mode mode) {
  RunConfig c;
  c.matcher = "opencv-bm";
  c.parameters = {{"numDisparities", 48}, {"blockSize", 11}, {"uniquenessRatio", 15}};
  c.adaptive.mode = mode;
  return c;
}

class AdaptiveMatcherTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    pair_ = new StereoPair(LoadScene("synthetic:width=160,height=120"));
  }
  static void TearDownTestSuite() { delete pair_; }
  static StereoPair* pair_;
};
StereoPair* AdaptiveMatcherTest::pair_ = nullptr;

TEST_F(AdaptiveMatcherTest, FixedModeGivesThePlainMatchersDisparityWithNaNWhereInvalid) {
  const RunConfig c = BmConfig(AdaptiveConfig::Mode::kFixed);
  AdaptiveMatcher adaptive(c);
  const AdaptiveFrame& f = adaptive.Compute(pair_->left, pair_->right);
  const auto plain = MatcherRegistry::Instance().Create("opencv-bm");
  const Disparity d = plain->Compute(*pair_, plain->Spec().Complete(c.parameters));
  ASSERT_EQ(f.disparity.value.type(), CV_32FC1);
  EXPECT_EQ(cv::countNonZero(f.disparity.valid != d.valid), 0);
  int nan_invalid = 0, equal_valid = 0, valid = 0;
  for (int y = 0; y < d.value.rows; ++y) {
    for (int x = 0; x < d.value.cols; ++x) {
      const float v = f.disparity.value.at<float>(y, x);
      if (d.valid.at<uchar>(y, x)) {
        ++valid;
        equal_valid += v == d.value.at<float>(y, x);
      } else {
        nan_invalid += std::isnan(v);
      }
    }
  }
  EXPECT_GT(valid, 1000);
  EXPECT_EQ(equal_valid, valid);
  EXPECT_EQ(nan_invalid, static_cast<int>(d.value.total()) - valid);
  EXPECT_FALSE(f.adapted);
  EXPECT_TRUE(f.metrics.empty());
  EXPECT_EQ(f.parameters.at("blockSize"), 11);
  // Parameters never move in fixed mode.
  adaptive.Compute(pair_->left, pair_->right);
  EXPECT_EQ(adaptive.Parameters(), plain->Spec().Complete(c.parameters));
}

TEST_F(AdaptiveMatcherTest, AdaptiveModeStepsOncePerFrameAndMovesTheActuator) {
  RunConfig c = BmConfig(AdaptiveConfig::Mode::kAdaptive);
  c.parameters["uniquenessRatio"] = 0;
  c.actuators = {{"uniquenessRatio", 0.0, 60.0}};
  c.horopter_px = std::make_pair(10.0, 40.0);
  AdaptiveMatcher adaptive(c);
  const ParameterSet start = adaptive.Parameters();
  const PhotometricSchedule schedule = PhotometricSchedule::Parse("frames=12,noise=1");
  std::set<double> seen;
  for (int t = 0; t < schedule.frames; ++t) {
    const StereoPair frame = ApplySchedule(*pair_, schedule, t);
    const AdaptiveFrame& f = adaptive.Compute(frame.left, frame.right);
    EXPECT_EQ(f.frame, t);
    EXPECT_TRUE(f.adapted);
    EXPECT_TRUE(std::isfinite(f.cost));
    EXPECT_TRUE(f.metrics.count("p8-entropy"));
    EXPECT_TRUE(f.metrics.count("voxel-count"));  // The default objective's constraint.
    seen.insert(f.parameters.at("uniquenessRatio"));
  }
  EXPECT_GT(seen.size(), 1u);  // The dither alone moves it.
  const AdaptiveStats stats = adaptive.Stats();
  EXPECT_EQ(stats.frames, 12);
  EXPECT_EQ(stats.adapted, 12);
  EXPECT_EQ(stats.skipped, 0);
  EXPECT_EQ(adaptive.objective().constraints().size(), 1u);

  // Reset returns to the start point and replays the same sequence of parameters.
  const ParameterSet after = adaptive.Parameters();
  adaptive.Reset();
  EXPECT_EQ(adaptive.Stats().frames, 0);
  EXPECT_EQ(adaptive.Parameters(), start);
  for (int t = 0; t < schedule.frames; ++t) {
    const StereoPair frame = ApplySchedule(*pair_, schedule, t);
    adaptive.Compute(frame.left, frame.right);
  }
  EXPECT_EQ(adaptive.Parameters(), after);
}

TEST_F(AdaptiveMatcherTest, TheExpectedErrorObjectiveRunsOnlineWithItsBoundFromTheFirstFrame) {
  // Study 6's objective online: the learned confidence needs the matcher (a right-view run) and
  // its constraint is relative to the start, measured on the first frame.
  RunConfig c = BmConfig(AdaptiveConfig::Mode::kAdaptive);
  c.actuators = {{"uniquenessRatio", 0.0, 60.0}};
  c.objective = "predicted-bad-2";
  c.constraints = {"predicted-err-2<=start+0.5"};
  AdaptiveMatcher adaptive(c);
  EXPECT_TRUE(adaptive.objective().HasRelativeConstraints());
  double first_bound = 0.0;
  for (int t = 0; t < 4; ++t) {
    const AdaptiveFrame& f = adaptive.Compute(pair_->left, pair_->right);
    ASSERT_TRUE(f.adapted);
    ASSERT_TRUE(std::isfinite(f.cost)) << "frame " << t;
    ASSERT_TRUE(f.metrics.at("predicted-err-2").defined());
    ASSERT_FALSE(adaptive.objective().HasRelativeConstraints());
    const Constraint& bound = adaptive.objective().constraints().at(0);
    if (t == 0) {
      first_bound = bound.bound;
      EXPECT_NEAR(bound.bound, f.metrics.at("predicted-err-2").value + 0.5, 1e-9);
    }
    EXPECT_EQ(bound.bound, first_bound);  // Fixed after the first frame.
  }
  adaptive.Reset();  // Measured again from the next first frame.
  EXPECT_TRUE(adaptive.objective().HasRelativeConstraints());
}

// fast-bm with no loop configured: the bm-online preset, a search on every frame (frame-search):
// each frame runs with the point its own search chose, decisions anywhere on their grid,
// blockSize at most one lattice step from the frame before, and the map is fast-bm's own at the
// reported parameters.
TEST_F(AdaptiveMatcherTest, FastBmSearchesEveryFrameWithTheOnlinePreset) {
  RunConfig c;
  c.matcher = "fast-bm";
  c.parameters = {{"numDisparities", 48}};
  c.adaptive.mode = AdaptiveConfig::Mode::kAdaptive;
  c.adaptive.max_overhead = 0.0;  // Unbounded: a search on every frame.
  AdaptiveMatcher adaptive(c);
  EXPECT_EQ(adaptive.objective().ToString(), "search-predicted-bad-2");
  // The preset probes blockSize on every search.
  const PhotometricSchedule schedule = PhotometricSchedule::Parse("frames=12,exposure=1:0.5");
  const auto plain = MatcherRegistry::Instance().Create("fast-bm");
  double block = 21.0;  // BM's default, the start.
  for (int t = 0; t < schedule.frames; ++t) {
    const StereoPair frame = ApplySchedule(*pair_, schedule, t);
    const AdaptiveFrame& f = adaptive.Compute(frame.left, frame.right);
    ASSERT_TRUE(f.adapted) << "frame " << t;
    ASSERT_TRUE(std::isfinite(f.cost));
    ASSERT_TRUE(f.metrics.at("search-predicted-bad-2").defined());
    EXPECT_LE(std::abs(f.parameters.at("blockSize") - block), 2.0) << "frame " << t;
    block = f.parameters.at("blockSize");
    const Disparity d = plain->Compute(frame, f.parameters);
    EXPECT_EQ(cv::countNonZero(f.disparity.valid != d.valid), 0) << "frame " << t;
    EXPECT_GE(f.adaptation_ms, 0.0);
  }
  EXPECT_EQ(adaptive.Stats().adapted, schedule.frames);
}

TEST_F(AdaptiveMatcherTest, MaxOverheadHoldsSearchesBackUntilTheirTimeIsSavedUp) {
  RunConfig c;
  c.matcher = "fast-bm";
  c.parameters = {{"numDisparities", 48}};
  c.adaptive.mode = AdaptiveConfig::Mode::kAdaptive;
  c.adaptive.max_overhead = 1e-6;  // Next to nothing saved per frame: only the first searches.
  AdaptiveMatcher adaptive(c);
  for (int t = 0; t < 6; ++t) {
    const AdaptiveFrame& f = adaptive.Compute(pair_->left, pair_->right);
    EXPECT_EQ(f.adapted, t == 0) << "frame " << t;
    if (t > 0) {
      EXPECT_THAT(f.skipped, HasSubstr("adaptive.max_overhead")) << "frame " << t;
      EXPECT_TRUE(f.metrics.empty());
      EXPECT_EQ(f.parameters, adaptive.Parameters());  // Kept.
    }
  }
  EXPECT_EQ(adaptive.Stats().adapted, 1);
  c.adaptive.max_overhead = -0.5;
  EXPECT_THROW(AdaptiveMatcher bad(c), InvalidArgument);
}

TEST_F(AdaptiveMatcherTest, ATightTimeBudgetSkipsTheStepAndReusesTheParameters) {
  RunConfig c = BmConfig(AdaptiveConfig::Mode::kAdaptive);
  c.adaptive.frame_budget_ms = 1e-6;  // Nothing fits: every frame after the first skips.
  AdaptiveMatcher adaptive(c);
  adaptive.Compute(pair_->left, pair_->right);
  const ParameterSet before = adaptive.Parameters();
  for (int i = 0; i < 3; ++i) {
    const AdaptiveFrame& f = adaptive.Compute(pair_->left, pair_->right);
    EXPECT_FALSE(f.adapted);
    EXPECT_THAT(f.skipped, HasSubstr("time budget"));
    EXPECT_TRUE(f.metrics.empty());
    EXPECT_EQ(f.adaptation_ms, 0.0);
  }
  EXPECT_EQ(adaptive.Parameters(), before);
  EXPECT_EQ(adaptive.Stats().skipped, 3);
}

TEST_F(AdaptiveMatcherTest, ColourInputIsConvertedToGrey) {
  AdaptiveMatcher adaptive(BmConfig(AdaptiveConfig::Mode::kFixed));
  cv::Mat left, right;
  cv::cvtColor(pair_->left, left, cv::COLOR_GRAY2BGR);
  cv::cvtColor(pair_->right, right, cv::COLOR_GRAY2BGR);
  const cv::Mat from_colour = adaptive.Compute(left, right).disparity.valid.clone();
  const cv::Mat from_grey = adaptive.Compute(pair_->left, pair_->right).disparity.valid;
  EXPECT_EQ(cv::countNonZero(from_colour != from_grey), 0);
}

TEST_F(AdaptiveMatcherTest, BadInputAndConfigAreErrorsWithTheReason) {
  AdaptiveMatcher adaptive(BmConfig(AdaptiveConfig::Mode::kFixed));
  EXPECT_THAT([&] { adaptive.Compute(cv::Mat(), pair_->right); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("empty")));
  EXPECT_THAT([&] { adaptive.Compute(pair_->left, pair_->right(cv::Rect(0, 0, 80, 60))); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("differ in size")));
  adaptive.Compute(pair_->left, pair_->right);
  cv::Mat small_l = pair_->left(cv::Rect(0, 0, 120, 100)).clone();
  cv::Mat small_r = pair_->right(cv::Rect(0, 0, 120, 100)).clone();
  // Another size restarts the adaptation, and the frame says so; the next one of that size not.
  const AdaptiveFrame& first_small = adaptive.Compute(small_l, small_r);
  EXPECT_THAT(first_small.note, HasSubstr("from 160x120 to 120x100: the adaptation restarted"));
  EXPECT_EQ(first_small.frame, 0);
  EXPECT_EQ(adaptive.Stats().frames, 1);
  EXPECT_TRUE(adaptive.Compute(small_l, small_r).note.empty());
  adaptive.Reset();
  EXPECT_NO_THROW(adaptive.Compute(small_l, small_r));

  RunConfig c = BmConfig(AdaptiveConfig::Mode::kAdaptive);
  c.controller = "sweep";
  EXPECT_THAT([&] { AdaptiveMatcher m(c); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("online")));
  c = BmConfig(AdaptiveConfig::Mode::kAdaptive);
  c.objective = "gt-bad-2";
  EXPECT_THAT([&] { AdaptiveMatcher m(c); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("ground truth")));
  c = BmConfig(AdaptiveConfig::Mode::kAdaptive);
  c.horopter_m = std::make_pair(0.5, 2.0);
  EXPECT_THAT([&] { AdaptiveMatcher m(c); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("camera")));
}

TEST_F(AdaptiveMatcherTest, SnapshotsAreReadableFromAnotherThreadWhileComputing) {
  RunConfig c = BmConfig(AdaptiveConfig::Mode::kAdaptive);
  AdaptiveMatcher adaptive(c);
  std::atomic<bool> done{false};
  std::atomic<int> reads{0};
  std::thread reader([&] {
    while (!done) {
      const ParameterSet p = adaptive.Parameters();
      const AdaptiveStats s = adaptive.Stats();
      if (p.count("uniquenessRatio") == 1 && s.frames >= 0) ++reads;
    }
  });
  // The reader is running before the first frame (on a loaded machine it might otherwise not be
  // scheduled until the frames are done), so its reads overlap the computing.
  while (reads.load() == 0) std::this_thread::yield();
  for (int i = 0; i < 5; ++i) adaptive.Compute(pair_->left, pair_->right);
  done = true;
  reader.join();
  EXPECT_GT(reads.load(), 0);
  EXPECT_EQ(adaptive.Stats().frames, 5);
  EXPECT_FALSE(adaptive.LastMetrics().empty());
}

}  // namespace
}  // namespace stereoloop
