// How much of the fixed evaluation ROI has a disparity.
#include <opencv2/core.hpp>

#include "stereoloop/metric.h"
#include "stereoloop/registry.h"

namespace stereoloop::metrics {
namespace {

// 100 · (valid pixels in the ROI) / (ROI area). The ROI is fixed, so a matcher setting that
// widens the invalid border (larger blockSize or numDisparities) lowers the density.
class Density : public Metric {
 public:
  MetricInfo Info() const override { return {"%", Direction::kMaximize, false}; }

  MetricValue Evaluate(const Observation& observation) const override {
    const Disparity& disparity = observation.disparity();
    const cv::Rect image(0, 0, disparity.value.cols, disparity.value.rows);
    const cv::Rect roi = disparity.roi.area() > 0 ? (disparity.roi & image) : image;
    if (roi.area() == 0) {
      return MetricValue::Undefined("empty evaluation region: the ROI does not overlap the image");
    }
    return MetricValue::Of(100.0 * cv::countNonZero(observation.ValidMask()) / roi.area());
  }

  // No term: the count of valid ROI pixels is the metric.
  std::optional<MaskedSums> Decompose(const Observation& observation) const override {
    const double area = observation.EvaluationRegion().area();
    MaskedSums out;
    out.finish = [area](const std::vector<double>&, double valid_count) {
      if (area == 0) {
        return MetricValue::Undefined("empty evaluation region: the ROI does not overlap the image");
      }
      return MetricValue::Of(100.0 * valid_count / area);
    };
    return out;
  }
};

}  // namespace
}  // namespace stereoloop::metrics

STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::Density, "density",
                           "Share of the fixed evaluation ROI with a disparity: "
                           "100 * #valid / #ROI px [%, maximise]")
