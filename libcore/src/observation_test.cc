#include "stereoloop/observation.h"

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "stereoloop/error.h"
#include "stereoloop/matcher.h"

namespace stereoloop {
namespace {

StereoPair GreyPair(cv::Size size) {
  StereoPair pair;
  pair.name = "observation-test";
  pair.left = cv::Mat(size, CV_8UC1, cv::Scalar(100));
  pair.right = cv::Mat(size, CV_8UC1, cv::Scalar(100));
  return pair;
}

Camera TestCamera(double doffs_px) {
  Camera camera;
  camera.focal_px = 480.0;
  camera.baseline_m = 0.12;
  camera.cx = 31.5;
  camera.cy = 19.25;
  camera.doffs_px = doffs_px;
  return camera;
}

// Random disparities in [1, 64) px, about a fifth of them invalid; ROI = whole image.
Disparity RandomDisparity(cv::Size size) {
  Disparity d;
  d.value.create(size, CV_32FC1);
  cv::randu(d.value, 1.0, 64.0);
  cv::Mat draw(size, CV_8UC1);
  cv::randu(draw, 0, 256);
  d.valid = draw > 50;
  d.roi = cv::Rect(0, 0, size.width, size.height);
  return d;
}

TEST(ObservationTest, ValidMaskIsRestrictedToTheRoi) {
  const cv::Size size(20, 10);
  const StereoPair pair = GreyPair(size);
  Disparity d;
  d.value = cv::Mat(size, CV_32FC1, cv::Scalar(7.0f));
  d.valid = cv::Mat(size, CV_8UC1, cv::Scalar(255));
  d.valid.at<uchar>(3, 5) = 0;                                        // Invalid inside the ROI.
  d.value.at<float>(4, 6) = std::numeric_limits<float>::quiet_NaN();  // Valid flag, NaN value.
  d.roi = cv::Rect(2, 1, 10, 5);
  const Observation obs(pair, d);
  const cv::Mat& mask = obs.ValidMask();
  ASSERT_EQ(mask.size(), size);
  ASSERT_EQ(mask.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(mask), 10 * 5 - 2);
  EXPECT_EQ(cv::countNonZero(mask(d.roi)), 10 * 5 - 2);
  EXPECT_EQ(mask.at<uchar>(1, 2), 255);  // ROI corner.
  EXPECT_EQ(mask.at<uchar>(0, 2), 0);    // Just above the ROI.
  EXPECT_EQ(mask.at<uchar>(1, 12), 0);   // Just right of the ROI.
  EXPECT_EQ(mask.at<uchar>(3, 5), 0);
  EXPECT_EQ(mask.at<uchar>(4, 6), 0);
}

TEST(ObservationTest, EmptyRoiMeansTheWholeImageAndRoiIsClippedToIt) {
  const cv::Size size(8, 6);
  const StereoPair pair = GreyPair(size);
  Disparity d;
  d.value = cv::Mat(size, CV_32FC1, cv::Scalar(3.0f));
  d.valid = cv::Mat(size, CV_8UC1, cv::Scalar(255));
  d.roi = cv::Rect();
  EXPECT_EQ(cv::countNonZero(Observation(pair, d).ValidMask()), 48);
  d.roi = cv::Rect(4, 3, 100, 100);  // Reaches past the image.
  EXPECT_EQ(cv::countNonZero(Observation(pair, d).ValidMask()), 4 * 3);
}

TEST(ObservationTest, RejectsADisparityOfAnotherSize) {
  const StereoPair pair = GreyPair(cv::Size(10, 10));
  EXPECT_THROW(Observation(pair, RandomDisparity(cv::Size(12, 10))), InvalidArgument);
}

TEST(ObservationTest, DepthIsFocalTimesBaselineOverDisparityPlusDoffs) {
  const cv::Size size(64, 40);
  StereoPair pair = GreyPair(size);
  pair.camera = TestCamera(/*doffs_px=*/12.5);
  const Disparity d = RandomDisparity(size);
  const Observation obs(pair, d);
  const cv::Mat& depth = obs.Depth();
  ASSERT_EQ(depth.type(), CV_32FC1);
  ASSERT_EQ(depth.size(), size);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const float z = depth.at<float>(y, x);
      if (d.valid.at<uchar>(y, x)) {
        const double expected = 480.0 * 0.12 / (d.value.at<float>(y, x) + 12.5);
        EXPECT_NEAR(z, expected, 1e-6 * expected) << "at " << x << "," << y;
      } else {
        EXPECT_TRUE(std::isnan(z)) << "at " << x << "," << y;
      }
    }
  }
}

