// The learned confidence's metrics (GT-free): the mean confidence of the returned pixels and the
// predicted error rates, the estimates of gt-bad-2 and gt-err-2 (Observation::Confidence()).
#include <opencv2/core.hpp>
#include <string>

#include "metrics/predicted_share.h"
#include "stereoloop/confidence_model.h"
#include "stereoloop/metric.h"
#include "stereoloop/observation.h"
#include "stereoloop/registry.h"

namespace stereoloop::metrics {
namespace {

// Sums of the confidence P over the valid ROI pixels V, and the ROI's size.
struct ConfidenceSums {
  double valid = 0.0;     // |V|
  double good = 0.0;      // sum over V of P
  double roi = 0.0;       // |ROI|
};

ConfidenceSums Sum(const Observation& observation) {
  const cv::Mat& p = observation.Confidence().probability;
  const cv::Mat& valid = observation.ValidMask();
  ConfidenceSums s;
  s.valid = cv::countNonZero(valid);
  s.good = cv::sum(p)[0];  // P is 0 outside V.
  const cv::Rect image(0, 0, valid.cols, valid.rows);
  const cv::Rect roi = observation.disparity().roi & image;
  s.roi = roi.area() > 0 ? roi.area() : image.area();
  return s;
}

class ConfidenceMetric : public Metric {
 public:
  bool Applicable(const Observation& observation, std::string* why) const override {
    return ConfidenceApplicable(observation, why);
  }
};

// mean over V of P [fraction, maximise]: the expected share of returned pixels within 2 px.
class MeanConfidence : public ConfidenceMetric {
 public:
  MetricInfo Info() const override { return {"fraction", Direction::kMaximize, false, true}; }
  MetricValue Evaluate(const Observation& observation) const override {
    const ConfidenceSums s = Sum(observation);
    if (s.valid == 0) return MetricValue::Undefined("no valid pixel in the evaluation ROI");
    return MetricValue::Of(s.good / s.valid);
  }
};

// The predicted shares (predicted_share.h), from the confidence P of the map's own pixels:
//   predicted-bad-2   100 * (|ROI| - sum over V of P) / |ROI| [%]: the expected share of the ROI
//                     missing or off by more than 2 px, the GT-free estimate of gt-bad-2;
//   predicted-err-2   100 * sum over V of (1 - P) / |V| [%]: the expected share of returned
//                     pixels off by more than 2 px, the estimate of gt-err-2;
//   predicted-wrong-2 100 * sum over V of (1 - P) / |ROI| [%]: the expected share of the ROI
//                     returned but off by more than 2 px. Bounding it by the start's keeps the
//                     expected count of wrong pixels: a returned pixel more is then paid for by
//                     a wrong one fewer, where a bound on predicted-err-2 lets the wrong pixels
//                     grow with the density.
template <PredictedShare kKind>
class Predicted : public ConfidenceMetric {
 public:
  MetricInfo Info() const override { return {"%", Direction::kMinimize, false, true}; }
  MetricValue Evaluate(const Observation& observation) const override {
    const ConfidenceSums s = Sum(observation);
    return PredictedShareValue(kKind, s.good, s.valid, s.roi);
  }
};

using PredictedBad2 = Predicted<PredictedShare::kBad>;
using PredictedErr2 = Predicted<PredictedShare::kErr>;
using PredictedWrong2 = Predicted<PredictedShare::kWrong>;

}  // namespace
}  // namespace stereoloop::metrics

STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::MeanConfidence, "confidence",
                           "Mean learned confidence P(|d - gt| <= 2 px) of the valid pixels "
                           "[fraction, maximise; GT-free; a model per matcher family]")
STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::PredictedBad2, "predicted-bad-2",
                           "Predicted share of the ROI missing or off by > 2 px: 100 * (|ROI| - "
                           "sum P) / |ROI|, the GT-free estimate of gt-bad-2 [%, minimise]")
STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::PredictedErr2, "predicted-err-2",
                           "Predicted share of valid pixels off by > 2 px: 100 * sum (1 - P) / "
                           "|V|, the GT-free estimate of gt-err-2 [%, minimise]")
STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::PredictedWrong2, "predicted-wrong-2",
                           "Predicted share of the ROI returned but off by > 2 px: 100 * sum "
                           "(1 - P) / |ROI| [%, minimise; GT-free]")
