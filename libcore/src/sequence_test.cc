#include "stereoloop/sequence.h"

#include <cmath>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/core.hpp>

#include "stereoloop/error.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace stereoloop {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// Message of the InvalidArgument that `f` throws ("" if it throws none).
template <class F>
std::string InvalidArgumentMessage(F f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

// A textured pair whose grey levels stay in [lo, hi], so gains up to 255/hi do not saturate.
StereoPair TexturedPair(int lo = 20, int hi = 120) {
  StereoPair pair;
  pair.name = "base";
  pair.left.create(48, 64, CV_8UC1);
  pair.right.create(48, 64, CV_8UC1);
  cv::RNG rng(42);
  rng.fill(pair.left, cv::RNG::UNIFORM, lo, hi + 1);
  rng.fill(pair.right, cv::RNG::UNIFORM, lo, hi + 1);
  GroundTruth gt;
  gt.disparity.create(pair.left.size(), CV_32FC1);
  rng.fill(gt.disparity, cv::RNG::UNIFORM, 0.0, 20.0);
  gt.valid = cv::Mat(pair.left.size(), CV_8UC1, cv::Scalar(255));
  pair.ground_truth = gt;
  pair.max_disparity_hint = 20.0;
  pair.default_horopter_px = cv::Vec2d(5.0, 10.0);
  pair.notes = {"a loader note"};
  return pair;
}

double MeanRatio(const cv::Mat& a, const cv::Mat& b) { return cv::mean(a)[0] / cv::mean(b)[0]; }

bool Same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

TEST(PhotometricScheduleTest, ParsesEveryKey) {
  const auto s = PhotometricSchedule::Parse(
      "frames=40,exposure=1:0.4,mismatch=1:1.3,step=20:1.5,gamma=1.2,noise=2,seed=3");
  EXPECT_EQ(s.frames, 40);
  EXPECT_DOUBLE_EQ(s.exposure_start, 1.0);
  EXPECT_DOUBLE_EQ(s.exposure_end, 0.4);
  EXPECT_DOUBLE_EQ(s.mismatch_start, 1.0);
  EXPECT_DOUBLE_EQ(s.mismatch_end, 1.3);
  EXPECT_EQ(s.gain_step_frame, 20);
  EXPECT_DOUBLE_EQ(s.gain_step, 1.5);
  EXPECT_DOUBLE_EQ(s.gamma, 1.2);
  EXPECT_DOUBLE_EQ(s.noise_sigma, 2.0);
  EXPECT_EQ(s.seed, 3u);

  const auto single = PhotometricSchedule::Parse(" exposure = 0.5 , mismatch=1.1");
  EXPECT_DOUBLE_EQ(single.exposure_start, 0.5);
  EXPECT_DOUBLE_EQ(single.exposure_end, 0.5);
  EXPECT_DOUBLE_EQ(single.mismatch_start, 1.1);
  EXPECT_DOUBLE_EQ(single.mismatch_end, 1.1);
  EXPECT_EQ(single.frames, PhotometricSchedule().frames);
}

TEST(PhotometricScheduleTest, EmptyTextGivesTheDefaults) {
  EXPECT_EQ(PhotometricSchedule::Parse("").ToString(), PhotometricSchedule().ToString());
  EXPECT_EQ(PhotometricSchedule::Parse("  ").ToString(), PhotometricSchedule().ToString());
  std::string error;
  EXPECT_TRUE(PhotometricSchedule().IsValid(&error)) << error;
}

TEST(PhotometricScheduleTest, ToStringRoundTrips) {
  PhotometricSchedule odd;
  odd.frames = 7;
  odd.exposure_start = 0.1 + 0.2;  // Not the double nearest 0.3: needs full precision.
  odd.exposure_end = 1.0 / 3.0;
  odd.mismatch_start = 1.3;
  odd.mismatch_end = 1.3;
  odd.gain_step_frame = 6;
  odd.gain_step = 0.7;
  odd.gamma = 2.2;
  odd.noise_sigma = 0.25;
  odd.blur_start = 0.0;
  odd.blur_end = 1.0 / 7.0;
  odd.seed = 4000000000u;
  for (const PhotometricSchedule& s :
       {PhotometricSchedule(), odd,
        PhotometricSchedule::Parse("frames=40,exposure=1:0.4,step=20:1.5,noise=2,seed=3")}) {
    const auto back = PhotometricSchedule::Parse(s.ToString());
    EXPECT_EQ(back.ToString(), s.ToString());
    EXPECT_EQ(back.frames, s.frames);
    EXPECT_EQ(back.exposure_start, s.exposure_start);
    EXPECT_EQ(back.exposure_end, s.exposure_end);
    EXPECT_EQ(back.mismatch_start, s.mismatch_start);
    EXPECT_EQ(back.mismatch_end, s.mismatch_end);
    EXPECT_EQ(back.blur_start, s.blur_start);
    EXPECT_EQ(back.blur_end, s.blur_end);
    EXPECT_EQ(back.gain_step_frame, s.gain_step_frame);
    EXPECT_EQ(back.gain_step, s.gain_step);
    EXPECT_EQ(back.gamma, s.gamma);
    EXPECT_EQ(back.noise_sigma, s.noise_sigma);
    EXPECT_EQ(back.seed, s.seed);
  }
}

TEST(PhotometricScheduleTest, BadTextNamesKeyValueAndForm) {
  auto message = [](const std::string& text) {
    return InvalidArgumentMessage([&] { PhotometricSchedule::Parse(text); });
  };
  EXPECT_THAT(message("frames=10,brightness=2"),
              AllOf(HasSubstr("unknown key 'brightness'"), HasSubstr("exposure")));
  EXPECT_THAT(message("exposure=abc"), AllOf(HasSubstr("exposure=abc"), HasSubstr("START:END")));
  EXPECT_THAT(message("exposure=1:0"), AllOf(HasSubstr("exposure=1:0"), HasSubstr("> 0")));
  EXPECT_THAT(message("exposure=1:"), HasSubstr("exposure=1:"));
  EXPECT_THAT(message("frames=0"), AllOf(HasSubstr("frames=0"), HasSubstr(">= 1")));
  EXPECT_THAT(message("frames=2.5"), HasSubstr("frames=2.5"));
  EXPECT_THAT(message("step=1.5"), AllOf(HasSubstr("step=1.5"), HasSubstr("FRAME:GAIN")));
  EXPECT_THAT(message("frames=10,step=10:2"),
              AllOf(HasSubstr("step=10:2"), HasSubstr("last frame 9")));
  EXPECT_THAT(message("gamma=-1"), AllOf(HasSubstr("gamma=-1"), HasSubstr("> 0")));
  EXPECT_THAT(message("noise=-2"), AllOf(HasSubstr("noise=-2"), HasSubstr(">= 0")));
  EXPECT_THAT(message("noise=nan"), HasSubstr("noise=nan"));
  EXPECT_THAT(message("seed=-3"), AllOf(HasSubstr("seed=-3"), HasSubstr("unsigned")));
  EXPECT_THAT(message("noise=1,noise=2"),
              AllOf(HasSubstr("noise=2"), HasSubstr("second time"), HasSubstr("SIGMA")));
  EXPECT_THAT(message("frames"), HasSubstr("KEY=VALUE"));
  EXPECT_THAT(message("frames=10,"), HasSubstr("KEY=VALUE"));
}

TEST(PhotometricScheduleTest, IsValidExplainsTheViolation) {
  PhotometricSchedule s;
  s.gamma = 0.0;
  std::string error;
  EXPECT_FALSE(s.IsValid(&error));
  EXPECT_THAT(error, AllOf(HasSubstr("gamma = 0"), HasSubstr("> 0")));
  s = PhotometricSchedule();
  s.gain_step_frame = s.frames;
  EXPECT_FALSE(s.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("gain_step_frame"));
  EXPECT_FALSE(s.IsValid(nullptr));
}

TEST(ApplyScheduleTest, ExposureRampHalvesIntensitiesAtTheEnd) {
  const StereoPair base = TexturedPair();
  const auto s = PhotometricSchedule::Parse("frames=5,exposure=1:0.5");
  const StereoPair first = ApplySchedule(base, s, 0);
  EXPECT_TRUE(Same(first.left, base.left));  // Gain 1, gamma 1, no noise: unchanged.
  EXPECT_TRUE(Same(first.right, base.right));
  // Rounding moves each pixel by at most half a grey level; the mean by far less.
  const StereoPair mid = ApplySchedule(base, s, 2);
  EXPECT_NEAR(MeanRatio(mid.left, base.left), 0.75, 0.01);
  const StereoPair last = ApplySchedule(base, s, 4);
  EXPECT_NEAR(MeanRatio(last.left, base.left), 0.5, 0.01);
  EXPECT_NEAR(MeanRatio(last.right, base.right), 0.5, 0.01);
}

TEST(ApplyScheduleTest, GainStepAppliesFromItsFrame) {
  const StereoPair base = TexturedPair();
  const auto s = PhotometricSchedule::Parse("frames=6,step=3:1.5");
  for (int t = 0; t < 3; ++t) EXPECT_TRUE(Same(ApplySchedule(base, s, t).left, base.left)) << t;
  for (int t = 3; t < 6; ++t) {
    const StereoPair frame = ApplySchedule(base, s, t);
    EXPECT_NEAR(MeanRatio(frame.left, base.left), 1.5, 0.01) << t;
    EXPECT_NEAR(MeanRatio(frame.right, base.right), 1.5, 0.01) << t;
  }
}

TEST(ApplyScheduleTest, MismatchChangesTheRightViewOnly) {
  const StereoPair base = TexturedPair();
  const auto s = PhotometricSchedule::Parse("frames=3,mismatch=1:2");
  const StereoPair mid = ApplySchedule(base, s, 1);
  const StereoPair last = ApplySchedule(base, s, 2);
  EXPECT_TRUE(Same(mid.left, base.left));
  EXPECT_TRUE(Same(last.left, base.left));
  EXPECT_NEAR(MeanRatio(mid.right, base.right), 1.5, 0.01);
  EXPECT_NEAR(MeanRatio(last.right, base.right), 2.0, 0.01);
}

TEST(ApplyScheduleTest, NoiseIsDeterministicPerSeedAndFrame) {
  StereoPair base = TexturedPair(100, 100);  // Flat grey: the noise alone makes the texture.
  base.right = base.left.clone();
  const auto s = PhotometricSchedule::Parse("frames=4,noise=3,seed=7");
  const StereoPair later_first = ApplySchedule(base, s, 3);  // Order must not matter.
  const StereoPair a = ApplySchedule(base, s, 2);
  const StereoPair b = ApplySchedule(base, s, 2);
  EXPECT_TRUE(Same(a.left, b.left));
  EXPECT_TRUE(Same(a.right, b.right));
  EXPECT_TRUE(Same(later_first.left, ApplySchedule(base, s, 3).left));
  EXPECT_FALSE(Same(a.left, later_first.left));  // Fresh noise per frame.
  EXPECT_FALSE(Same(a.left, a.right));           // Independent noise per view.
  auto other_seed = s;
  other_seed.seed = 8;
  EXPECT_FALSE(Same(a.left, ApplySchedule(base, other_seed, 2).left));

  // Sigma in grey levels: the spread around the flat base (3 +- 10%, rounding adds 1/12).
  cv::Mat diff;
  a.left.convertTo(diff, CV_32F, 1.0, -100.0);
  cv::Scalar mean, stddev;
  cv::meanStdDev(diff, mean, stddev);
  EXPECT_NEAR(mean[0], 0.0, 0.2);
  EXPECT_NEAR(stddev[0], 3.0, 0.3);
}

TEST(ApplyScheduleTest, GammaIsMonotoneAndKeepsTheEnds) {
  StereoPair base;
  base.name = "ramp";
  base.left.create(1, 256, CV_8UC1);
  for (int i = 0; i < 256; ++i) base.left.at<uchar>(i) = static_cast<uchar>(i);
  base.right = base.left.clone();
  for (double gamma : {0.5, 2.2}) {
    PhotometricSchedule s;
    s.gamma = gamma;
    const cv::Mat out = ApplySchedule(base, s, 0).left;
    EXPECT_EQ(out.at<uchar>(0), 0);
    EXPECT_EQ(out.at<uchar>(255), 255);
    for (int i = 1; i < 256; ++i) EXPECT_GE(out.at<uchar>(i), out.at<uchar>(i - 1)) << i;
    // Above 1 darkens the mid-tones, below 1 brightens them.
    EXPECT_EQ(out.at<uchar>(128) < 128, gamma > 1.0);
    EXPECT_NEAR(out.at<uchar>(128), 255.0 * std::pow(128.0 / 255.0, gamma), 0.5);
  }
}

TEST(ApplyScheduleTest, KeepsGroundTruthCameraHintsAndNotes) {
  StereoPair base = TexturedPair();
  Camera camera;
  camera.focal_px = 500.0;
  camera.baseline_m = 0.1;
  base.camera = camera;
  const auto s = PhotometricSchedule::Parse("frames=3,exposure=1:0.5,noise=2,gamma=1.5");
  const StereoPair frame = ApplySchedule(base, s, 2);
  EXPECT_EQ(frame.name, "base#2");
  ASSERT_TRUE(frame.ground_truth.has_value());
  EXPECT_TRUE(Same(frame.ground_truth->disparity, base.ground_truth->disparity));
  EXPECT_TRUE(Same(frame.ground_truth->valid, base.ground_truth->valid));
  EXPECT_TRUE(frame.camera.has_value());
  EXPECT_EQ(frame.max_disparity_hint, base.max_disparity_hint);
  EXPECT_EQ(frame.default_horopter_px, base.default_horopter_px);
  EXPECT_EQ(frame.notes, base.notes);
  EXPECT_EQ(frame.left.type(), CV_8UC1);
  EXPECT_EQ(frame.size(), base.size());
  EXPECT_NO_THROW(frame.Validate());
}

TEST(ApplyScheduleTest, SaturatesAt255) {
  StereoPair base;
  base.name = "two-levels";
  base.left = cv::Mat(4, 4, CV_8UC1, cv::Scalar(50));
  base.left.row(0).setTo(200);
  base.right = base.left.clone();
  PhotometricSchedule s;
  s.exposure_start = s.exposure_end = 3.0;
  const StereoPair bright = ApplySchedule(base, s, 0);
  EXPECT_EQ(bright.left.at<uchar>(0, 0), 255);  // 600 clamps instead of wrapping.
  EXPECT_EQ(bright.left.at<uchar>(1, 0), 150);
  s.noise_sigma = 40.0;  // Noise around 255 and 150 must clamp too, never wrap.
  const StereoPair noisy = ApplySchedule(base, s, 0);
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(noisy.left.row(0), &lo, &hi);
  EXPECT_GT(lo, 100.0);
  EXPECT_EQ(hi, 255.0);
}

TEST(ApplyScheduleTest, BlurRampsFromSharpToSoft) {
  const StereoPair base = TexturedPair();
  const auto s = PhotometricSchedule::Parse("frames=3,blur=0:2");
  // Frame 0 is the base pair untouched; later frames lose high-frequency energy, both views.
  const StereoPair f0 = ApplySchedule(base, s, 0), f1 = ApplySchedule(base, s, 1),
                   f2 = ApplySchedule(base, s, 2);
  EXPECT_EQ(cv::norm(f0.left, base.left, cv::NORM_INF), 0.0);
  auto edges = [](const cv::Mat& m) {
    cv::Mat dx;
    cv::Sobel(m, dx, CV_32F, 1, 0);
    return cv::norm(dx, cv::NORM_L1);
  };
  EXPECT_LT(edges(f1.left), edges(f0.left));
  EXPECT_LT(edges(f2.left), edges(f1.left));
  EXPECT_LT(edges(f2.right), edges(f0.right));
  EXPECT_THAT(InvalidArgumentMessage([] { PhotometricSchedule::Parse("blur=-1"); }),
              HasSubstr("expected blur=START:END or one sigma"));
  EXPECT_THROW(PhotometricSchedule::Parse("blur=0:80"), InvalidArgument);
}

TEST(ApplyScheduleTest, RejectsFramesOutsideTheSchedule) {
  const StereoPair base = TexturedPair();
  const auto s = PhotometricSchedule::Parse("frames=3");
  EXPECT_THAT(InvalidArgumentMessage([&] { ApplySchedule(base, s, 3); }), HasSubstr("0..2"));
  EXPECT_THROW(ApplySchedule(base, s, -1), InvalidArgument);
  PhotometricSchedule bad;
  bad.frames = 0;
  EXPECT_THROW(ApplySchedule(base, bad, 0), InvalidArgument);
}

fs::path Middlebury(const std::string& scene) {
  return stereoloop::testing::DataPath("middlebury2001_2003/" + scene);
}

TEST(LoadSequenceFolderTest, LoadsEverySubfolderInNameOrder) {
  const fs::path dir = stereoloop::testing::MakeTempDir("sequence");
  fs::create_directory_symlink(Middlebury("teddy"), dir / "teddy");
  fs::create_directory_symlink(Middlebury("cones"), dir / "cones");
  fs::create_directory(dir / "notes");  // In no dataset layout: not a frame.
  std::ofstream(dir / "README.txt") << "two frames\n";
  const auto frames = LoadSequenceFolder(dir);
  ASSERT_EQ(frames.size(), 2u);
  std::vector<std::string> names;
  for (const auto& f : frames) {
    names.push_back(f.name);
    EXPECT_EQ(f.size(), cv::Size(450, 375));
    EXPECT_TRUE(f.ground_truth.has_value());
  }
  EXPECT_THAT(names, ElementsAre(HasSubstr("cones"), HasSubstr("teddy")));
  fs::remove_all(dir);
}

TEST(LoadSequenceFolderTest, FramesMayDifferInSize) {
  // A sequence across two cameras or crops: the frames load, each at its own size (track
  // restarts its adaptation where the size changes).
  const fs::path dir = stereoloop::testing::MakeTempDir("sequence-sizes");
  fs::create_directory_symlink(Middlebury("teddy"), dir / "a-teddy");
  fs::create_directory_symlink(Middlebury("tsukuba"), dir / "b-tsukuba");
  const auto frames = LoadSequenceFolder(dir);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].size(), cv::Size(450, 375));
  EXPECT_EQ(frames[1].size(), cv::Size(384, 288));
  fs::remove_all(dir);
}

