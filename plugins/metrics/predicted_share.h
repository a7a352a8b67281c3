// The shares the learned confidence predicts, from the sum of its P over a map's valid ROI
// pixels: one formula for the confidence's metrics (confidence.cc) and for those of the
// undecided map (search_confidence.cc).
#pragma once

#include "stereoloop/metric.h"

namespace stereoloop::metrics {

// bad: the ROI missing or wrong, 100 (|ROI| - sum P) / |ROI| (the estimate of gt-bad-2);
// err: the returned pixels wrong, 100 (|V| - sum P) / |V| (of gt-err-2);
// wrong: the ROI returned but wrong, 100 (|V| - sum P) / |ROI|.
enum class PredictedShare { kBad, kErr, kWrong };

// `good`: sum of P over the valid ROI pixels V; `valid`: |V|; `roi`: the ROI's area [px]. In %;
// undefined on an empty ROI (bad, wrong) or with no valid pixel (err).
inline MetricValue PredictedShareValue(PredictedShare kind, double good, double valid,
                                       double roi) {
  if (kind == PredictedShare::kErr) {
    if (valid == 0) return MetricValue::Undefined("no valid pixel in the evaluation ROI");
    return MetricValue::Of(100.0 * (valid - good) / valid);
  }
  if (roi == 0) return MetricValue::Undefined("empty evaluation ROI");
  return MetricValue::Of(100.0 * (kind == PredictedShare::kBad ? roi - good : valid - good) / roi);
}

}  // namespace stereoloop::metrics