TEST(ObservationTest, DepthAndPointsNeedACamera) {
  const StereoPair pair = GreyPair(cv::Size(8, 8));
  const Observation obs(pair, RandomDisparity(cv::Size(8, 8)));
  try {
    obs.Depth();
    FAIL() << "Depth() without a camera did not throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("needs a camera"), std::string::npos) << e.what();
  }
  EXPECT_THROW(obs.Points(), InvalidArgument);
}

TEST(ObservationTest, PointsMatchReprojectImageTo3DWithTheSameQ) {
  const cv::Size size(64, 40);
  for (const double doffs : {0.0, 23.75}) {
    StereoPair pair = GreyPair(size);
    pair.camera = TestCamera(doffs);
    const Disparity d = RandomDisparity(size);
    const Observation obs(pair, d);
    const cv::Mat& points = obs.Points();
    ASSERT_EQ(points.type(), CV_32FC3);
    ASSERT_EQ(points.size(), size);

    cv::Mat reference;
    cv::reprojectImageTo3D(d.value, reference, cv::Mat(pair.camera->Q()), false, CV_32F);
    const cv::Mat& depth = obs.Depth();
    int compared = 0;
    for (int y = 0; y < size.height; ++y) {
      for (int x = 0; x < size.width; ++x) {
        const cv::Vec3f p = points.at<cv::Vec3f>(y, x);
        if (!d.valid.at<uchar>(y, x)) {
          EXPECT_TRUE(std::isnan(p[0]) && std::isnan(p[1]) && std::isnan(p[2]));
          continue;
        }
        const cv::Vec3f r = reference.at<cv::Vec3f>(y, x);
        for (int c = 0; c < 3; ++c) {
          EXPECT_NEAR(p[c], r[c], 1e-5 * (1.0 + std::abs(r[c])))
              << "doffs " << doffs << " at " << x << "," << y << " c " << c;
        }
        // Z of eq. 13 is the depth, and the point lies on the pixel's ray.
        EXPECT_NEAR(p[2], depth.at<float>(y, x), 1e-5 * depth.at<float>(y, x));
        EXPECT_NEAR(p[0], (x - 31.5) * p[2] / 480.0, 1e-5 * (1.0 + std::abs(p[0])));
        ++compared;
      }
    }
    EXPECT_GT(compared, size.area() / 2);
  }
}

TEST(ObservationTest, PointsAtOrBeyondInfinityAreNaN) {
  const cv::Size size(4, 1);
  StereoPair pair = GreyPair(size);
  pair.camera = TestCamera(/*doffs_px=*/2.0);
  Disparity d;
  d.value = (cv::Mat_<float>(1, 4) << -2.0f, -3.0f, 0.0f, 10.0f);
  d.valid = cv::Mat(size, CV_8UC1, cv::Scalar(255));
  d.roi = cv::Rect(0, 0, 4, 1);
  const Observation obs(pair, d);
  EXPECT_TRUE(std::isinf(obs.Depth().at<float>(0, 0)));  // d + doffs = 0.
  EXPECT_TRUE(std::isnan(obs.Points().at<cv::Vec3f>(0, 0)[2]));
  EXPECT_TRUE(std::isnan(obs.Points().at<cv::Vec3f>(0, 1)[2]));  // d + doffs < 0.
  EXPECT_NEAR(obs.Points().at<cv::Vec3f>(0, 2)[2], 480.0 * 0.12 / 2.0, 1e-5);
  EXPECT_NEAR(obs.Points().at<cv::Vec3f>(0, 3)[2], 480.0 * 0.12 / 12.0, 1e-5);
}

