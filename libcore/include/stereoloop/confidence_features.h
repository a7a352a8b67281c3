// Per-pixel confidence features: what a learned model reads to tell right disparities from wrong
// ones without ground truth. docs/metrics.md gives each feature's formula and source.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace stereoloop {

class Observation;

// The version of the feature definitions below. A model records the version it was trained on,
// and a model of another version is refused: retrain it (experiments/confidence/train).
inline constexpr int kConfidenceFeatureVersion = 2;

// Which inputs a feature needs: every matcher's disparity maps and images, or the matching costs
// that only matchers which keep them expose (fast-bm: Disparity::best_cost and
// uniqueness_margin).
enum class FeatureInputs { kDisparity, kDisparityAndCosts };

// How one feature is quantised for the model: kBins uniform bins over [lo, hi], values outside
// clamped to the end bins. The ranges hold nearly every value seen in training; beyond them the
// model's answer no longer changes.
struct FeatureDefinition {
  const char* name;
  float lo;
  float hi;
  bool needs_costs;
};

inline constexpr int kFeatureBins = 32;

// The features of `inputs`, in the model's order (the disparity features first, then the costs).
std::vector<FeatureDefinition> ConfidenceFeatureDefinitions(FeatureInputs inputs);
std::vector<std::string> ConfidenceFeatureNames(FeatureInputs inputs);

// The shared maps behind the features of one observation, computed once (box filters, the right
// view's match). Values() then gives one valid pixel's features. Needs an
// observation with a MatchSource (the left-right difference runs the matcher on the mirrored
// pair, Observation::RightDisparity) and, for kDisparityAndCosts, a disparity with best_cost and
// uniqueness_margin; throws InvalidArgument saying which is missing.
class ConfidenceFeatures {
 public:
  ConfidenceFeatures(const Observation& observation, FeatureInputs inputs);

  FeatureInputs inputs() const { return inputs_; }
  int count() const { return static_cast<int>(definitions_.size()); }
  const std::vector<FeatureDefinition>& definitions() const { return definitions_; }

  // The raw (unquantised) features of pixel (x, y), which must be valid: `out` holds count()
  // values. Thread-safe (reads only).
  void Values(int x, int y, float* out) const;
  // Values() quantised to bin indices 0..kFeatureBins-1 (what the model's tables index).
  void Bins(int x, int y, int* out) const;

  // The evaluation mask the features are defined on: valid pixels inside the ROI (255).
  const cv::Mat& valid() const { return valid_; }

 private:
  FeatureInputs inputs_;
  std::vector<FeatureDefinition> definitions_;
  cv::Mat valid_;           // CV_8UC1: the observation's ValidMask().
  cv::Mat disparity_;       // CV_32FC1: left disparity [px].
  cv::Mat right_;           // CV_32FC1: right disparity [px], NaN where invalid.
  cv::Mat count5_, count15_;  // CV_32FC1: valid pixels in the 5x5 / 15x15 window.
  cv::Mat sum5_, sum15_;      // CV_32FC1: sum of valid disparities in the window.
  cv::Mat sq5_, sq15_;        // CV_32FC1: sum of squared valid disparities in the window.
  cv::Mat texture_;           // CV_32FC1: mean |dI/dx| of the left view in 9x9 [grey/px].
  cv::Mat distinctiveness_;   // CV_32FC1: least 7x7 self-difference along the row [grey].
  cv::Mat match_error_;       // CV_32FC1: mean |I_L - I_R(x - d)| over valid 5x5 [grey].
  cv::Mat zero_error_;        // CV_32FC1: mean |I_L - I_R| (d = 0) in 5x5 [grey].
  cv::Mat best_cost_;         // CV_32SC1: the matcher's best SAD (costs only).
  cv::Mat margin_;            // CV_32FC1: second / best SAD (costs only).
  double min_disparity_ = 0.0, num_disparities_ = 1.0;
  double block_area_ = 1.0;
};

}  // namespace stereoloop
