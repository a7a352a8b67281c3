#include "stereoloop/confidence_features.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/utility.hpp>

#include "confidence_pass.h"
#include "stereoloop/error.h"
#include "stereoloop/observation.h"
#include "stereoloop/simd.h"

namespace stereoloop {

namespace {

// Version 3 (version 2 had no median deviation and no cost curvature, and computed the windows
// with OpenCV box filters on full-size maps, with reflected image borders; version 1 also had
// valid shares and the invalid distance, which describe the map's density, not the pixel's
// match: a controller raised the predicted quality by making the map denser). Ranges in each
// feature's unit (docs/metrics.md, "Per-pixel confidence"), in confidence_pass::Feature's order.
using confidence_pass::kFeatureCount;

constexpr FeatureDefinition kDefinitions[kFeatureCount] = {
    {"lr-diff", 0.0f, 8.0f, false},             // px; 8 = no valid match in the right view
    {"mean-deviation-5", 0.0f, 8.0f, false},    // px
    {"median-deviation-3", 0.0f, 8.0f, false},  // px
    {"std-5", 0.0f, 8.0f, false},               // px
    {"std-15", 0.0f, 16.0f, false},             // px
    {"border-distance", 0.0f, 64.0f, false},    // px
    {"disparity-position", 0.0f, 1.0f, false},  // fraction of the search range
    {"texture", 0.0f, 24.0f, false},            // grey levels / px
    {"distinctiveness", 0.0f, 24.0f, false},    // grey levels
    {"match-error", 0.0f, 32.0f, false},        // grey levels
    {"zero-shift-gain", -8.0f, 24.0f, false},   // grey levels
    {"cost-margin", 1.0f, 3.0f, true},          // ratio
    {"cost-best", 0.0f, 24.0f, true},           // SAD per block pixel [grey levels]
    {"cost-curvature", 0.0f, 32.0f, true},      // SAD per block pixel [grey levels]
};

// The matcher's window side [px], the same for every pixel of a map, after the pass's features
// in the cost model. The window changes what the other features read (a small window's
// disparities are noisier and its costs smaller where they are right): without it, the cost
// model predicted more wrong pixels at blockSize 15 than at 21 on its own training scenes while
// gt-err-2 fell (docs/results.md, Study 7). The disparity-only models (opencv-sgbm's, and BM's
// without costs) do without it: with it, SGBM's expected-error loop moved to windows with more
// outliers (docs/results.md, Study 6). One bin per odd size 3..33, 35 and above in the last.
constexpr FeatureDefinition kBlockSize = {"block-size", 3.0f, 35.0f, true, true};
static_assert(kFeatureCount + 1 <= kMaxConfidenceFeatures);

float ParameterOr(const Observation& observation, const char* name, float fallback) {
  const MatchSource& source = *observation.source();
  const auto it = source.parameters.find(name);
  if (it != source.parameters.end()) return static_cast<float>(it->second);
  const Parameter* p = source.matcher->Spec().Find(name);
  return p != nullptr ? static_cast<float>(p->default_value) : fallback;
}

}  // namespace

std::vector<FeatureDefinition> ConfidenceFeatureDefinitions(FeatureInputs inputs) {
  std::vector<FeatureDefinition> out;
  for (const auto& d : kDefinitions) {
    if (!d.needs_costs || inputs == FeatureInputs::kDisparityAndCosts) out.push_back(d);
  }
  if (inputs == FeatureInputs::kDisparityAndCosts) out.push_back(kBlockSize);
  return out;
}

std::vector<std::string> ConfidenceFeatureNames(FeatureInputs inputs) {
  std::vector<std::string> names;
  for (const auto& d : ConfidenceFeatureDefinitions(inputs)) names.emplace_back(d.name);
  return names;
}

int FeatureBin(const FeatureDefinition& f, float value) {
  // ConfidenceModel::Predict does the same arithmetic on whole rows. Clamping before the cast
  // keeps +-inf in the end bins.
  const float t = (value - f.lo) * (kFeatureBins / (f.hi - f.lo));
  return std::isnan(t) ? 0
                       : static_cast<int>(std::clamp(std::floor(t), 0.0f, kFeatureBins - 1.0f));
}

ConfidenceFeatures::ConfidenceFeatures(const Observation& observation, FeatureInputs inputs)
    : inputs_(inputs), definitions_(ConfidenceFeatureDefinitions(inputs)) {
  if (!observation.has_source()) {
    throw InvalidArgument(
        "confidence features need the matcher that produced the disparity (for the right "
        "view's match); build the Observation with a MatchSource");
  }
  const Disparity& disparity = observation.disparity();
  if (inputs == FeatureInputs::kDisparityAndCosts && !disparity.HasCostMaps()) {
    throw InvalidArgument(
        "the cost features need a matcher that exposes its matching costs (fast-bm); this "
        "disparity has no best_cost / uniqueness_margin / cost_curvature / "
        "cost_right_disparity: use the disparity-only features");
  }
  valid_ = observation.ValidMask();
  disparity_ = disparity.value;
  min_disparity_ = ParameterOr(observation, "minDisparity", 0.0f);
  num_disparities_ = std::max(1.0f, ParameterOr(observation, "numDisparities", 64.0f));
  block_ = ParameterOr(observation, "blockSize", 1.0f);
  block_area_ = std::max(1.0f, block_ * block_);
  if (inputs == FeatureInputs::kDisparityAndCosts) {
    // The right view from the same cost volume: no second matcher run.
    right_value_ = disparity.cost_right_disparity;
    cv::compare(right_value_, right_value_, right_valid_, cv::CMP_EQ);  // 255 where not NaN.
  } else {
    const Disparity& right = observation.RightDisparity();
    right_value_ = right.value;
    right_valid_ = right.valid;
  }
  left_ = observation.pair().left;
  right_ = observation.pair().right;
  CV_Assert(left_.type() == CV_8UC1 && right_.type() == CV_8UC1 &&
            disparity_.type() == CV_32FC1 && right_value_.type() == CV_32FC1 &&
            left_.size() == disparity_.size() && right_value_.size() == disparity_.size());
  if (inputs == FeatureInputs::kDisparityAndCosts) {
    best_cost_ = disparity.best_cost;
    margin_ = disparity.uniqueness_margin;
    curvature_ = disparity.cost_curvature;
  }
}

namespace {

template <class T>
confidence_pass::Plane<T> PlaneOf(const cv::Mat& m) {
  return {m.data, m.step[0]};
}

}  // namespace

void ConfidenceFeatures::ComputeRows(int y0, int y1, const RowSink& sink) const {
  y0 = std::max(0, y0);
  y1 = std::min(valid_.rows, y1);
  if (y0 >= y1) return;
  confidence_pass::Inputs in;
  in.width = valid_.cols;
  in.height = valid_.rows;
  in.valid = PlaneOf<std::uint8_t>(valid_);
  in.disparity = PlaneOf<float>(disparity_);
  in.right_value = PlaneOf<float>(right_value_);
  in.right_valid = PlaneOf<std::uint8_t>(right_valid_);
  in.left = PlaneOf<std::uint8_t>(left_);
  in.right = PlaneOf<std::uint8_t>(right_);
  in.costs = inputs_ == FeatureInputs::kDisparityAndCosts;
  if (in.costs) {
    in.best_cost = PlaneOf<std::int32_t>(best_cost_);
    in.curvature = PlaneOf<std::int32_t>(curvature_);
    in.margin = PlaneOf<float>(margin_);
  }
  in.min_disparity = min_disparity_;
  in.num_disparities = num_disparities_;
  in.block_area = block_area_;
  // The pass's features; a last per-map one (the cost model's block-size) is the same for every
  // pixel and comes from no pass.
  const bool per_map_last = definitions_.back().per_map;
  const int pass_features = per_map_last ? count() - 1 : count();
  in.num_features = pass_features;
  // The constant feature's row, padded as the pass's rows are (readers may load whole vectors).
  const std::vector<float> block_row(per_map_last ? static_cast<std::size_t>(in.width) + 32 : 0,
                                     block_);
  FeatureRow row;
  row.width = in.width;
  const confidence_pass::RowSink adapter = [&](int y, const float* const* values) {
    row.y = y;
    row.valid = valid_.ptr<uchar>(y);
    for (int j = 0; j < pass_features; ++j) row.values[static_cast<std::size_t>(j)] = values[j];
    if (per_map_last) row.values[static_cast<std::size_t>(pass_features)] = block_row.data();
    sink(row);
  };
  std::vector<unsigned char> scratch(confidence_pass::ScratchBytes(in.width));
#if defined(STEREOLOOP_HAVE_AVX2_KERNELS)
  if (ActiveSimdLevel() == SimdLevel::kAvx2) {
    confidence_pass::RunAvx2(in, y0, y1, adapter, scratch.data());
    return;
  }
#endif
  confidence_pass::RunBaseline(in, y0, y1, adapter, scratch.data());
}

void ConfidenceFeatures::ForEachRow(const RowSink& sink) const {
  const int rows = valid_.rows;
  // One band per thread, none under 32 rows: a band's start-up (its first 15 rows' quantities)
  // is a small share of its work.
  const int bands = std::max(1, std::min(rows / 32, cv::getNumThreads()));
  if (bands == 1) {
    ComputeRows(0, rows, sink);
    return;
  }
  cv::parallel_for_(
      cv::Range(0, bands),
      [&](const cv::Range& r) {
        for (int b = r.start; b < r.end; ++b) {
          ComputeRows(rows * b / bands, rows * (b + 1) / bands, sink);
        }
      },
      bands);
}

void ConfidenceFeatures::Values(int x, int y, float* out) const {
  ComputeRows(y, y + 1, [&](const FeatureRow& row) {
    for (int j = 0; j < count(); ++j) out[j] = row.values[static_cast<std::size_t>(j)][x];
  });
}

}  // namespace stereoloop