TEST(ObservationTest, HoropterInMetresAndInPixelsGiveTheSameMask) {
  const cv::Size size(64, 40);
  StereoPair pair = GreyPair(size);
  pair.camera = TestCamera(/*doffs_px=*/4.0);
  const Camera& camera = *pair.camera;
  const Disparity d = RandomDisparity(size);
  const double zmin = 1.0, zmax = 2.5;  // f·B = 57.6: d in [19.04, 53.6] px.
  const Observation metres(pair, d, Horopter::FromMetres(zmin, zmax, camera));
  const Observation pixels(
      pair, d,
      Horopter::FromPixels(camera.DisparityFromDepth(zmax), camera.DisparityFromDepth(zmin)));
  const cv::Mat& mask = metres.HoropterMask();
  ASSERT_EQ(mask.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(mask != pixels.HoropterMask()), 0);

  // And both select exactly the valid pixels whose depth lies in [zmin, zmax].
  const cv::Mat& depth = metres.Depth();
  int inside = 0;
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const float z = depth.at<float>(y, x);
      const bool expected = d.valid.at<uchar>(y, x) && z >= zmin && z <= zmax;
      EXPECT_EQ(mask.at<uchar>(y, x) != 0, expected) << "at " << x << "," << y << " Z " << z;
      inside += expected;
    }
  }
  EXPECT_GT(inside, 0);
  EXPECT_LT(inside, cv::countNonZero(d.valid));
}

TEST(ObservationTest, HoropterBandIsInclusiveAndOmittedHoropterSegmentsEveryValidPixel) {
  const cv::Size size(6, 1);
  const StereoPair pair = GreyPair(size);
  Disparity d;
  d.value = (cv::Mat_<float>(1, 6) << 9.99f, 10.0f, 15.0f, 20.0f, 20.01f, 15.0f);
  d.valid = (cv::Mat_<uchar>(1, 6) << 255, 255, 255, 255, 255, 0);
  d.roi = cv::Rect(0, 0, 6, 1);
  const Observation banded(pair, d, Horopter::FromPixels(10.0, 20.0));
  const cv::Mat expected = (cv::Mat_<uchar>(1, 6) << 0, 255, 255, 255, 0, 0);
  EXPECT_EQ(cv::countNonZero(banded.HoropterMask() != expected), 0);

  const Observation open(pair, d);
  EXPECT_EQ(cv::countNonZero(open.HoropterMask() != open.ValidMask()), 0);
  EXPECT_EQ(cv::countNonZero(open.HoropterMask()), 5);
}

TEST(ObservationTest, RoiExcludesPixelsFromEveryMask) {
  const cv::Size size(10, 8);
  StereoPair pair = GreyPair(size);
  GroundTruth gt;
  gt.disparity = cv::Mat(size, CV_32FC1, cv::Scalar(12.0f));
  gt.valid = cv::Mat(size, CV_8UC1, cv::Scalar(255));
  pair.ground_truth = gt;
  Disparity d;
  d.value = cv::Mat(size, CV_32FC1, cv::Scalar(12.0f));
  d.valid = cv::Mat(size, CV_8UC1, cv::Scalar(255));
  d.roi = cv::Rect(3, 2, 4, 5);
  const Observation obs(pair, d, Horopter::FromPixels(10.0, 14.0));
  for (const cv::Mat* mask : {&obs.ValidMask(), &obs.HoropterMask(), &obs.GroundTruthMask()}) {
    EXPECT_EQ(cv::countNonZero(*mask), 4 * 5);
    EXPECT_EQ(cv::countNonZero((*mask)(d.roi)), 4 * 5);
  }
}

TEST(ObservationTest, GroundTruthMaskIsValidNonOccludedAndInsideTheRoi) {
  const cv::Size size(10, 1);
  StereoPair pair = GreyPair(size);
  GroundTruth gt;
  gt.disparity = cv::Mat(size, CV_32FC1, cv::Scalar(5.0f));
  gt.valid = (cv::Mat_<uchar>(1, 10) << 255, 255, 0, 255, 255, 255, 255, 255, 255, 255);
  gt.nonoccluded = (cv::Mat_<uchar>(1, 10) << 255, 255, 255, 0, 255, 255, 255, 255, 255, 255);
  pair.ground_truth = gt;
  Disparity d;
  d.value = cv::Mat(size, CV_32FC1, cv::Scalar(0.0f));
  d.valid = cv::Mat::zeros(size, CV_8UC1);  // The estimate does not matter for the GT mask.
  d.roi = cv::Rect(0, 0, 8, 1);
  const Observation obs(pair, d);
  const cv::Mat expected = (cv::Mat_<uchar>(1, 10) << 255, 255, 0, 0, 255, 255, 255, 255, 0, 0);
  EXPECT_EQ(cv::countNonZero(obs.GroundTruthMask() != expected), 0);

  const StereoPair no_gt = GreyPair(size);
  EXPECT_THROW(Observation(no_gt, d).GroundTruthMask(), InvalidArgument);
}

