// The learned confidence of the matcher's undecided map: for matchers with batch decisions
// (fast-bm), the confidence of each pixel of the search with no decision test applied
// (Matcher::Undecided), summed over the pixels the map at hand keeps. The decisions only choose
// which of the search's pixels to return and never change a value, so a pixel keeps one
// confidence whatever the decision parameters: these metrics decompose over the valid pixels
// (Metric::Decompose), and a batch of decision points on one search (a sweep, an online loop's
// frame) needs one confidence map for all of them instead of one each.
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "metrics/predicted_share.h"
#include "stereoloop/confidence_model.h"
#include "stereoloop/metric.h"
#include "stereoloop/observation.h"
#include "stereoloop/registry.h"

namespace stereoloop::metrics {
namespace {

double RoiArea(const Observation& observation) {
  return static_cast<double>(observation.EvaluationRegion().area());
}

template <PredictedShare kKind>
class SearchPredicted : public Metric {
 public:
  MetricInfo Info() const override { return {"%", Direction::kMinimize, false, true}; }

  bool Applicable(const Observation& observation, std::string* why) const override {
    if (!ConfidenceApplicable(observation, why)) return false;
    if (observation.source()->matcher->DecisionParameters().empty()) {
      if (why != nullptr) {
        *why = "needs a matcher with batch decisions (fast-bm), whose undecided map it reads; "
               "use predicted-bad-2 / predicted-err-2 with other matchers";
      }
      return false;
    }
    return true;
  }

  MetricValue Evaluate(const Observation& observation) const override {
    const cv::Mat p = observation.UndecidedConfidence();
    const cv::Mat& valid = observation.ValidMask();
    cv::Mat kept;
    p.copyTo(kept, valid);
    return Finish(cv::sum(kept)[0], cv::countNonZero(valid), RoiArea(observation));
  }

  std::optional<MaskedSums> Decompose(const Observation& observation) const override {
    MaskedSums out;
    cv::Mat p;
    observation.UndecidedConfidence().convertTo(p, CV_64FC1);
    out.terms = {p};
    const double roi = RoiArea(observation);
    out.finish = [roi](const std::vector<double>& sums, double valid_count) {
      return Finish(sums[0], valid_count, roi);
    };
    return out;
  }

 private:
  static MetricValue Finish(double good, double valid, double roi) {
    return PredictedShareValue(kKind, good, valid, roi);
  }
};

using SearchPredictedBad2 = SearchPredicted<PredictedShare::kBad>;
using SearchPredictedErr2 = SearchPredicted<PredictedShare::kErr>;
using SearchPredictedWrong2 = SearchPredicted<PredictedShare::kWrong>;

}  // namespace
}  // namespace stereoloop::metrics

STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::SearchPredictedBad2, "search-predicted-bad-2",
                           "predicted-bad-2 with each pixel's confidence taken on the undecided "
                           "map of its search (fast-bm), the same for every decision point: "
                           "100 * (|ROI| - sum P) / |ROI| [%, minimise; GT-free]")
STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::SearchPredictedErr2, "search-predicted-err-2",
                           "predicted-err-2 with each pixel's confidence taken on the undecided "
                           "map of its search (fast-bm): 100 * sum (1 - P) / |V| [%, minimise; "
                           "GT-free]")
STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::SearchPredictedWrong2, "search-predicted-wrong-2",
                           "Predicted share of the ROI returned but off by > 2 px, from the "
                           "undecided map's confidence (fast-bm): 100 * sum (1 - P) / |ROI| [%, "
                           "minimise; GT-free]; with search-predicted-bad-2 + L * this, a pixel is "
                           "worth returning when P > L / (1 + L)")
