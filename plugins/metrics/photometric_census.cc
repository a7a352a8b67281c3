// Census variant of the photometric error: robust to gain and offset differences between the
// views, which shift the absolute difference but not the census signature.
#include <bitset>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>

#include "stereoloop/metric.h"
#include "stereoloop/registry.h"

namespace stereoloop::metrics {
namespace {

constexpr int kRadius = 2;  // 5x5 window: 24 comparisons per pixel.

// Census signature of every pixel whose 5x5 window lies inside the image: bit k is set when the
// k-th neighbour (row-major, centre skipped) is darker than the centre. 0 near the border
// (`inside` says where it is defined).
cv::Mat Census(const cv::Mat& image) {
  cv::Mat out = cv::Mat::zeros(image.size(), CV_32SC1);
  for (int y = kRadius; y + kRadius < image.rows; ++y) {
    for (int x = kRadius; x + kRadius < image.cols; ++x) {
      const uchar c = image.at<uchar>(y, x);
      std::uint32_t bits = 0;
      for (int dy = -kRadius; dy <= kRadius; ++dy) {
        for (int dx = -kRadius; dx <= kRadius; ++dx) {
          if (dx == 0 && dy == 0) continue;
          bits = (bits << 1) | (image.at<uchar>(y + dy, x + dx) < c ? 1u : 0u);
        }
      }
      out.at<std::int32_t>(y, x) = static_cast<std::int32_t>(bits);
    }
  }
  return out;
}

// mean Hamming(census_L(x, y), census_R(round(x - d(x, y)), y)) over the valid pixels whose 5x5
// windows lie inside both images [bits, 0..24]. Nearest-pixel match: the census of an
// interpolated image is not defined.
class PhotometricCensus : public Metric {
 public:
  MetricInfo Info() const override { return {"bits", Direction::kMinimize, false}; }

  MetricValue Evaluate(const Observation& observation) const override {
    const cv::Mat& valid = observation.ValidMask();
    const cv::Mat& d = observation.disparity().value;
    const cv::Mat census_l = Census(observation.pair().left);
    const cv::Mat census_r = Census(observation.pair().right);
    double sum = 0.0;
    long count = 0;
    for (int y = kRadius; y + kRadius < d.rows; ++y) {
      const float* dv = d.ptr<float>(y);
      const uchar* ok = valid.ptr<uchar>(y);
      const std::int32_t* cl = census_l.ptr<std::int32_t>(y);
      const std::int32_t* cr = census_r.ptr<std::int32_t>(y);
      for (int x = kRadius; x + kRadius < d.cols; ++x) {
        if (!ok[x]) continue;
        const long xr = std::lround(x - static_cast<double>(dv[x]));
        if (xr < kRadius || xr + kRadius >= d.cols) continue;
        sum += std::bitset<32>(static_cast<std::uint32_t>(cl[x] ^ cr[xr])).count();
        ++count;
      }
    }
    if (count == 0) {
      return MetricValue::Undefined(
          "no valid disparity whose 5x5 census windows lie inside both images");
    }
    return MetricValue::Of(sum / count);
  }
};

}  // namespace
}  // namespace stereoloop::metrics

STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::PhotometricCensus, "photometric-census",
                           "Mean Hamming distance between 5x5 census signatures of each valid "
                           "left pixel and its match x - d in the right image [bits 0..24, "
                           "minimise]")
