// "uniqueness-margin": a confidence metric without ground truth, from the matcher's own costs.
#include <cmath>
#include <opencv2/core.hpp>
#include <string>

#include "stereoloop/metric.h"
#include "stereoloop/registry.h"

namespace stereoloop::metrics {
namespace {

// The margin level a pixel must reach to count as confident: its best SAD outside best±1 is at
// least 1.5 times its best SAD, i.e. the runner-up match is 50 % worse. BM itself accepts a
// pixel from a margin of 1 + uniquenessRatio/100 on (1.15 at OpenCV's default), so this level
// separates the clear matches from the ones that merely passed.
constexpr double kConfidentMargin = 1.5;

// 100 * (valid ROI pixels with margin >= 1.5) / (valid ROI pixels), from
// Disparity::uniqueness_margin. Needs a matcher that exposes its costs (fast-bm).
class UniquenessMargin : public Metric {
 public:
  MetricInfo Info() const override { return {"%", Direction::kMaximize, false}; }

  bool Applicable(const Observation& observation, std::string* why) const override {
    if (!observation.disparity().uniqueness_margin.empty()) return true;
    if (why != nullptr) *why = kNoMargin;
    return false;
  }

  MetricValue Evaluate(const Observation& observation) const override {
    const cv::Mat& margin = observation.disparity().uniqueness_margin;
    if (margin.empty()) return MetricValue::Undefined(kNoMargin);
    if (margin.type() != CV_32FC1 || margin.size() != observation.disparity().size()) {
      return MetricValue::Undefined(
          "the matcher's uniqueness margin is not a CV_32FC1 map of "
          "the disparity's size");
    }
    const cv::Mat& valid = observation.ValidMask();
    long total = 0, confident = 0;
    for (int y = 0; y < valid.rows; ++y) {
      const uchar* v = valid.ptr<uchar>(y);
      const float* m = margin.ptr<float>(y);
      for (int x = 0; x < valid.cols; ++x) {
        if (v[x] == 0) continue;
        ++total;
        if (m[x] >= kConfidentMargin) ++confident;  // +inf (best SAD 0) counts as confident.
      }
    }
    if (total == 0) return MetricValue::Undefined("no valid pixel in the evaluation ROI");
    return MetricValue::Of(100.0 * static_cast<double>(confident) / static_cast<double>(total));
  }

  // One term: the pixel is confident (margin >= 1.5).
  std::optional<MaskedSums> Decompose(const Observation& observation) const override {
    const cv::Mat& margin = observation.disparity().uniqueness_margin;
    if (margin.type() != CV_32FC1 || margin.size() != observation.disparity().size()) {
      return std::nullopt;  // Evaluate says why.
    }
    cv::Mat confident;
    cv::compare(margin, kConfidentMargin, confident, cv::CMP_GE);  // 255 / 0.
    confident.convertTo(confident, CV_64FC1, 1.0 / 255.0);
    MaskedSums out;
    out.terms = {confident};
    out.finish = [](const std::vector<double>& sums, double valid_count) {
      if (valid_count == 0) return MetricValue::Undefined("no valid pixel in the evaluation ROI");
      return MetricValue::Of(100.0 * sums[0] / valid_count);
    };
    return out;
  }

 private:
  static constexpr const char* kNoMargin =
      "the matcher does not expose its matching costs (no uniqueness margin in the disparity); "
      "opencv-bm and opencv-sgbm do not, fast-bm does";
};

}  // namespace
}  // namespace stereoloop::metrics

STEREOLOOP_REGISTER_METRIC(stereoloop::metrics::UniquenessMargin, "uniqueness-margin",
                           "Share of valid pixels whose best SAD outside best+-1 is >= 1.5x the "
                           "best SAD: 100 * #confident / #valid [%, maximise; GT-free; needs a "
                           "matcher with costs, e.g. fast-bm]")
