// Ground-truth metrics: Middlebury bad-N, KITTI D1, end-point error and GT density, all over the
// GT evaluation pixels (valid GT, non-occluded where known, inside the evaluation ROI).
#include <cmath>
#include <numeric>

#include "metrics/gt_error.h"
#include "stereoloop/metric.h"
#include "stereoloop/registry.h"

namespace stereoloop::metrics {
namespace {

enum class GtKind {
  kBad,      // % of GT pixels missing or off by more than N px (Middlebury: missing is bad).
  kErr,      // % of GT pixels with an estimate that are off by more than N px.
  kDensity,  // % of GT pixels with an estimate.
  kD1,       // KITTI D1: % of GT pixels missing or off by > 3 px and > 5 % of the GT disparity.
  kEpe,      // Mean |d - gt| [px] over GT pixels with an estimate.
};

constexpr const char* kNoGtPixel =
    "no ground-truth pixel inside the evaluation ROI (GT missing, occluded or outside the ROI)";
constexpr const char* kNoEstimate = "no ground-truth pixel has an estimate (empty disparity map)";

// KITTI's outlier thresholds (devkit: d_err > 3 px and d_err / |d_gt| > 5 %).
constexpr double kD1AbsolutePx = 3.0;
constexpr double kD1Relative = 0.05;

// `threshold_tenths` is N in tenths of a pixel (5 = 0.5 px), so that thresholds stay exact
// integers; kinds without a threshold ignore it.
template <GtKind kKind, int threshold_tenths = 0>
class GtMetric : public Metric {
 public:
  MetricInfo Info() const override {
    const bool density = kKind == GtKind::kDensity;
    return {kKind == GtKind::kEpe ? "px" : "%",
            density ? Direction::kMaximize : Direction::kMinimize, true};
  }

  MetricValue Evaluate(const Observation& observation) const override {
    const GtErrors errors = CompareWithGroundTruth(observation);
    if (errors.gt_pixels == 0) return MetricValue::Undefined(kNoGtPixel);
    const double threshold = threshold_tenths / 10.0;
    const double per_gt = 100.0 / errors.gt_pixels;
    switch (kKind) {
      case GtKind::kBad:
        return MetricValue::Of(per_gt * (errors.missing() + errors.CountAbove(threshold)));
      case GtKind::kErr:
        if (errors.estimated() == 0) return MetricValue::Undefined(kNoEstimate);
        return MetricValue::Of(100.0 * errors.CountAbove(threshold) / errors.estimated());
      case GtKind::kDensity:
        return MetricValue::Of(per_gt * errors.estimated());
      case GtKind::kD1: {
        int outliers = errors.missing();
        for (int i = 0; i < errors.estimated(); ++i) {
          const double e = errors.abs_error[i];
          if (e > kD1AbsolutePx && e > kD1Relative * std::abs(errors.gt[i])) ++outliers;
        }
        return MetricValue::Of(per_gt * outliers);
      }
      case GtKind::kEpe:
        if (errors.estimated() == 0) return MetricValue::Undefined(kNoEstimate);
        return MetricValue::Of(
            std::accumulate(errors.abs_error.begin(), errors.abs_error.end(), 0.0) /
            errors.estimated());
    }
    return MetricValue::Undefined("unknown ground-truth metric kind");
  }

