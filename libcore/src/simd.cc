#include "stereoloop/simd.h"

#include <atomic>
#include <cstdlib>
#include <mutex>

#include <opencv2/core/utility.hpp>

#include "stereoloop/error.h"

namespace stereoloop {

namespace {

std::atomic<int> active{-1};  // -1: not chosen yet.

SimdLevel Cap(SimdLevel level) {
  return static_cast<int>(level) < static_cast<int>(SupportedSimdLevel()) ? level
                                                                          : SupportedSimdLevel();
}

SimdLevel FromEnvironment() {
  const char* value = std::getenv("STEREOLOOP_SIMD");
  if (value == nullptr || *value == '\0') return SupportedSimdLevel();
  const std::string v = value;
  if (v == "baseline") return SimdLevel::kBaseline;
  if (v == "avx2") return Cap(SimdLevel::kAvx2);
  throw InvalidArgument("STEREOLOOP_SIMD='" + v +
                        "' is not a SIMD level: use baseline or avx2 (or unset it for the best "
                        "this CPU supports)");
}

}  // namespace

const char* SimdLevelName(SimdLevel level) {
  switch (level) {
    case SimdLevel::kBaseline:
      return "baseline";
    case SimdLevel::kAvx2:
      return "avx2";
  }
  return "unknown";
}

SimdLevel SupportedSimdLevel() {
#if defined(STEREOLOOP_HAVE_AVX2_KERNELS)
  static const bool avx2 = cv::checkHardwareSupport(CV_CPU_AVX2);
  return avx2 ? SimdLevel::kAvx2 : SimdLevel::kBaseline;
#else
  return SimdLevel::kBaseline;
#endif
}

SimdLevel ActiveSimdLevel() {
  int level = active.load(std::memory_order_acquire);
  if (level < 0) {
    static std::once_flag once;
    std::call_once(once, [] {
      int expected = -1;
      active.compare_exchange_strong(expected, static_cast<int>(FromEnvironment()));
    });
    level = active.load(std::memory_order_acquire);
  }
  return static_cast<SimdLevel>(level);
}

SimdLevel SetSimdLevel(SimdLevel level) {
  const SimdLevel capped = Cap(level);
  active.store(static_cast<int>(capped), std::memory_order_release);
  return capped;
}

}  // namespace stereoloop
