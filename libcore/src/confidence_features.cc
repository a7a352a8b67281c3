#include "stereoloop/confidence_features.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "stereoloop/error.h"
#include "stereoloop/observation.h"

namespace stereoloop {

namespace {

// Version 2 (version 1 also had valid-share-5, valid-share-15 and invalid-distance: they
// describe the map's density, not the pixel's match, and a controller raised the predicted quality
// by making the map denser). Ranges in each feature's unit (docs/metrics.md, "Per-pixel confidence").
constexpr FeatureDefinition kDefinitions[] = {
    {"lr-diff", 0.0f, 8.0f, false},             // px; 8 = no valid match in the right view
    {"mean-deviation-5", 0.0f, 8.0f, false},    // px
    {"std-5", 0.0f, 8.0f, false},               // px
    {"std-15", 0.0f, 16.0f, false},             // px
    {"border-distance", 0.0f, 64.0f, false},    // px
    {"disparity-position", 0.0f, 1.0f, false},  // fraction of the search range
    {"texture", 0.0f, 24.0f, false},            // grey levels / px
    {"distinctiveness", 0.0f, 24.0f, false},    // grey levels
    {"match-error", 0.0f, 32.0f, false},        // grey levels
    {"zero-shift-gain", -8.0f, 24.0f, false},   // grey levels
    {"cost-margin", 1.0f, 3.0f, true},          // ratio
    {"cost-best", 0.0f, 24.0f, true},           // SAD per block pixel
};

float ParameterOr(const Observation& observation, const char* name, float fallback) {
  const MatchSource& source = *observation.source();
  const auto it = source.parameters.find(name);
  if (it != source.parameters.end()) return static_cast<float>(it->second);
  const Parameter* p = source.matcher->Spec().Find(name);
  return p != nullptr ? static_cast<float>(p->default_value) : fallback;
}

// Sums over a square window, zero outside the image (unnormalised box filter).
cv::Mat WindowSum(const cv::Mat& src, int side) {
  cv::Mat out;
  cv::boxFilter(src, out, CV_32F, cv::Size(side, side), cv::Point(-1, -1), false,
                cv::BORDER_CONSTANT);
  return out;
}

cv::Mat WindowMean(const cv::Mat& src, int side) {
  cv::Mat out;
  cv::boxFilter(src, out, CV_32F, cv::Size(side, side), cv::Point(-1, -1), true,
                cv::BORDER_REFLECT_101);
  return out;
}

}  // namespace

std::vector<FeatureDefinition> ConfidenceFeatureDefinitions(FeatureInputs inputs) {
  std::vector<FeatureDefinition> out;
  for (const auto& d : kDefinitions) {
    if (!d.needs_costs || inputs == FeatureInputs::kDisparityAndCosts) out.push_back(d);
  }
  return out;
}

std::vector<std::string> ConfidenceFeatureNames(FeatureInputs inputs) {
  std::vector<std::string> names;
  for (const auto& d : ConfidenceFeatureDefinitions(inputs)) names.emplace_back(d.name);
  return names;
}

ConfidenceFeatures::ConfidenceFeatures(const Observation& observation, FeatureInputs inputs)
    : inputs_(inputs), definitions_(ConfidenceFeatureDefinitions(inputs)) {
  if (!observation.has_source()) {
    throw InvalidArgument(
        "confidence features need the matcher that produced the disparity (for the right "
        "view's match); build the Observation with a MatchSource");
  }
  const Disparity& disparity = observation.disparity();
  if (inputs == FeatureInputs::kDisparityAndCosts &&
      (disparity.best_cost.empty() || disparity.uniqueness_margin.empty())) {
    throw InvalidArgument(
        "the cost features need a matcher that exposes its matching costs (fast-bm); this "
        "disparity has no best_cost / uniqueness_margin: use the disparity-only features");
  }
  valid_ = observation.ValidMask();
  disparity_ = disparity.value;
  min_disparity_ = ParameterOr(observation, "minDisparity", 0.0f);
  num_disparities_ = std::max(1.0f, ParameterOr(observation, "numDisparities", 64.0f));
  const double block = ParameterOr(observation, "blockSize", 1.0f);
  block_area_ = std::max(1.0, block * block);

  const Disparity& right = observation.RightDisparity();
  right_.create(right.value.size(), CV_32FC1);
  right_.setTo(std::numeric_limits<float>::quiet_NaN());
  right.value.copyTo(right_, right.valid);

  // Window statistics of the valid disparities (invalid pixels contribute nothing).
  cv::Mat v, d, d2;
  valid_.convertTo(v, CV_32F, 1.0 / 255.0);
  d = cv::Mat::zeros(disparity_.size(), CV_32FC1);
  disparity_.copyTo(d, valid_);
  cv::multiply(d, d, d2);
  count5_ = WindowSum(v, 5);
  count15_ = WindowSum(v, 15);
  sum5_ = WindowSum(d, 5);
  sum15_ = WindowSum(d, 15);
  sq5_ = WindowSum(d2, 5);
  sq15_ = WindowSum(d2, 15);

  // Image features on the grey views.
  const StereoPair& pair = observation.pair();
  cv::Mat gx;
  cv::Sobel(pair.left, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);  // dI/dx [grey / px]
  texture_ = WindowMean(cv::abs(gx), 9);
  // Distinctiveness (Manduchi & Tomasi): how unlike its neighbours along the row the left view's
  // 7x7 window is, the least mean |I_L(x) - I_L(x + s)| over s = +-2, +-4, +-8. A window that
  // repeats along the epipolar line has several equally good matches.
  cv::Mat left_f;
  pair.left.convertTo(left_f, CV_32F);
  distinctiveness_ = cv::Mat(left_f.size(), CV_32FC1, cv::Scalar(std::numeric_limits<float>::max()));
  for (int s : {-8, -4, -2, 2, 4, 8}) {
    cv::Mat shifted;
    const cv::Mat m = (cv::Mat_<float>(2, 3) << 1, 0, -s, 0, 1, 0);
    cv::warpAffine(left_f, shifted, m, left_f.size(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
    cv::Mat diff;
    cv::absdiff(left_f, shifted, diff);
    cv::min(distinctiveness_, WindowMean(diff, 7), distinctiveness_);
  }
  cv::Mat zero;
  cv::absdiff(pair.left, pair.right, zero);
  zero_error_ = WindowMean(zero, 5);
  cv::Mat ad = cv::Mat::zeros(disparity_.size(), CV_32FC1);
  const int width = disparity_.cols;
  for (int y = 0; y < disparity_.rows; ++y) {
    const float* dl = disparity_.ptr<float>(y);
    const uchar* ok = valid_.ptr<uchar>(y);
    const uchar* il = pair.left.ptr<uchar>(y);
    const uchar* ir = pair.right.ptr<uchar>(y);
    float* out = ad.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      if (!ok[x]) continue;
      const int xr = x - static_cast<int>(std::lround(dl[x]));
      out[x] = (xr >= 0 && xr < width) ? std::abs(static_cast<float>(il[x]) - ir[xr]) : 255.0f;
    }
  }
  match_error_ = WindowSum(ad, 5);
  if (inputs == FeatureInputs::kDisparityAndCosts) {
    best_cost_ = disparity.best_cost;
    margin_ = disparity.uniqueness_margin;
  }
}

void ConfidenceFeatures::Values(int x, int y, float* out) const {
  const float d = disparity_.at<float>(y, x);
  const int width = disparity_.cols, height = disparity_.rows;
  // lr-diff
  const long xr = std::lround(static_cast<double>(x) - d);
  float lr = 8.0f;
  if (xr >= 0 && xr < width) {
    const float dr = right_.at<float>(y, static_cast<int>(xr));
    if (std::isfinite(dr)) lr = std::min(8.0f, std::abs(d - dr));
  }
  out[0] = lr;
  // n >= 1: the pixel itself is valid.
  const float n5 = count5_.at<float>(y, x), n15 = count15_.at<float>(y, x);
  const float mean5 = sum5_.at<float>(y, x) / n5;
  const float mean15 = sum15_.at<float>(y, x) / n15;
  out[1] = std::abs(d - mean5);
  out[2] = std::sqrt(std::max(0.0f, sq5_.at<float>(y, x) / n5 - mean5 * mean5));
  out[3] = std::sqrt(std::max(0.0f, sq15_.at<float>(y, x) / n15 - mean15 * mean15));
  out[4] = std::min({static_cast<float>(x) - d, static_cast<float>(width - 1 - x),
                     static_cast<float>(y), static_cast<float>(height - 1 - y)});
  out[5] = static_cast<float>((d - min_disparity_) / num_disparities_);
  out[6] = texture_.at<float>(y, x);
  out[7] = distinctiveness_.at<float>(y, x);
  const float match = match_error_.at<float>(y, x) / n5;
  out[8] = match;
  out[9] = zero_error_.at<float>(y, x) - match;
  if (inputs_ == FeatureInputs::kDisparityAndCosts) {
    const float m = margin_.at<float>(y, x);
    out[10] = std::isfinite(m) ? m : 3.0f;
    out[11] = static_cast<float>(best_cost_.at<int>(y, x) / block_area_);
  }
}

void ConfidenceFeatures::Bins(int x, int y, int* out) const {
  float values[16];
  Values(x, y, values);
  for (int i = 0; i < count(); ++i) {
    const FeatureDefinition& f = definitions_[static_cast<std::size_t>(i)];
    const float t = (values[i] - f.lo) / (f.hi - f.lo) * kFeatureBins;
    // Clamping before the cast keeps +-inf in the end bins; NaN (never expected) goes to bin 0.
    out[i] = std::isnan(t) ? 0 : static_cast<int>(std::clamp(std::floor(t), 0.0f,
                                                              kFeatureBins - 1.0f));
  }
}

}  // namespace stereoloop
