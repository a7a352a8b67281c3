// Tests of the opencv-bm and opencv-sgbm adapters against cv::StereoBM / cv::StereoSGBM used
// directly on the same synthetic pair. What every matcher must do (domains enforced before
// OpenCV, bad pairs rejected, determinism, independent clones) is checked for every registered
// matcher by the conformance suite, tests/matcher_conformance_test.cc.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "matchers/opencv_common.h"
#include "stereoloop/error.h"
#include "stereoloop/matcher.h"
#include "stereoloop/registry.h"

namespace stereoloop::matchers {
namespace {

using ::testing::HasSubstr;

constexpr int kBackgroundDisparity = 4;
constexpr int kForegroundDisparity = 12;

// A textured scene: a background plane at disparity 4 and a rectangle in front of it at 12,
// with a flat (textureless) patch and sensor noise on the right view, so that occlusion,
// texture, uniqueness and speckle decisions all have something to act on.
StereoPair MakeSyntheticPair(cv::Size size = cv::Size(160, 120), uint64_t seed = 7) {
  cv::RNG rng(seed);
  cv::Mat scene(size.height, size.width + 2 * kForegroundDisparity, CV_8UC1);
  rng.fill(scene, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(scene, scene, cv::Size(3, 3), 0.8);
  // A low-contrast band (small texture sums) and a flat patch in the background.
  const cv::Rect band(0, size.height * 3 / 4, scene.cols, size.height / 8);
  if (!band.empty()) {
    cv::Mat low;
    scene(band).convertTo(low, CV_8UC1, 0.08, 118);
    low.copyTo(scene(band));
  }
  scene(cv::Rect(size.width * 3 / 4, size.height / 8, size.width / 6, size.height / 6)).setTo(128);

  // Right pixel (x, y) sees the scene point at x + d: left x matches right x - d.
  const cv::Rect foreground(size.width * 3 / 8, size.height / 4, size.width / 3, size.height / 2);
  cv::Mat right(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const int d = foreground.contains({x, y}) ? kForegroundDisparity : kBackgroundDisparity;
      right.at<uchar>(y, x) = scene.at<uchar>(y, x + d);
    }
  }
  cv::Mat noise(size, CV_16SC1);
  rng.fill(noise, cv::RNG::NORMAL, 0, 3);
  cv::Mat noisy;
  right.convertTo(noisy, CV_16SC1);
  noisy += noise;
  noisy.convertTo(right, CV_8UC1);

  StereoPair pair;
  pair.name = "synthetic-test";
  pair.left = scene(cv::Rect(0, 0, size.width, size.height)).clone();
  pair.right = right;
  return pair;
}

std::unique_ptr<Matcher> Create(const std::string& name) {
  return MatcherRegistry::Instance().Create(name);
}

int I(const ParameterSet& v, const std::string& name) { return IntValue(v, name); }

// BM's 16-bit output for `pair`, written into rows padded by max(0, minDisparity) columns.
// OpenCV 4.6 writes minDisparity columns past each row's end (see
// NoSpuriousDisparitiesLeftOfTheValidRegion); the padding takes them, as in the adapter.
cv::Mat ComputeBmPadded(cv::StereoBM& bm, const StereoPair& pair, int fill = 0) {
  cv::Mat padded(pair.left.rows, pair.left.cols + std::max(0, bm.getMinDisparity()), CV_16SC1,
                 cv::Scalar(fill));
  cv::Mat disp = padded.colRange(0, pair.left.cols);
  bm.compute(pair.left, pair.right, disp);
  EXPECT_EQ(disp.data, padded.data);
  return disp;
}

// cv::StereoBM configured from scratch with create() arguments and setters.
Disparity DirectBm(const StereoPair& pair, const ParameterSet& v) {
  cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create(I(v, "numDisparities"), I(v, "blockSize"));
  bm->setMinDisparity(I(v, "minDisparity"));
  bm->setSpeckleWindowSize(I(v, "speckleWindowSize"));
  bm->setSpeckleRange(I(v, "speckleRange"));
  bm->setDisp12MaxDiff(I(v, "disp12MaxDiff"));
  bm->setPreFilterType(I(v, "preFilterType"));
  bm->setPreFilterSize(I(v, "preFilterSize"));
  bm->setPreFilterCap(I(v, "preFilterCap"));
  bm->setTextureThreshold(I(v, "textureThreshold"));
  bm->setUniquenessRatio(I(v, "uniquenessRatio"));
  return Disparity::FromFixedPoint(ComputeBmPadded(*bm, pair), I(v, "minDisparity"));
}

// cv::StereoSGBM configured entirely through create()'s arguments.
Disparity DirectSgbm(const StereoPair& pair, const ParameterSet& v) {
  cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(
      I(v, "minDisparity"), I(v, "numDisparities"), I(v, "blockSize"), I(v, "P1"), I(v, "P2"),
      I(v, "disp12MaxDiff"), I(v, "preFilterCap"), I(v, "uniquenessRatio"),
      I(v, "speckleWindowSize"), I(v, "speckleRange"), I(v, "mode"));
  cv::Mat disp;
  sgbm->compute(pair.left, pair.right, disp);
  return Disparity::FromFixedPoint(disp, I(v, "minDisparity"));
}

Disparity Direct(const std::string& matcher, const StereoPair& pair, const ParameterSet& v) {
  return matcher == "opencv-bm" ? DirectBm(pair, v) : DirectSgbm(pair, v);
}

bool Same(const Disparity& a, const Disparity& b) {
  if (a.size() != b.size()) return false;
  return cv::countNonZero(a.valid != b.valid) == 0 && cv::countNonZero(a.value != b.value) == 0;
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no exception";
}

// ---- registration and defaults -------------------------------------------------------------

TEST(OpenCvMatchers, AreRegistered) {
  EXPECT_TRUE(MatcherRegistry::Instance().Has("opencv-bm"));
  EXPECT_TRUE(MatcherRegistry::Instance().Has("opencv-sgbm"));
  EXPECT_EQ(Create("opencv-bm")->Spec().owner(), "opencv-bm");
  EXPECT_EQ(Create("opencv-sgbm")->Spec().owner(), "opencv-sgbm");
}

TEST(OpenCvBm, DefaultsAreThoseOfAFreshStereoBm) {
  const cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create();
  const std::map<std::string, int> opencv = {
      {"minDisparity", bm->getMinDisparity()},
      {"numDisparities", bm->getNumDisparities()},  // create(0) stores 64.
      {"blockSize", bm->getBlockSize()},
      {"speckleWindowSize", bm->getSpeckleWindowSize()},
      {"speckleRange", bm->getSpeckleRange()},
      {"disp12MaxDiff", bm->getDisp12MaxDiff()},
      {"preFilterType", bm->getPreFilterType()},
      {"preFilterSize", bm->getPreFilterSize()},
      {"preFilterCap", bm->getPreFilterCap()},
      {"textureThreshold", bm->getTextureThreshold()},
      {"uniquenessRatio", bm->getUniquenessRatio()},
  };
  const ParameterSet defaults = Create("opencv-bm")->Spec().Defaults();
  ASSERT_EQ(defaults.size(), opencv.size());
  for (const auto& [name, value] : opencv) {
    ASSERT_TRUE(defaults.count(name)) << name;
    EXPECT_EQ(defaults.at(name), value) << name;
  }
  EXPECT_EQ(defaults.at("numDisparities"), 64);
}

TEST(OpenCvSgbm, DefaultsAreThoseOfAFreshStereoSgbm) {
  const cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create();
  const std::map<std::string, int> opencv = {
      {"minDisparity", sgbm->getMinDisparity()},
      {"numDisparities", sgbm->getNumDisparities()},
      {"blockSize", sgbm->getBlockSize()},
      {"speckleWindowSize", sgbm->getSpeckleWindowSize()},
      {"speckleRange", sgbm->getSpeckleRange()},
      {"disp12MaxDiff", sgbm->getDisp12MaxDiff()},
      {"preFilterCap", sgbm->getPreFilterCap()},
      {"uniquenessRatio", sgbm->getUniquenessRatio()},
      {"P1", sgbm->getP1()},
      {"P2", sgbm->getP2()},
      {"mode", sgbm->getMode()},
  };
  const ParameterSet defaults = Create("opencv-sgbm")->Spec().Defaults();
  ASSERT_EQ(defaults.size(), opencv.size());
  for (const auto& [name, value] : opencv) {
    ASSERT_TRUE(defaults.count(name)) << name;
    EXPECT_EQ(defaults.at(name), value) << name;
  }
}

// Help and a box for every parameter are checked for every matcher by the conformance suite
// (tests/matcher_conformance_test.cc); OpenCV's setters take ints only.
TEST(OpenCvMatchers, EveryParameterIsIntegral) {
  for (const std::string name : {"opencv-bm", "opencv-sgbm"}) {
    for (const Parameter& p : Create(name)->Spec().parameters()) {
      EXPECT_TRUE(p.IsIntegral()) << name << " " << p.name;
    }
  }
}

// ---- same output as OpenCV used directly ---------------------------------------------------

TEST(OpenCvMatchers, DefaultsMatchOpenCvAndFindTheSyntheticDisparities) {
  const StereoPair pair = MakeSyntheticPair();
  for (const std::string name : {"opencv-bm", "opencv-sgbm"}) {
    auto matcher = Create(name);
    const Disparity ours = matcher->Compute(pair, {{"numDisparities", 32}});
    EXPECT_EQ(ours.value.type(), CV_32FC1);
    EXPECT_EQ(ours.valid.type(), CV_8UC1);
    EXPECT_EQ(ours.roi, cv::Rect(0, 0, pair.left.cols, pair.left.rows));
    EXPECT_TRUE(Same(ours, Direct(name, pair, matcher->Spec().Complete({{"numDisparities", 32}}))))
        << name;
    // Not a vacuous comparison: most of the background is found at its true disparity.
    const cv::Rect background(40, 100, 100, 15);
    cv::Mat near_truth =
        (cv::abs(ours.value(background) - kBackgroundDisparity) <= 0.5) & ours.valid(background);
    EXPECT_GT(cv::countNonZero(near_truth), background.area() / 2) << name;
  }
}

struct EffectCase {
  std::string parameter;
  double value;
  ParameterSet context;  // Other non-default values the parameter needs to have an effect.
};

// For every parameter: setting it through the adapter gives exactly what OpenCV gives for the
// same values, and differs from leaving it at its default (so it really reached OpenCV).
void CheckEveryParameterReachesOpenCv(const std::string& name,
                                      const std::vector<EffectCase>& cases) {
  const StereoPair pair = MakeSyntheticPair();
  auto matcher = Create(name);
  std::set<std::string> covered;
  for (const EffectCase& c : cases) {
    covered.insert(c.parameter);
    ParameterSet with = c.context;
    with[c.parameter] = c.value;
    const Disparity base = matcher->Compute(pair, c.context);
    const Disparity ours = matcher->Compute(pair, with);
    EXPECT_TRUE(Same(ours, Direct(name, pair, matcher->Spec().Complete(with))))
        << name << " " << FormatParameters(matcher->Spec(), with);
    EXPECT_FALSE(Same(ours, base))
        << name << ": " << c.parameter << " = " << c.value << " has no effect";
  }
  for (const Parameter& p : matcher->Spec().parameters()) {
    EXPECT_TRUE(covered.count(p.name)) << name << ": " << p.name << " not tested";
  }
}

TEST(OpenCvBm, EveryParameterReachesOpenCv) {
  const ParameterSet noisy = {{"blockSize", 5}, {"uniquenessRatio", 0}, {"textureThreshold", 0}};
  ParameterSet speckle_range = noisy, speckle_window = noisy;
  speckle_range["speckleWindowSize"] = 100;
  speckle_window["speckleRange"] = 16;
  CheckEveryParameterReachesOpenCv("opencv-bm", {
                                                    {"minDisparity", 3, {}},
                                                    {"numDisparities", 32, {}},
                                                    {"blockSize", 9, {}},
                                                    {"speckleWindowSize", 100, speckle_window},
                                                    {"speckleRange", 64, speckle_range},
                                                    {"disp12MaxDiff", 0, {}},
                                                    {"preFilterType", 0, {}},
                                                    {"preFilterSize", 21, {{"preFilterType", 0}}},
                                                    {"preFilterCap", 10, {}},
                                                    {"textureThreshold", 3000, {}},
                                                    {"uniquenessRatio", 50, {}},
                                                });
}

TEST(OpenCvSgbm, EveryParameterReachesOpenCv) {
  const ParameterSet penalties = {{"P1", 24}, {"P2", 96}};
  CheckEveryParameterReachesOpenCv("opencv-sgbm",
                                   {
                                       {"minDisparity", 3, {}},
                                       {"numDisparities", 32, {}},
                                       {"blockSize", 7, {}},
                                       {"speckleWindowSize", 100, {{"speckleRange", 2}}},
                                       {"speckleRange", 4, {{"speckleWindowSize", 100}}},
                                       {"disp12MaxDiff", 8, {}},
                                       {"preFilterCap", 63, {}},
                                       {"uniquenessRatio", 20, {}},
                                       {"P1", 72, penalties},
                                       {"P2", 800, penalties},
                                       {"mode", 1, {}},
                                       {"mode", 2, {}},
                                       {"mode", 3, {}},
                                   });
}

// Random legal parameter vectors: the adapter and OpenCV agree pixel for pixel.
void CheckRandomVectorsMatchOpenCv(const std::string& name, int count) {
  const StereoPair pair = MakeSyntheticPair();
  auto matcher = Create(name);
  const ParameterSpec& spec = matcher->Spec();
  cv::RNG rng(20240601);
  int compared = 0;
  for (int attempt = 0; attempt < 50 * count && compared < count; ++attempt) {
    ParameterSet v;
    for (const Parameter& p : spec.parameters()) {
      // Keep the search range small enough for the 160 px wide image most of the time.
      const double hi = p.name == "numDisparities" ? 96 : p.name == "minDisparity" ? 32 : p.hi;
      const double lo = p.name == "minDisparity" ? -32 : p.lo;
      v[p.name] = p.Snap(rng.uniform(lo, hi));
    }
    if (!spec.Validate(v, pair.size(), nullptr)) continue;
    ++compared;
    EXPECT_TRUE(Same(matcher->Compute(pair, v), Direct(name, pair, v)))
        << name << " " << FormatParameters(spec, v);
  }
  EXPECT_EQ(compared, count) << name;
}

TEST(OpenCvBm, RandomParameterVectorsMatchOpenCv) {
  CheckRandomVectorsMatchOpenCv("opencv-bm", 25);
}

TEST(OpenCvSgbm, RandomParameterVectorsMatchOpenCv) {
  CheckRandomVectorsMatchOpenCv("opencv-sgbm", 25);
}

// ---- domains and rules ---------------------------------------------------------------------

TEST(OpenCvBm, DomainErrorsNameTheRule) {
  const StereoPair pair = MakeSyntheticPair();
  auto bm = Create("opencv-bm");
  auto compute = [&](const ParameterSet& v) { return [&, v] { bm->Compute(pair, v); }; };
  EXPECT_EQ(Message(compute({{"blockSize", 4}})), "blockSize = 4: must be odd, 5..255");
  EXPECT_EQ(Message(compute({{"numDisparities", 20}})),
            "numDisparities = 20: must be a multiple of 16, 16..512");
  EXPECT_EQ(Message(compute({{"numDisparities", 0}})),
            "numDisparities = 0: must be a multiple of 16, 16..512");
  EXPECT_EQ(Message(compute({{"preFilterCap", 64}})),
            "preFilterCap = 64: must be an integer, 1..63");
  EXPECT_EQ(Message(compute({{"preFilterType", 2}})),
            "preFilterType = 2: must be one of NORMALIZED_RESPONSE (0), XSOBEL (1)");
  EXPECT_EQ(Message(compute({{"blockSize", 121}, {"numDisparities", 16}})),
            "blockSize = 121: must be smaller than the image's width and height (160x120), as "
            "OpenCV's StereoBM requires");
  EXPECT_EQ(Message(compute({{"preFilterType", 0}, {"preFilterSize", 121}})),
            "preFilterSize = 121: must not exceed the image height 120 with preFilterType = "
            "NORMALIZED_RESPONSE");
  EXPECT_NO_THROW(bm->Compute(pair, {{"preFilterType", 1}, {"preFilterSize", 121}}));
  EXPECT_EQ(Message(compute({{"numDisparities", 144}})),
            "minDisparity = 0, numDisparities = 144, blockSize = 21: no column of a 160 px wide "
            "image can get a disparity (needs a width of at least 164 px); lower numDisparities "
            "or blockSize");
  EXPECT_THROW(bm->Compute(pair, {{"blockSize", 4}}), InvalidArgument);
  EXPECT_EQ(Message(compute({{"x", 1}})),
            "unknown parameter 'x' of opencv-bm (known: minDisparity, numDisparities, "
            "blockSize, speckleWindowSize, speckleRange, disp12MaxDiff, preFilterType, "
            "preFilterSize, preFilterCap, textureThreshold, uniquenessRatio)");
  EXPECT_THROW(bm->Compute(pair, {{"x", 1}}), NotFound);
}

TEST(OpenCvSgbm, DomainErrorsNameTheRule) {
  const StereoPair pair = MakeSyntheticPair();
  auto sgbm = Create("opencv-sgbm");
  auto compute = [&](const ParameterSet& v) { return [&, v] { sgbm->Compute(pair, v); }; };
  EXPECT_EQ(Message(compute({{"blockSize", 2}})), "blockSize = 2: must be odd, 1..31");
  EXPECT_EQ(Message(compute({{"mode", 4}})),
            "mode = 4: must be one of SGBM (0), HH (1), SGBM_3WAY (2), HH4 (3)");
  const std::string p2_rule =
      "need 0 < P1 < P2 (OpenCV would silently change this pair), or P1 = P2 = 0 for OpenCV's "
      "built-in penalties P1 = 2, P2 = 5";
  EXPECT_EQ(Message(compute({{"P1", 10}, {"P2", 5}})), "P1 = 10, P2 = 5: " + p2_rule);
  EXPECT_EQ(Message(compute({{"P1", 10}, {"P2", 10}})), "P1 = 10, P2 = 10: " + p2_rule);
  EXPECT_EQ(Message(compute({{"P1", 0}, {"P2", 100}})), "P1 = 0, P2 = 100: " + p2_rule);
  EXPECT_EQ(Message(compute({{"P1", 10}})), "P1 = 10, P2 = 0: " + p2_rule);
  EXPECT_NO_THROW(sgbm->Compute(pair, {{"P1", 10}, {"P2", 11}}));

  StereoPair small = MakeSyntheticPair(cv::Size(60, 20));
  EXPECT_EQ(Message([&] {
              sgbm->Compute(small, {{"blockSize", 21}});
            }),
            "blockSize = 21: must not exceed the image's width and height (60x20)");
  EXPECT_EQ(Message([&] {
              sgbm->Compute(small, {{"numDisparities", 48}, {"minDisparity", 12}});
            }),
            "minDisparity = 12, numDisparities = 48: no column of a 60 px wide image can get a "
            "disparity (needs a width of at least 61 px); lower numDisparities");
  EXPECT_THAT(Message(compute({{"x", 1}})), HasSubstr("unknown parameter 'x' of opencv-sgbm"));
}

// The width rule is exactly OpenCV's limit: at the minimum width BM writes every pixel and finds
// a disparity somewhere; one pixel narrower it writes nothing useful (or nothing at all).
TEST(OpenCvBm, WidthRuleIsOpenCvsLimit) {
  auto bm = Create("opencv-bm");
  const int kSentinel = 12345;
  for (const auto& [min_d, num_d, block] : std::vector<std::tuple<int, int, int>>{
           {0, 64, 21}, {-20, 32, 5}, {10, 16, 9}, {-80, 48, 7}, {-16, 16, 15}, {30, 32, 5}}) {
    const ParameterSet v = bm->Spec().Complete({{"minDisparity", min_d},
                                                {"numDisparities", num_d},
                                                {"blockSize", block},
                                                {"textureThreshold", 0},
                                                {"uniquenessRatio", 0}});
    const int width = MinWidthForBm(min_d, num_d, block);
    for (const int w : {width, width - 1}) {
      const StereoPair pair = MakeSyntheticPair(cv::Size(w, 40));
      cv::Ptr<cv::StereoBM> direct = cv::StereoBM::create(num_d, block);
      direct->setMinDisparity(min_d);
      direct->setTextureThreshold(0);
      direct->setUniquenessRatio(0);
      const cv::Mat disp = ComputeBmPadded(*direct, pair, kSentinel);
      const int unwritten = cv::countNonZero(disp == kSentinel);
      const int valid = cv::countNonZero((disp > (min_d - 1) * 16) & (disp != kSentinel));
      if (w == width) {
        EXPECT_EQ(unwritten, 0) << min_d << " " << num_d << " " << block;
        EXPECT_GT(valid, 0) << min_d << " " << num_d << " " << block;
        EXPECT_NO_THROW(bm->Compute(pair, v));
      } else {
        EXPECT_EQ(valid, 0) << min_d << " " << num_d << " " << block;
        EXPECT_THROW(bm->Compute(pair, v), InvalidArgument);
      }
    }
  }
}

TEST(OpenCvSgbm, WidthRuleIsOpenCvsLimit) {
  auto sgbm = Create("opencv-sgbm");
  for (const auto& [min_d, num_d] :
       std::vector<std::pair<int, int>>{{0, 16}, {0, 64}, {-20, 32}, {12, 48}, {-70, 16}}) {
    const int width = MinWidthForSgbm(min_d, num_d);
    const StereoPair wide_enough = MakeSyntheticPair(cv::Size(width, 30));
    const StereoPair too_narrow = MakeSyntheticPair(cv::Size(width - 1, 30));
    for (const int mode : {0, 1, 2, 3}) {
      const ParameterSet v = {{"minDisparity", min_d}, {"numDisparities", num_d}, {"mode", mode}};
      EXPECT_NO_THROW(sgbm->Compute(wide_enough, v)) << min_d << " " << num_d << " " << mode;
      EXPECT_THROW(sgbm->Compute(too_narrow, v), InvalidArgument);
      if (mode == 2) continue;  // MODE_SGBM_3WAY would terminate the process here.
      const Disparity direct = DirectSgbm(too_narrow, sgbm->Spec().Complete(v));
      EXPECT_EQ(cv::countNonZero(direct.valid), 0) << min_d << " " << num_d << " " << mode;
    }
  }
}

// OpenCV 4.6's BM writes minDisparity columns past the end of each row. In a plain (continuous)
// output they land at the left border of the next row, and in the row below the valid region
// nothing overwrites them: disparities where no window fits. The adapter's output has none.
TEST(OpenCvBm, NoSpuriousDisparitiesLeftOfTheValidRegion) {
  const StereoPair pair = MakeSyntheticPair();
  auto bm = Create("opencv-bm");
  const int block = 9, num_d = 32, h = block / 2;
  for (const int min_d : {1, 8, 30}) {
    const ParameterSet v = {{"minDisparity", min_d},
                            {"numDisparities", num_d},
                            {"blockSize", block},
                            {"textureThreshold", 0},
                            {"uniquenessRatio", 0}};
    // OpenCV's valid region (getValidDisparityROI with whole-image ROIs).
    const int x0 = min_d + num_d - 1 + h;
    const cv::Rect roi(x0, h, pair.left.cols - h - x0, pair.left.rows - 2 * h);
    cv::Mat outside(pair.size(), CV_8UC1, cv::Scalar(255));
    outside(roi).setTo(0);

    const Disparity ours = bm->Compute(pair, v);
    EXPECT_EQ(cv::countNonZero(ours.valid & outside), 0) << min_d;
    EXPECT_GT(cv::countNonZero(ours.valid), roi.area() / 2) << min_d;

    cv::Ptr<cv::StereoBM> direct = cv::StereoBM::create(num_d, block);
    direct->setMinDisparity(min_d);
    direct->setTextureThreshold(0);
    direct->setUniquenessRatio(0);
    cv::Mat plain;
    direct->compute(pair.left, pair.right, plain);
    const Disparity opencv = Disparity::FromFixedPoint(plain, min_d);
    EXPECT_GT(cv::countNonZero(opencv.valid & outside), 0)
        << "OpenCV no longer writes past row ends (minDisparity " << min_d
        << "); the padded output in opencv_bm.cc is no longer needed";
    // Inside the valid region the two agree.
    EXPECT_EQ(cv::countNonZero(ours.valid(roi) != opencv.valid(roi)), 0) << min_d;
    EXPECT_EQ(cv::countNonZero(ours.value(roi) != opencv.value(roi)), 0) << min_d;
  }
}

// ---- opencv-bm's cost twin -------------------------------------------------------------------

// With the cost view on, opencv-bm's maps stay OpenCV's and carry the costs of fast-bm's run
// with the same parameters (bit for bit the same map), in the instance and in its clones; with
// it off, no costs.
TEST(OpenCvBm, TheCostViewAddsFastBmsCostsToOpenCvsMap) {
  const StereoPair pair = MakeSyntheticPair();
  const ParameterSet params = {{"numDisparities", 32}, {"blockSize", 9}, {"uniquenessRatio", 5},
                               {"speckleWindowSize", 50}, {"speckleRange", 2}};
  auto bm = Create("opencv-bm");
  const Disparity plain = bm->Compute(pair, params);
  EXPECT_FALSE(plain.HasCostMaps());
  EXPECT_FALSE(bm->ProvidesUniquenessMargin());

  ASSERT_TRUE(bm->SetCostRightView(true));
  EXPECT_TRUE(bm->ProvidesUniquenessMargin());
  auto fast = Create("fast-bm");
  ASSERT_TRUE(fast->SetCostRightView(true));
  const Disparity twin = fast->Compute(pair, params);
  const std::unique_ptr<Matcher> clone = bm->Clone();
  for (Matcher* m : {bm.get(), clone.get()}) {
    const Disparity ours = m->Compute(pair, params);
    EXPECT_TRUE(Same(ours, plain));
    ASSERT_TRUE(ours.HasCostMaps());
    EXPECT_EQ(cv::countNonZero((ours.best_cost != twin.best_cost) & ours.valid), 0);
    EXPECT_EQ(cv::countNonZero((ours.cost_curvature != twin.cost_curvature) & ours.valid), 0);
    EXPECT_EQ(cv::countNonZero((ours.uniqueness_margin != twin.uniqueness_margin) & ours.valid), 0);
    // Bit for bit (NaN where no searched pixel reaches a right pixel): compared as integers.
    const auto bits = [](const cv::Mat& m) { return cv::Mat(m.size(), CV_32SC1, m.data, m.step); };
    EXPECT_EQ(cv::countNonZero(bits(ours.cost_right_disparity) != bits(twin.cost_right_disparity)),
              0);
  }

  ASSERT_TRUE(bm->SetCostRightView(false));
  EXPECT_FALSE(bm->Compute(pair, params).HasCostMaps());
}

// ---- failures ------------------------------------------------------------------------------

TEST(OpenCvMatchers, ComputeErrorCarriesTheParameterValues) {
  const StereoPair pair = MakeSyntheticPair();
  const ParameterSpec& spec = Create("opencv-bm")->Spec();
  const std::string message = ComputeErrorMessage(
      "opencv-bm", pair, spec, spec.Complete({{"blockSize", 9}}), "OpenCV(4.6.0) boom");
  EXPECT_EQ(message,
            "opencv-bm failed on 'synthetic-test' (160x120) with minDisparity=0 "
            "numDisparities=64 blockSize=9 speckleWindowSize=0 speckleRange=0 disp12MaxDiff=-1 "
            "preFilterType=XSOBEL preFilterSize=9 preFilterCap=31 textureThreshold=10 "
            "uniquenessRatio=15: OpenCV(4.6.0) boom");
}

}  // namespace
}  // namespace stereoloop::matchers
