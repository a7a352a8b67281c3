// Builders for metric tests: hand-made pairs, disparities and observations.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "stereoloop/disparity.h"
#include "stereoloop/metric.h"
#include "stereoloop/observation.h"
#include "stereoloop/registry.h"
#include "stereoloop/stereo_pair.h"

namespace stereoloop::metrics::testing {

// A pair of mid-grey images of `size`, without camera or ground truth.
inline StereoPair MakePair(cv::Size size) {
  StereoPair pair;
  pair.name = "hand-made";
  pair.left = cv::Mat(size, CV_8UC1, cv::Scalar(128));
  pair.right = cv::Mat(size, CV_8UC1, cv::Scalar(128));
  return pair;
}

// Disparity `value` where `mask` is set, invalid elsewhere; the ROI is the whole image.
inline Disparity DisparityFromMask(const cv::Mat& mask, float value) {
  Disparity d;
  d.value = cv::Mat(mask.size(), CV_32FC1, cv::Scalar(0));
  d.value.setTo(value, mask);
  d.valid = cv::Mat::zeros(mask.size(), CV_8UC1);
  d.valid.setTo(255, mask);
  d.roi = cv::Rect(0, 0, mask.cols, mask.rows);
  return d;
}

// Disparity `d` at every pixel, all valid; the ROI is the whole image.
inline Disparity ConstantDisparity(cv::Size size, float d) {
  Disparity out;
  out.value = cv::Mat(size, CV_32FC1, cv::Scalar(d));
  out.valid = cv::Mat(size, CV_8UC1, cv::Scalar(255));
  out.roi = cv::Rect(0, 0, size.width, size.height);
  return out;
}

// Evaluates the registered metric `name` on `observation`.
inline MetricValue Evaluate(const std::string& name, const Observation& observation) {
  return MetricRegistry::Instance().Create(name)->Evaluate(observation);
}

}  // namespace stereoloop::metrics::testing
