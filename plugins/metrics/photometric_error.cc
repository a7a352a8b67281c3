// Photometric error: the right image warped into the left view by the disparity, compared with
// the left image.
#include "metrics/photometric_error.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "stereoloop/metric.h"
#include "stereoloop/registry.h"

namespace stereoloop::metrics {

PhotometricWarp WarpRightIntoLeft(const Observation& observation) {
  const cv::Mat& valid = observation.ValidMask();
  const cv::Mat& d = observation.disparity().value;
  const cv::Mat& right = observation.pair().right;
  PhotometricWarp warp;
  cv::Mat map_x(d.size(), CV_32FC1), map_y(d.size(), CV_32FC1);
  warp.mask = cv::Mat::zeros(d.size(), CV_8UC1);
  const float last = static_cast<float>(d.cols - 1);
  for (int y = 0; y < d.rows; ++y) {
    const float* dv = d.ptr<float>(y);
    const uchar* ok = valid.ptr<uchar>(y);
    float* mx = map_x.ptr<float>(y);
    float* my = map_y.ptr<float>(y);
    uchar* m = warp.mask.ptr<uchar>(y);
    for (int x = 0; x < d.cols; ++x) {
      mx[x] = ok[x] ? static_cast<float>(x) - dv[x] : -1.0f;
      my[x] = static_cast<float>(y);
      // Both interpolation taps inside the image: a match outside it has nothing to compare.
      m[x] = (ok[x] && mx[x] >= 0.0f && mx[x] <= last) ? 255 : 0;
    }
  }
  cv::Mat right_f;
  right.convertTo(right_f, CV_32F);
  cv::remap(right_f, warp.warped, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return warp;
}

namespace {

// mean |I_L(x, y) - I_R(x - d(x, y), y)| over the valid pixels whose match x - d lies inside the
// right image, with I_R linearly interpolated between the two nearest columns [grey levels of
// the 8-bit images, 0..255].
class PhotometricError : public Metric {
 public:
  MetricInfo Info() const override { return {"grey levels", Direction::kMinimize, false}; }

  MetricValue Evaluate(const Observation& observation) const override {
    const PhotometricWarp warp = WarpRightIntoLeft(observation);
    const cv::Mat& left = observation.pair().left;
    double sum = 0.0;
    long count = 0;
    for (int y = 0; y < left.rows; ++y) {
      const uchar* l = left.ptr<uchar>(y);
      const float* w = warp.warped.ptr<float>(y);
      const uchar* m = warp.mask.ptr<uchar>(y);
      for (int x = 0; x < left.cols; ++x) {
        if (!m[x]) continue;
        sum += std::abs(l[x] - static_cast<double>(w[x]));
        ++count;
      }
    }
    if (count == 0) {
      return MetricValue::Undefined("no valid disparity whose match lies inside the right image");
    }
    return MetricValue::Of(sum / count);
  }
};

}  // namespace
}  // namespace stereoloop::metrics

STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::PhotometricError, "photometric-error",
                           "Mean absolute grey difference between the left image and the right "
                           "image warped by the disparity (linear interpolation), over valid "
                           "pixels [grey levels 0..255, minimise]")
