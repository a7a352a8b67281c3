// Left-right consistency against a genuine right-to-left match: the same matcher, run on the
// swapped and mirrored pair (Observation::RightDisparity), not OpenCV's disp12MaxDiff check.
#include <cmath>
#include <opencv2/core.hpp>
#include <string>

#include "stereoloop/metric.h"
#include "stereoloop/registry.h"

namespace stereoloop::metrics {
namespace {

// Largest |d_left(x) - d_right(x - d_left(x))| that still counts as consistent [px].
constexpr double kTolerancePx = 1.0;

// share = #{valid left pixels x with a valid right disparity at xr = round(x - d) inside the
// image and |d - d_right(xr)| <= 1 px} / #{valid left pixels}, in [0, 1]. A valid left pixel whose
// match falls outside the image or on an invalid right pixel counts as inconsistent.
class LrConsistency : public Metric {
 public:
  MetricInfo Info() const override { return {"fraction", Direction::kMaximize, false}; }

  bool Applicable(const Observation& observation, std::string* why) const override {
    if (observation.has_source()) return true;
    if (why) {
      *why =
          "needs the matcher that produced the disparity (to match the mirrored pair right to "
          "left), and this observation has none; the closed loop (tune, track, compare) "
          "gives it";
    }
    return false;
  }

  MetricValue Evaluate(const Observation& observation) const override {
    const cv::Mat& valid = observation.ValidMask();
    const int total = cv::countNonZero(valid);
    if (total == 0) return MetricValue::Undefined("no valid disparity in the evaluation ROI");
    if (!observation.has_source()) {
      return MetricValue::Undefined("no matcher source to compute the right view's disparity");
    }
    const Disparity& right = observation.RightDisparity();
    const cv::Mat& d = observation.disparity().value;
    const int width = d.cols;
    long consistent = 0;
    for (int y = 0; y < d.rows; ++y) {
      const float* dl = d.ptr<float>(y);
      const uchar* ok = valid.ptr<uchar>(y);
      const float* dr = right.value.ptr<float>(y);
      const uchar* rok = right.valid.ptr<uchar>(y);
      for (int x = 0; x < width; ++x) {
        if (!ok[x]) continue;
        const long xr = std::lround(x - static_cast<double>(dl[x]));
        if (xr < 0 || xr >= width || !rok[xr] || !std::isfinite(dr[xr])) continue;
        if (std::abs(static_cast<double>(dl[x]) - dr[xr]) <= kTolerancePx) ++consistent;
      }
    }
    return MetricValue::Of(static_cast<double>(consistent) / total);
  }
};

}  // namespace
}  // namespace stereoloop::metrics

STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::LrConsistency, "lr-consistency",
                           "Share of valid left pixels whose disparity agrees within 1 px with the "
                           "matcher's right-to-left match on the mirrored pair [fraction, "
                           "maximise]")
