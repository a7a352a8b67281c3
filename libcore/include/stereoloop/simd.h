// Which instruction set stereoloop's own SIMD kernels use (the confidence feature pass and
// fast-bm's search loops; see
// docs/performance.md). By default the best the CPU and the build offer; the environment
// variable STEREOLOOP_SIMD=baseline (or avx2) caps it, and SetSimdLevel() sets it for tests and
// benchmarks. Every level gives the same results bit for bit.
#pragma once

#include <string>

namespace stereoloop {

enum class SimdLevel {
  kBaseline,  // OpenCV's 128-bit universal intrinsics (SSE2 on x86-64, NEON on ARM).
  kAvx2,      // 256-bit AVX2 kernels (x86-64 builds, CPUs with AVX2).
};

const char* SimdLevelName(SimdLevel level);

// The best level this build and this CPU support.
SimdLevel SupportedSimdLevel();

// The level in use: the last SetSimdLevel(), else SupportedSimdLevel() capped by
// $STEREOLOOP_SIMD (read on first use; an unknown value is an InvalidArgument naming it).
SimdLevel ActiveSimdLevel();

// Sets the level in use, capped at SupportedSimdLevel(); returns the level now in effect.
// Thread-safe, but kernels already running keep theirs.
SimdLevel SetSimdLevel(SimdLevel level);

}  // namespace stereoloop