TEST(ObservationTest, DerivedQuantitiesAreComputedOnceAndCached) {
  const cv::Size size(16, 12);
  StereoPair pair = GreyPair(size);
  pair.camera = TestCamera(1.0);
  GroundTruth gt;
  gt.disparity = cv::Mat(size, CV_32FC1, cv::Scalar(12.0f));
  gt.valid = cv::Mat(size, CV_8UC1, cv::Scalar(255));
  pair.ground_truth = gt;
  const Observation obs(pair, RandomDisparity(size), Horopter::FromPixels(10.0, 30.0));
  using Getter = const cv::Mat& (Observation::*)() const;
  for (const Getter get : {&Observation::ValidMask, &Observation::Depth, &Observation::Points,
                           &Observation::HoropterMask, &Observation::GroundTruthMask}) {
    const cv::Mat& first = (obs.*get)();
    const uchar* data = first.data;
    const cv::Mat& second = (obs.*get)();
    EXPECT_EQ(&first, &second);
    EXPECT_EQ(second.data, data);  // Not recomputed into a new buffer.
    EXPECT_FALSE(second.empty());
  }
}

// A brute-force matcher for the mirrored-pair tests: for each pixel, the disparity in
// [minDisparity, minDisparity + numDisparities) with the least SAD over a 1x5 window; invalid
// where the window or its match leaves the image. Counts how often it ran and on what.
class BruteForceMatcher : public Matcher {
 public:
  BruteForceMatcher() {
    Parameter min_d;
    min_d.name = "minDisparity";
    min_d.lo = -64;
    min_d.hi = 64;
    Parameter num_d;
    num_d.name = "numDisparities";
    num_d.lo = 1;
    num_d.hi = 64;
    num_d.default_value = 16;
    spec_ = ParameterSpec("brute-force", {min_d, num_d}, {});
  }
  const ParameterSpec& Spec() const override { return spec_; }
  Disparity Compute(const StereoPair& pair, const ParameterSet& params) override {
    const ParameterSet v = spec_.Complete(params);
    const int lo = static_cast<int>(v.at("minDisparity"));
    const int n = static_cast<int>(v.at("numDisparities"));
    ++*runs_;
    last_left_->push_back(pair.left.clone());
    Disparity d;
    d.value = cv::Mat::zeros(pair.size(), CV_32FC1);
    d.valid = cv::Mat::zeros(pair.size(), CV_8UC1);
    d.roi = cv::Rect(0, 0, pair.size().width, pair.size().height);
    const int w = pair.size().width;
    for (int y = 0; y < pair.size().height; ++y) {
      const uchar* l = pair.left.ptr<uchar>(y);
      const uchar* r = pair.right.ptr<uchar>(y);
      for (int x = 2; x + 2 < w; ++x) {
        int best = -1, best_cost = 1 << 30;
        for (int k = lo; k < lo + n; ++k) {
          if (x - k - 2 < 0 || x - k + 2 >= w) continue;
          int cost = 0;
          for (int t = -2; t <= 2; ++t) cost += std::abs(l[x + t] - r[x - k + t]);
          if (cost < best_cost) best_cost = cost, best = k;
        }
        if (best_cost == 0) {  // Exact matches only: the tests' textures make them unique.
          d.value.at<float>(y, x) = static_cast<float>(best);
          d.valid.at<uchar>(y, x) = 255;
        }
      }
    }
    return d;
  }
  std::unique_ptr<Matcher> Clone() const override {
    auto clone = std::make_unique<BruteForceMatcher>();
    clone->runs_ = runs_;
    clone->last_left_ = last_left_;
    return clone;
  }
  int runs() const { return *runs_; }
  const std::vector<cv::Mat>& lefts() const { return *last_left_; }

 private:
  ParameterSpec spec_;
  std::shared_ptr<int> runs_ = std::make_shared<int>(0);
  std::shared_ptr<std::vector<cv::Mat>> last_left_ = std::make_shared<std::vector<cv::Mat>>();
};

