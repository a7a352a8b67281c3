// The confidence feature pass for the baseline instruction set (confidence_pass.h).
#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/core/hal/intrin.hpp>

#include "confidence_pass.h"

namespace stereoloop::confidence_pass {
namespace baseline {

#include "simd_128.h"
#include "confidence_pass_kernel.h"

}  // namespace baseline

std::size_t ScratchBytes(int width) { return baseline::Scratch(width); }

void RunBaseline(const Inputs& in, int y0, int y1, const RowSink& sink, void* scratch) {
  baseline::BandPass pass(in, scratch);
  pass.Run(y0, y1, sink);
}

}  // namespace stereoloop::confidence_pass