TEST(LoadSequenceFolderTest, ABrokenFrameIsAnErrorOrWithTheListASkip) {
  const fs::path dir = stereoloop::testing::MakeTempDir("sequence-broken");
  fs::create_directory_symlink(Middlebury("teddy"), dir / "a-teddy");
  fs::create_directory(dir / "b-broken");
  fs::create_symlink(Middlebury("teddy") / "imL.png", dir / "b-broken" / "imL.png");
  std::ofstream(dir / "b-broken" / "imR.png") << "not a PNG";
  // Views of two sizes: not a usable frame either.
  fs::create_directory(dir / "c-sizes");
  fs::create_symlink(Middlebury("teddy") / "imL.png", dir / "c-sizes" / "imL.png");
  fs::create_symlink(Middlebury("tsukuba") / "imR.png", dir / "c-sizes" / "imR.png");
  fs::create_directory_symlink(Middlebury("cones"), dir / "d-cones");
  try {
    LoadSequenceFolder(dir);
    ADD_FAILURE() << "a frame with an unreadable image was accepted";
  } catch (const IoError& e) {
    EXPECT_THAT(std::string(e.what()), AllOf(HasSubstr("frame 'b-broken'"),
                                             HasSubstr("--skip-bad-frames")));
  }
  std::vector<SkippedFrame> skipped;
  const auto frames = LoadSequenceFolder(dir, {}, &skipped);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_THAT(frames[1].name, HasSubstr("cones"));
  ASSERT_EQ(skipped.size(), 2u);
  EXPECT_EQ(skipped[0].frame, "b-broken");
  EXPECT_EQ(skipped[1].frame, "c-sizes");
  EXPECT_FALSE(skipped[1].reason.empty());
  // Every frame bad: an error naming the first, even when skipping.
  fs::remove(dir / "a-teddy");
  fs::remove(dir / "d-cones");
  skipped.clear();
  try {
    LoadSequenceFolder(dir, {}, &skipped);
    ADD_FAILURE() << "a folder of bad frames was accepted";
  } catch (const IoError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("none of its 2 frames loads; the first, 'b-broken'"));
  }
  fs::remove_all(dir);
}

TEST(LoadSequenceFolderTest, MissingOrEmptyFoldersFailClearly) {
  const fs::path dir = stereoloop::testing::MakeTempDir("sequence-empty");
  EXPECT_THROW(LoadSequenceFolder(dir / "absent"), IoError);
  try {
    LoadSequenceFolder(dir);
    ADD_FAILURE() << "an empty folder was accepted";
  } catch (const IoError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("no subfolders"));
  }
  fs::create_directory(dir / "calibration");
  fs::create_directory(dir / "output");
  try {
    LoadSequenceFolder(dir);
    ADD_FAILURE() << "a folder without frames was accepted";
  } catch (const IoError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("tried: calibration, output"));
  }
  for (int i = 0; i < 10; ++i) fs::create_directory(dir / ("run" + std::to_string(i)));
  try {
    LoadSequenceFolder(dir);
    ADD_FAILURE() << "a folder without frames was accepted";
  } catch (const IoError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("run7 and 2 more"));  // 12 listed as 10 + 2.
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace stereoloop
