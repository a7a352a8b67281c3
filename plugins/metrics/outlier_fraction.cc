// Outliers a disparity map shows without ground truth: small isolated blobs (speckles) and
// pixels that jump against their neighbourhood.
#include "metrics/outlier_fraction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <vector>

#include "stereoloop/metric.h"
#include "stereoloop/registry.h"

namespace stereoloop::metrics {

cv::Mat OutlierMask(const Observation& observation) {
  const cv::Mat& valid = observation.ValidMask();
  const cv::Mat& d = observation.disparity().value;
  // Speckles: cv::filterSpeckles on 1/16 px fixed point, invalid pixels set to a value no
  // disparity takes (the filter skips pixels equal to newVal and sets speckles to it).
  constexpr short kNone = std::numeric_limits<short>::min();
  cv::Mat fixed(d.size(), CV_16SC1, cv::Scalar(kNone));
  for (int y = 0; y < d.rows; ++y) {
    const float* dv = d.ptr<float>(y);
    const uchar* ok = valid.ptr<uchar>(y);
    short* f = fixed.ptr<short>(y);
    for (int x = 0; x < d.cols; ++x) {
      if (ok[x]) {
        f[x] = static_cast<short>(std::clamp(std::lround(16.0 * dv[x]), -32767L, 32767L));
      }
    }
  }
  cv::Mat filtered = fixed.clone();
  cv::filterSpeckles(filtered, kNone, kOutlierSpeckleSize,
                     static_cast<double>(16 * kOutlierSpeckleRangePx));

  cv::Mat outliers = cv::Mat::zeros(d.size(), CV_8UC1);
  std::vector<float> window;
  window.reserve(9);
  for (int y = 0; y < d.rows; ++y) {
    const uchar* ok = valid.ptr<uchar>(y);
    const short* f = filtered.ptr<short>(y);
    uchar* out = outliers.ptr<uchar>(y);
    for (int x = 0; x < d.cols; ++x) {
      if (!ok[x]) continue;
      if (f[x] == kNone) {  // Removed by the speckle filter.
        out[x] = 255;
        continue;
      }
      // Jumps: |d - median of the valid disparities in the 3x3 window (centre included)|.
      window.clear();
      for (int yy = std::max(0, y - 1); yy <= std::min(d.rows - 1, y + 1); ++yy) {
        for (int xx = std::max(0, x - 1); xx <= std::min(d.cols - 1, x + 1); ++xx) {
          if (valid.at<uchar>(yy, xx)) window.push_back(d.at<float>(yy, xx));
        }
      }
      std::nth_element(window.begin(), window.begin() + window.size() / 2, window.end());
      const double median = window[window.size() / 2];
      if (std::abs(d.at<float>(y, x) - median) > kOutlierJumpPx) out[x] = 255;
    }
  }
  return outliers;
}

namespace {

// #{valid pixels in a speckle or jumping} / #{valid pixels} in the ROI, in [0, 1]; see
// OutlierMask for the two rules.
class OutlierFraction : public Metric {
 public:
  MetricInfo Info() const override { return {"fraction", Direction::kMinimize, false}; }

  MetricValue Evaluate(const Observation& observation) const override {
    const int total = cv::countNonZero(observation.ValidMask());
    if (total == 0) return MetricValue::Undefined("no valid disparity in the evaluation ROI");
    return MetricValue::Of(static_cast<double>(cv::countNonZero(OutlierMask(observation))) / total);
  }
};

}  // namespace
}  // namespace stereoloop::metrics

STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::OutlierFraction, "outlier-fraction",
                           "Share of valid pixels in speckles (4-connected blobs of <= 100 px, "
                           "neighbours within 1 px) or off the 3x3 median by more than 2 px "
                           "[fraction, minimise]")
