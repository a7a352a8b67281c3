// Per-pixel confidence features: what a learned model reads to tell right disparities from wrong
// ones without ground truth. docs/metrics.md gives each feature's formula and source.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace stereoloop {

class Observation;

// The version of the feature definitions below. A model records the version it was trained on,
// and a model of another version is refused: retrain it (experiments/confidence/train).
inline constexpr int kConfidenceFeatureVersion = 5;

// Which inputs a feature needs: every matcher's disparity maps and images, or the matching costs
// that only matchers which keep them expose (fast-bm: Disparity::best_cost, uniqueness_margin
// and cost_curvature).
enum class FeatureInputs { kDisparity, kDisparityAndCosts };

// How one feature is quantised for the model: kFeatureBins uniform bins over [lo, hi], values
// outside clamped to the end bins. The ranges hold nearly every value seen in training; beyond
// them the model's answer no longer changes.
struct FeatureDefinition {
  const char* name;
  float lo;
  float hi;
  bool needs_costs;
  // The same value at every pixel of a map (block-size): a model looks its table up once per map.
  bool per_map = false;
};

inline constexpr int kFeatureBins = 32;
inline constexpr int kMaxConfidenceFeatures = 16;

// The features of `inputs`, in the model's order (the disparity features first, then the costs
// and the window size).
std::vector<FeatureDefinition> ConfidenceFeatureDefinitions(FeatureInputs inputs);
std::vector<std::string> ConfidenceFeatureNames(FeatureInputs inputs);

// The bin of a value, 0..kFeatureBins-1 (NaN, never expected, goes to bin 0).
int FeatureBin(const FeatureDefinition& feature, float value);

// The features of one image row, as ConfidenceFeatures::ForEachRow hands them out:
// values[j][x] is feature j at pixel (x, y), defined where valid[x] (255), unspecified elsewhere.
// The arrays live until the sink returns.
struct FeatureRow {
  int y = 0;
  int width = 0;
  const uchar* valid = nullptr;
  std::array<const float*, kMaxConfidenceFeatures> values{};
};

// The features of one observation, computed in one streaming pass per row band: every window
// statistic is a running column sum plus a row sum (O(1) per pixel whatever the window), no
// full-size intermediate map is made, and the bands run in parallel. Needs an observation with a
// MatchSource (the left-right difference reads the matcher's run on the mirrored pair,
// Observation::RightDisparity) and, for kDisparityAndCosts, a disparity with the three cost
// maps; throws InvalidArgument saying which is missing.
class ConfidenceFeatures {
 public:
  using RowSink = std::function<void(const FeatureRow&)>;

  ConfidenceFeatures(const Observation& observation, FeatureInputs inputs);

  FeatureInputs inputs() const { return inputs_; }
  int count() const { return static_cast<int>(definitions_.size()); }
  const std::vector<FeatureDefinition>& definitions() const { return definitions_; }

  // Hands every row to `sink` once: row bands in parallel (cv::parallel_for_), the rows of one
  // band in order on one thread. `sink` must be safe to call for different rows concurrently.
  void ForEachRow(const RowSink& sink) const;
  // Rows [y0, y1) only, in order, on the calling thread.
  void ComputeRows(int y0, int y1, const RowSink& sink) const;

  // The raw features of valid pixel (x, y), count() values; computes the rows it needs, so it
  // is for tests and spot checks, not for whole maps.
  void Values(int x, int y, float* out) const;

  // The evaluation mask the features are defined on: valid pixels inside the ROI (255).
  const cv::Mat& valid() const { return valid_; }

 private:
  FeatureInputs inputs_;
  std::vector<FeatureDefinition> definitions_;
  cv::Mat valid_;        // CV_8UC1: the observation's ValidMask().
  cv::Mat disparity_;    // CV_32FC1: left disparity [px].
  cv::Mat right_value_;  // CV_32FC1: right view's disparity [px], meaningful where right_valid_.
  cv::Mat right_valid_;  // CV_8UC1.
  cv::Mat left_, right_;  // CV_8UC1: the grey views.
  cv::Mat best_cost_;    // CV_32SC1 (costs only).
  cv::Mat margin_;       // CV_32FC1 (costs only).
  cv::Mat curvature_;    // CV_32SC1 (costs only).
  float min_disparity_ = 0.0f, num_disparities_ = 1.0f;  // [px]
  float block_ = 1.0f;                                   // blockSize [px]
  float block_area_ = 1.0f;                              // [px^2]
};

}  // namespace stereoloop
