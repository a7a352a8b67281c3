// The confidence feature pass for AVX2 (confidence_pass.h). Only the code between the target
// pragmas is compiled for AVX2: every header is included before them, so no inline function
// another translation unit shares (the standard library's, OpenCV's) is ever emitted here with
// AVX2 instructions. Called only where the CPU has AVX2 (stereoloop/simd.h).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <immintrin.h>

#include "confidence_pass.h"

#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2"))), apply_to = function)
#elif defined(__GNUC__)
#pragma GCC push_options
#pragma GCC target("avx2")
#endif

namespace stereoloop::confidence_pass {
namespace avx2 {

#include "simd_avx2.h"
#include "confidence_pass_kernel.h"

}  // namespace avx2

void RunAvx2(const Inputs& in, int y0, int y1, const RowSink& sink, void* scratch) {
  avx2::BandPass pass(in, scratch);
  pass.Run(y0, y1, sink);
}

}  // namespace stereoloop::confidence_pass

#if defined(__clang__)
#pragma clang attribute pop
#elif defined(__GNUC__)
#pragma GCC pop_options
#endif
