// The streaming pass behind ConfidenceFeatures (docs/metrics.md, "How they are computed"), built
// once per instruction set: confidence_pass_baseline.cc (OpenCV's 128-bit universal intrinsics:
// SSE2 on x86-64, NEON on ARM) and, on x86-64, confidence_pass_avx2.cc (256-bit AVX2, chosen at
// run time, stereoloop/simd.h). Both give the same features bit for bit.
//
// This header is shared by translation units compiled for different instruction sets, so it
// holds plain data only: no inline code an AVX2 unit could instantiate for everyone.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>

namespace stereoloop::confidence_pass {

// The features in the model's order (confidence_features.cc defines their names and ranges).
// The cost features come last: a disparity-only model reads a prefix.
enum Feature {
  kLrDiff,
  kMeanDeviation5,
  kMedianDeviation3,
  kStd5,
  kStd15,
  kBorderDistance,
  kDisparityPosition,
  kTexture,
  kDistinctiveness,
  kMatchError,
  kZeroShiftGain,
  kCostMargin,
  kCostBest,
  kCostCurvature,
  kFeatureCount
};

// A borrowed image plane: `height` rows of `step` bytes from `data`.
template <class T>
struct Plane {
  const unsigned char* data = nullptr;
  std::size_t step = 0;
};

struct Inputs {
  int width = 0, height = 0;
  Plane<std::uint8_t> valid;        // 255 where the features are defined.
  Plane<float> disparity;           // Left disparity [px].
  Plane<float> right_value;         // Right view's disparity [px], meaningful where right_valid.
  Plane<std::uint8_t> right_valid;
  Plane<std::uint8_t> left, right;  // Grey views.
  bool costs = false;               // The three cost planes below are set.
  Plane<std::int32_t> best_cost, curvature;
  Plane<float> margin;
  float min_disparity = 0.0f, num_disparities = 1.0f;  // [px]
  float block_area = 1.0f;                              // [px^2]
  int num_features = 0;  // The first num_features of the pass's features are handed out.
};

// One row's features: values[j] points at width floats (and some padding beyond).
using RowSink = std::function<void(int y, const float* const* values)>;

// Scratch memory one band needs at this width [bytes]; the caller allocates it (any alignment).
std::size_t ScratchBytes(int width);

// Computes rows [y0, y1) in order and hands each to `sink`. `scratch` holds ScratchBytes(width).
void RunBaseline(const Inputs& in, int y0, int y1, const RowSink& sink, void* scratch);
#if defined(STEREOLOOP_HAVE_AVX2_KERNELS)
void RunAvx2(const Inputs& in, int y0, int y1, const RowSink& sink, void* scratch);
#endif

}  // namespace stereoloop::confidence_pass
