#include "scenes/synthetic_scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "scenes/scene_test_util.h"
#include "stereoloop/error.h"
#include "stereoloop/scene.h"

namespace stereoloop {
namespace {

using ::stereoloop::testing::MessageOf;
using ::stereoloop::testing::StatsOf;

// Pixels away from depth edges (GT disparity gradient below 1 px, dilated by 2 px), where a
// bilinear lookup in the right view does not straddle two surfaces.
cv::Mat SmoothInterior(const GroundTruth& gt) {
  cv::Mat dx, dy;
  cv::Sobel(gt.disparity, dx, CV_32F, 1, 0);
  cv::Sobel(gt.disparity, dy, CV_32F, 0, 1);
  cv::Mat edge = (cv::abs(dx) > 1.0) | (cv::abs(dy) > 1.0);
  cv::dilate(edge, edge, cv::Mat(), cv::Point(-1, -1), 2);
  return ~edge;
}

// Mean |left(x, y) - right(x - d_gt - shift, y)| over `mask`, bilinear in the right view.
double WarpError(const StereoPair& pair, const cv::Mat& mask, double shift) {
  const GroundTruth& gt = *pair.ground_truth;
  cv::Mat map_x(gt.disparity.size(), CV_32F), map_y(gt.disparity.size(), CV_32F);
  for (int y = 0; y < map_x.rows; ++y) {
    for (int x = 0; x < map_x.cols; ++x) {
      map_x.at<float>(y, x) = static_cast<float>(x - gt.disparity.at<float>(y, x) - shift);
      map_y.at<float>(y, x) = static_cast<float>(y);
    }
  }
  cv::Mat warped, diff;
  cv::remap(pair.right, warped, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::absdiff(warped, pair.left, diff);
  return cv::mean(diff, mask)[0];
}

class SyntheticScene : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { default_ = new StereoPair(LoadScene("synthetic")); }
  static void TearDownTestSuite() {
    delete default_;
    default_ = nullptr;
  }
  static const StereoPair& Default() { return *default_; }
  static StereoPair* default_;
};
StereoPair* SyntheticScene::default_ = nullptr;

TEST_F(SyntheticScene, DefaultCameraHoropterAndDisparityRange) {
  const StereoPair& pair = Default();
  EXPECT_EQ(pair.name, "synthetic");
  EXPECT_EQ(pair.size(), cv::Size(640, 480));
  ASSERT_TRUE(pair.camera.has_value());
  EXPECT_EQ(pair.camera->focal_px, 500.0);
  EXPECT_EQ(pair.camera->baseline_m, 0.12);
  EXPECT_EQ(pair.camera->cx, 319.5);
  EXPECT_EQ(pair.camera->cy, 239.5);
  const auto stats = StatsOf(*pair.ground_truth);
  EXPECT_EQ(stats.valid_percent, 100.0);
  // All of the scene inside OpenCV BM's default numDisparities = 64.
  EXPECT_LT(stats.max, 64.0 - 4.0);
  EXPECT_GT(stats.min, 20.0);
  ASSERT_TRUE(pair.max_disparity_hint.has_value());
  EXPECT_FLOAT_EQ(static_cast<float>(*pair.max_disparity_hint), static_cast<float>(stats.max));
  // Horopter: the objects' depth band 0.95..1.6 m as disparities.
  ASSERT_TRUE(pair.default_horopter_px.has_value());
  EXPECT_NEAR((*pair.default_horopter_px)[0], 60.0 / 1.6, 1e-9);
  EXPECT_NEAR((*pair.default_horopter_px)[1], 60.0 / 0.95, 1e-9);
  // The objects fill a good part of the view, and they all lie in the horopter; the background
  // (Z = 1.97..2.56 m, d = 23..31 px) lies outside.
  const cv::Mat in_horopter = (pair.ground_truth->disparity >= (*pair.default_horopter_px)[0]) &
                              (pair.ground_truth->disparity <= (*pair.default_horopter_px)[1]);
  const double share = cv::countNonZero(in_horopter) / static_cast<double>(pair.left.total());
  EXPECT_GT(share, 0.15);
  EXPECT_LT(share, 0.6);
  const cv::Mat background = pair.ground_truth->disparity < 32.0;
  EXPECT_EQ(cv::countNonZero(in_horopter | background), static_cast<int>(pair.left.total()));
}

TEST_F(SyntheticScene, GroundTruthIsExactOnNonOccludedPixels) {
  const StereoPair& pair = Default();
  const cv::Mat mask = pair.ground_truth->nonoccluded & SmoothInterior(*pair.ground_truth);
  ASSERT_GT(cv::countNonZero(mask), static_cast<int>(0.7 * pair.left.total()));
  // At the GT the surfaces line up to rounding and interpolation (about 1 grey level); a
  // quarter pixel off, the error is already clearly larger, one pixel off several times so.
  const double at_gt = WarpError(pair, mask, 0.0);
  EXPECT_LT(at_gt, 2.0);
  EXPECT_GT(WarpError(pair, mask, 0.25), at_gt + 1.0);
  EXPECT_GT(WarpError(pair, mask, 1.0), 4.0 * at_gt);
  EXPECT_GT(WarpError(pair, mask, -1.0), 4.0 * at_gt);
}

TEST_F(SyntheticScene, OccludedPixelsDoNotMatch) {
  const StereoPair& pair = Default();
  const GroundTruth& gt = *pair.ground_truth;
  const cv::Mat occluded = ~gt.nonoccluded & SmoothInterior(gt);
  // Occlusions exist (left of each object, and the left image border) but are a minority.
  const double share = cv::countNonZero(~gt.nonoccluded) / static_cast<double>(pair.left.total());
  EXPECT_GT(share, 0.03);
  EXPECT_LT(share, 0.25);
  // Inside the right image, an occluded pixel's GT points at another surface.
  cv::Mat inside = cv::Mat::zeros(gt.disparity.size(), CV_8UC1);
  for (int y = 0; y < inside.rows; ++y) {
    for (int x = 0; x < inside.cols; ++x) {
      inside.at<uchar>(y, x) = x - gt.disparity.at<float>(y, x) >= 1.0 ? 255 : 0;
    }
  }
  const cv::Mat hidden = occluded & inside;
  ASSERT_GT(cv::countNonZero(hidden), 1000);
  EXPECT_GT(WarpError(pair, hidden, 0.0),
            5.0 * WarpError(pair, gt.nonoccluded & SmoothInterior(gt), 0.0));
}

TEST_F(SyntheticScene, BlockMatchingWithDefaultRangeRecoversIt) {
  const StereoPair& pair = Default();
  cv::Mat disparity16;
  cv::StereoBM::create(64, 21)->compute(pair.left, pair.right, disparity16);
  cv::Mat d;
  disparity16.convertTo(d, CV_32F, 1.0 / 16.0);
  const cv::Mat evaluated = pair.ground_truth->EvaluationMask();
  const cv::Mat filled = (disparity16 > 0) & evaluated;
  cv::Mat error;
  cv::absdiff(d, pair.ground_truth->disparity, error);
  const double fill = cv::countNonZero(filled) / static_cast<double>(cv::countNonZero(evaluated));
  const double bad2 =
      cv::countNonZero((error > 2.0) & filled) / static_cast<double>(cv::countNonZero(filled));
  EXPECT_GT(fill, 0.7);
  EXPECT_LT(bad2, 0.03);
}

TEST_F(SyntheticScene, DeterministicPerSeed) {
  // Rendered twice from scratch (LoadScene may answer from its cache).
  scenes::SyntheticOptions options;
  options.width = 200;
  options.height = 150;
  options.seed = 11;
  const scenes::SyntheticRendering a = scenes::RenderSyntheticScene(options);
  const scenes::SyntheticRendering b = scenes::RenderSyntheticScene(options);
  EXPECT_EQ(cv::norm(a.left_radiance, b.left_radiance, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.right_radiance, b.right_radiance, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.nonoccluded, b.nonoccluded, cv::NORM_INF), 0.0);
  const StereoPair again = LoadScene("synthetic");
  EXPECT_EQ(cv::norm(again.left, Default().left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(again.right, Default().right, cv::NORM_INF), 0.0);
  // Pairs do not share GT buffers with each other (or with the cache).
  EXPECT_NE(again.ground_truth->disparity.data, Default().ground_truth->disparity.data);
  const StereoPair other = LoadScene("synthetic:seed=3");
  EXPECT_EQ(other.name, "synthetic:seed=3");
  EXPECT_GT(cv::norm(other.left, Default().left, cv::NORM_L1) / other.left.total(), 10.0);
  // The geometry does not depend on the seed.
  EXPECT_EQ(
      cv::norm(other.ground_truth->disparity, Default().ground_truth->disparity, cv::NORM_INF),
      0.0);
  // Noise is seeded as well.
  const StereoPair noisy1 = LoadScene("synthetic:noise=3,seed=9");
  const StereoPair noisy2 = LoadScene("synthetic:noise=3,seed=9");
  EXPECT_EQ(cv::norm(noisy1.left, noisy2.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(noisy1.right, noisy2.right, cv::NORM_INF), 0.0);
}

// Pixels of `a` in (lo, hi), where neither rounding nor saturation interferes.
cv::Mat Unsaturated(const cv::Mat& a, int lo, int hi) { return (a > lo) & (a < hi); }

double MaxAbsDiff(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat fa, fb, diff;
  a.convertTo(fa, CV_32F);
  b.convertTo(fb, CV_32F);
  cv::absdiff(fa, fb, diff);
  double worst = 0.0;
  cv::minMaxLoc(diff, nullptr, &worst, nullptr, nullptr, mask);
  return worst;
}

// The default scene is the same image whatever compiled it: its pixels' FNV-1a 64 (type, size,
// then row by row, as run fingerprints hash images) against the values the GCC build gives. A
// call like Vec3(u(), u(), u()) whose arguments draw random numbers once made clang's scene
// differ (argument evaluation order is unspecified); the sanitizer suite, built with clang, runs
// this test too.
TEST_F(SyntheticScene, DefaultSceneIsTheSameWhateverCompiledIt) {
  const auto hash = [](const cv::Mat& image) {
    std::uint64_t h = 14695981039346656037ull;
    const auto mix = [&](const void* bytes, std::size_t size) {
      for (std::size_t i = 0; i < size; ++i) {
        h = (h ^ static_cast<const unsigned char*>(bytes)[i]) * 1099511628211ull;
      }
    };
    const int header[3] = {image.type(), image.rows, image.cols};
    mix(header, sizeof header);
    for (int r = 0; r < image.rows; ++r) mix(image.ptr(r), image.cols * image.elemSize());
    return h;
  };
  EXPECT_EQ(hash(Default().left), 0x153ca60a05ab8ed5ull);
  EXPECT_EQ(hash(Default().right), 0xe69c94a3ac7ceaefull);
}

TEST_F(SyntheticScene, GainAndGammaActOnBothViews) {
  const StereoPair& base = Default();
  const StereoPair half = LoadScene("synthetic:gain=0.5");
  const cv::Mat mask = Unsaturated(base.left, 0, 255);
  cv::Mat expected;
  base.left.convertTo(expected, CV_32F, 0.5);
  EXPECT_LE(MaxAbsDiff(half.left, expected, mask), 1.0);
  base.right.convertTo(expected, CV_32F, 0.5);
  EXPECT_LE(MaxAbsDiff(half.right, expected, Unsaturated(base.right, 0, 255)), 1.0);

  const StereoPair squared = LoadScene("synthetic:gamma=2");
  cv::Mat v;
  base.left.convertTo(v, CV_32F, 1.0 / 255.0);
  cv::pow(v, 2.0, v);
  v *= 255.0;
  // Rounding the base image by 0.5 grey levels moves (I/255)^2·255 by up to 0.5·2·I/255 <= 1.
  EXPECT_LE(MaxAbsDiff(squared.left, v, mask), 1.5);
  EXPECT_LT(cv::mean(squared.left)[0], cv::mean(base.left)[0] - 20.0);
}

TEST_F(SyntheticScene, MismatchAndOffsetActOnTheRightViewOnly) {
  const StereoPair& base = Default();
  const StereoPair brighter = LoadScene("synthetic:mismatch=1.2,offset=10");
  EXPECT_EQ(cv::norm(brighter.left, base.left, cv::NORM_INF), 0.0);
  cv::Mat expected;
  base.right.convertTo(expected, CV_32F, 1.2, 10.0);
  // Only where the result does not saturate: 1.2·I + 10 < 255.
  // Rounding: 1.2 times the base's 0.5, plus the result's own 0.5.
  EXPECT_LE(MaxAbsDiff(brighter.right, expected, Unsaturated(base.right, 0, 200)), 1.1 + 1e-4);
  EXPECT_GT(cv::mean(brighter.right)[0], cv::mean(base.right)[0] + 25.0);
}

TEST_F(SyntheticScene, NoiseHasTheRequestedSigma) {
  const StereoPair& base = Default();
  const StereoPair noisy = LoadScene("synthetic:noise=4");
  const cv::Mat mask = Unsaturated(base.left, 20, 235);
  for (const auto* views : {&noisy.left, &noisy.right}) {
    const cv::Mat& reference = views == &noisy.left ? base.left : base.right;
    cv::Mat a, b;
    views->convertTo(a, CV_32F);
    reference.convertTo(b, CV_32F);
    cv::Scalar mean, sigma;
    cv::meanStdDev(a - b, mean, sigma, mask);
    EXPECT_NEAR(mean[0], 0.0, 0.1);
    EXPECT_NEAR(sigma[0], 4.0, 0.3);  // sqrt(4^2 + rounding) ≈ 4.01.
  }
  // Independent noise in the two views.
  cv::Mat dl, dr;
  cv::subtract(noisy.left, base.left, dl, cv::noArray(), CV_32F);
  cv::subtract(noisy.right, base.right, dr, cv::noArray(), CV_32F);
  EXPECT_LT(std::abs(cv::mean(dl.mul(dr))[0]), 1.0);
}

TEST(SyntheticOptions, SizeAndCameraKeys) {
  const StereoPair small = LoadScene("synthetic:width=320,height=240,objects=0");
  EXPECT_EQ(small.size(), cv::Size(320, 240));
  EXPECT_EQ(small.camera->focal_px, 250.0);  // 500·320/640: the same view at half resolution.
  EXPECT_EQ(small.camera->cx, 159.5);
  EXPECT_EQ(small.camera->cy, 119.5);
  // No objects: only the background plane (Z = 1.97..2.56 m, d = f·B / Z = 11.7..15.2 px).
  const auto stats = StatsOf(*small.ground_truth);
  EXPECT_GT(stats.min, 250.0 * 0.12 / 2.6);
  EXPECT_LT(stats.max, 250.0 * 0.12 / 1.9);

  // GT is f·B / Z: with odd sizes the centre pixel looks straight ahead (cx, cy are pixel
  // centres), so it sees the same point for any focal length and the disparities scale with f·B.
  const StereoPair reference = LoadScene("synthetic:width=641,height=481,focal=500");
  const StereoPair other = LoadScene("synthetic:width=201,height=151,focal=400,baseline=0.2");
  EXPECT_EQ(other.camera->focal_px, 400.0);
  EXPECT_EQ(other.camera->baseline_m, 0.2);
  EXPECT_NEAR(other.ground_truth->disparity.at<float>(75, 100) /
                  reference.ground_truth->disparity.at<float>(240, 320),
              (400.0 * 0.2) / (500.0 * 0.12), 1e-5);
}

TEST(SyntheticOptions, BadSpecsNameTheKeyTheValueAndWhatIsAllowed) {
  std::string m = MessageOf<InvalidArgument>([] { LoadScene("synthetic:colour=red"); });
  EXPECT_NE(m.find("'colour'"), std::string::npos) << m;
  EXPECT_NE(m.find("allowed"), std::string::npos) << m;
  EXPECT_NE(m.find("mismatch"), std::string::npos) << m;

  m = MessageOf<InvalidArgument>([] { LoadScene("synthetic:noise=abc"); });
  EXPECT_NE(m.find("noise"), std::string::npos) << m;
  EXPECT_NE(m.find("'abc'"), std::string::npos) << m;

  m = MessageOf<InvalidArgument>([] { LoadScene("synthetic:width=10"); });
  EXPECT_NE(m.find("64..4096"), std::string::npos) << m;

  m = MessageOf<InvalidArgument>([] { LoadScene("synthetic:gain"); });
  EXPECT_NE(m.find("key=value"), std::string::npos) << m;

  for (const char* spec :
       {"synthetic:gain=0", "synthetic:gain=-1", "synthetic:gamma=0", "synthetic:noise=-1",
        "synthetic:mismatch=0", "synthetic:seed=1.5", "synthetic:objects=6",
        "synthetic:supersample=0", "synthetic:baseline=0", "synthetic:focal=-5",
        "synthetic:offset=300", "synthetic:width=640.5", "synthetic:height="}) {
    EXPECT_THROW(LoadScene(spec), InvalidArgument) << spec;
  }
  // Spaces and empty items are tolerated.
  const auto o = scenes::ParseSyntheticOptions(" noise = 2 ,, seed=7 ");
  EXPECT_EQ(o.noise, 2.0);
  EXPECT_EQ(o.seed, 7u);
}

}  // namespace
}  // namespace stereoloop