  // Terms: GT pixels, GT pixels that count as errors (above the threshold, or KITTI's outlier
  // rule), and |d - gt| for the end-point error; the same comparisons as CompareWithGroundTruth.
  std::optional<MaskedSums> Decompose(const Observation& observation) const override {
    const cv::Mat& evaluate = observation.GroundTruthMask();
    const int gt_pixels = cv::countNonZero(evaluate);
    MaskedSums out;
    if (gt_pixels == 0) {
      out.finish = [](const std::vector<double>&, double) {
        return MetricValue::Undefined(kNoGtPixel);
      };
      return out;
    }
    const cv::Mat& estimate = observation.disparity().value;
    const cv::Mat& truth = observation.pair().ground_truth->disparity;
    // The end-point error sums |d - gt|; the others count the pixels in error (an indicator).
    constexpr bool kSumsErrors = kKind == GtKind::kEpe;
    cv::Mat error(evaluate.size(), kSumsErrors ? CV_64FC1 : CV_8UC1, cv::Scalar::all(0));
    const double threshold = threshold_tenths / 10.0;
    for (int y = 0; y < evaluate.rows; ++y) {
      const uchar* e = evaluate.ptr<uchar>(y);
      const float* d = estimate.ptr<float>(y);
      const float* g = truth.ptr<float>(y);
      for (int x = 0; x < evaluate.cols; ++x) {
        if (!e[x]) continue;
        const double abs_error = std::abs(static_cast<double>(d[x]) - g[x]);
        if constexpr (kSumsErrors) {
          error.ptr<double>(y)[x] = abs_error;
        } else if constexpr (kKind == GtKind::kD1) {
          error.ptr<uchar>(y)[x] = abs_error > kD1AbsolutePx && abs_error > kD1Relative * std::abs(g[x]);
        } else {
          error.ptr<uchar>(y)[x] = abs_error > threshold;
        }
      }
    }
    out.terms = {evaluate, error};  // The GT mask itself counts the GT pixels.
    const double per_gt = 100.0 / gt_pixels;
    out.finish = [gt_pixels, per_gt](const std::vector<double>& sums, double) {
      const double estimated = sums[0], errors = sums[1];
      switch (kKind) {
        case GtKind::kBad:
        case GtKind::kD1:
          return MetricValue::Of(per_gt * (gt_pixels - estimated + errors));
        case GtKind::kErr:
          if (estimated == 0) return MetricValue::Undefined(kNoEstimate);
          return MetricValue::Of(100.0 * errors / estimated);
        case GtKind::kDensity:
          return MetricValue::Of(per_gt * estimated);
        case GtKind::kEpe:
          if (estimated == 0) return MetricValue::Undefined(kNoEstimate);
          return MetricValue::Of(errors / estimated);
      }
      return MetricValue::Undefined("unknown ground-truth metric kind");
    };
    return out;
  }
};

using GtBad05 = GtMetric<GtKind::kBad, 5>;
using GtBad1 = GtMetric<GtKind::kBad, 10>;
using GtBad2 = GtMetric<GtKind::kBad, 20>;
using GtBad4 = GtMetric<GtKind::kBad, 40>;
using GtErr2 = GtMetric<GtKind::kErr, 20>;
using GtDensity = GtMetric<GtKind::kDensity>;
using GtD1 = GtMetric<GtKind::kD1>;
using GtEpe = GtMetric<GtKind::kEpe>;

}  // namespace
}  // namespace stereoloop::metrics

STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::GtBad05, "gt-bad-0.5",
                           "100 * #GT px missing or |d - gt| > 0.5 px / #GT px [%, minimise]")
STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::GtBad1, "gt-bad-1",
                           "100 * #GT px missing or |d - gt| > 1 px / #GT px [%, minimise]")
STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::GtBad2, "gt-bad-2",
                           "100 * #GT px missing or |d - gt| > 2 px / #GT px [%, minimise]")
STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::GtBad4, "gt-bad-4",
                           "100 * #GT px missing or |d - gt| > 4 px / #GT px [%, minimise]")
STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::GtErr2, "gt-err-2",
                           "100 * #estimated GT px with |d - gt| > 2 px / #estimated GT px "
                           "[%, minimise]")
STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::GtDensity, "gt-density",
                           "100 * #GT px with an estimate / #GT px [%, maximise]")
STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::GtD1, "gt-d1",
                           "KITTI D1: 100 * #GT px missing or (|d - gt| > 3 px and > 5% of gt) / "
                           "#GT px [%, minimise]")
STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::GtEpe, "gt-epe",
                           "Mean |d - gt| over GT px with an estimate [px, minimise]")
