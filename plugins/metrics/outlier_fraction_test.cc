#include "metrics/outlier_fraction.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "metrics/metric_test_util.h"

namespace stereoloop::metrics {
namespace {

using testing::ConstantDisparity;
using testing::Evaluate;
using testing::MakePair;

TEST(OutlierFractionTest, SmoothMapHasNoOutliers) {
  const cv::Size size(40, 30);
  Disparity d = ConstantDisparity(size, 10.0f);
  // A slanted plane (0.25 px per column) is one component and never jumps.
  for (int x = 0; x < size.width; ++x) d.value.col(x).setTo(10.0f + 0.25f * x);
  EXPECT_EQ(Evaluate("outlier-fraction", Observation(MakePair(size), d)).value, 0.0);
}

TEST(OutlierFractionTest, SpecklesAreSmallBlobsOffTheirSurroundings) {
  const cv::Size size(30, 30);
  Disparity d = ConstantDisparity(size, 10.0f);
  d.value(cv::Rect(5, 5, 3, 3)).setTo(30.0f);  // 9 px blob.
  d.value.at<float>(20, 20) = 12.5f;           // 1 px, 2.5 px off: its own component.
  d.value.at<float>(25, 5) = 10.75f;           // Within 1 px of its neighbours: not a speckle.
  const Observation obs(MakePair(size), d);
  EXPECT_DOUBLE_EQ(Evaluate("outlier-fraction", obs).value, 10.0 / 900.0);
  const cv::Mat mask = OutlierMask(obs);
  EXPECT_EQ(mask.at<uchar>(6, 6), 255);
  EXPECT_EQ(mask.at<uchar>(20, 20), 255);
  EXPECT_EQ(mask.at<uchar>(25, 5), 0);
}

TEST(OutlierFractionTest, LargeBlobsAreNotSpecklesButJumpsAreOutliers) {
  const cv::Size size(150, 150);
  Disparity d = ConstantDisparity(size, 10.0f);
  // A one-pixel-wide column at 13 px: 150 px, connected, larger than a speckle; every pixel of it
  // is 3 px off the median (10) of its 3x3 window.
  d.value.col(70).setTo(13.0f);
  // A 20x20 block at 30 px: a large region (no speckle), and its pixels agree with their median.
  d.value(cv::Rect(100, 100, 20, 20)).setTo(30.0f);
  const Observation obs(MakePair(size), d);
  // Block corners: 4 of 9 window pixels at 30 -> median 10 -> jump. The other block pixels and
  // the background next to it have a median on their own side.
  EXPECT_DOUBLE_EQ(Evaluate("outlier-fraction", obs).value, (150.0 + 4.0) / (150.0 * 150.0));
}

TEST(OutlierFractionTest, InvalidPixelsAreIgnoredAndAnEmptyMapIsUndefined) {
  const cv::Size size(20, 20);
  Disparity d = ConstantDisparity(size, 10.0f);
  d.value.at<float>(3, 3) = 50.0f;  // A 1-px spike, but invalid.
  d.valid.at<uchar>(3, 3) = 0;
  EXPECT_EQ(Evaluate("outlier-fraction", Observation(MakePair(size), d)).value, 0.0);
  d.valid.setTo(0);
  EXPECT_FALSE(Evaluate("outlier-fraction", Observation(MakePair(size), d)).defined());
}

}  // namespace
}  // namespace stereoloop::metrics