// Random texture; the right view is the left shifted so that left x matches right x - d(x):
// a background at disparity `back` with a block at disparity `front` in columns [fx0, fx1).
StereoPair LayeredPair(int width, int height, int back, int front, int fx0, int fx1) {
  cv::RNG rng(7);
  StereoPair pair;
  pair.name = "layered";
  cv::Mat texture_back(height, width + 64, CV_8UC1), texture_front(height, width + 64, CV_8UC1);
  rng.fill(texture_back, cv::RNG::UNIFORM, 0, 256);
  rng.fill(texture_front, cv::RNG::UNIFORM, 0, 256);
  pair.left.create(height, width, CV_8UC1);
  pair.right.create(height, width, CV_8UC1);
  // World column u is seen at left x = u and right x = u - d.
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const bool fl = x >= fx0 && x < fx1;
      pair.left.at<uchar>(y, x) = fl ? texture_front.at<uchar>(y, x) : texture_back.at<uchar>(y, x);
      // Right pixel x sees the front block when x + front is in [fx0, fx1).
      const bool fr = x + front >= fx0 && x + front < fx1;
      pair.right.at<uchar>(y, x) = fr ? texture_front.at<uchar>(y, x + front)
                                      : texture_back.at<uchar>(y, x + back);
    }
  }
  return pair;
}

TEST(ObservationTest, RightDisparityNeedsASource) {
  const StereoPair pair = GreyPair(cv::Size(8, 4));
  const Observation obs(pair, RandomDisparity(cv::Size(8, 4)));
  EXPECT_FALSE(obs.has_source());
  try {
    obs.RightDisparity();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("MatchSource"), std::string::npos) << e.what();
  }
}

TEST(ObservationTest, RightDisparityIsTheRightViewsDisparityInTheSameSignConvention) {
  const int back = 4, front = 12, fx0 = 30, fx1 = 50;
  const StereoPair pair = LayeredPair(80, 3, back, front, fx0, fx1);
  BruteForceMatcher matcher;
  const ParameterSet params = {{"minDisparity", 2}, {"numDisparities", 14}};
  const Disparity left = matcher.Compute(pair, params);
  // The left matcher finds the layers where they are visible.
  EXPECT_EQ(left.value.at<float>(1, 40), front);
  EXPECT_EQ(left.value.at<float>(1, 70), back);

  const Observation obs(pair, left, std::nullopt, MatchSource{&matcher, params});
  ASSERT_TRUE(obs.has_source());
  const Disparity& right = obs.RightDisparity();
  ASSERT_EQ(right.size(), pair.size());
  // The front block is at right columns [fx0 - front, fx1 - front); the background elsewhere.
  // Right pixel xr matches left xr + d, so the mirrored run gives positive disparities.
  for (int xr = fx0 - front + 3; xr < fx1 - front - 3; ++xr) {
    ASSERT_EQ(right.valid.at<uchar>(1, xr), 255) << xr;
    EXPECT_EQ(right.value.at<float>(1, xr), front) << xr;
  }
  for (int xr = fx1 - front + 3; xr < 70; ++xr) {
    if (xr + back >= fx0 && xr + back < fx1 + 3) continue;  // Background hidden in the left view.
    ASSERT_EQ(right.valid.at<uchar>(1, xr), 255) << xr;
    EXPECT_EQ(right.value.at<float>(1, xr), back) << xr;
  }
  // The right view's right border has no match in the left image (xr + d >= width).
  EXPECT_EQ(right.valid.at<uchar>(1, 79 - 1), 0);
  // Consistency both ways on the visible background and block.
  for (int x = 40; x < 45; ++x) {
    const int d = static_cast<int>(left.value.at<float>(1, x));
    EXPECT_EQ(right.value.at<float>(1, x - d), d);
  }
  // Computed once, on the mirrored swapped pair: its left view is the flipped right image.
  const int runs = matcher.runs();
  obs.RightDisparity();
  EXPECT_EQ(matcher.runs(), runs);
  cv::Mat flipped;
  cv::flip(pair.right, flipped, 1);
  EXPECT_EQ(cv::norm(matcher.lefts().back(), flipped, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace stereoloop
