// Per-frame time of AdaptiveMatcher against the plain matcher on the same frames (Google
// Benchmark). Built by examples/embed when Google Benchmark is found:
//
//   build-embed-example/adaptive_matcher_bench --benchmark_min_time=2
//
// Frames: the synthetic scene at 640x480 under a slow exposure ramp (16 frames, cycled).
// Matcher: opencv-bm, numDisparities 64, blockSize 15. Adaptive mode: es on uniquenessRatio with
// the default objective (p8 entropy of the horopter segmentation, voxel-count constraint), one
// controller step per frame. The overhead is BM_Adaptive / BM_PlainMatcher - 1.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include <stereoloop/sequence.h>  // PhotometricSchedule, ApplySchedule: the synthetic frames
#include <stereoloop/stereoloop.h>

namespace {

struct Frames {
  std::vector<stereoloop::StereoPair> pairs;
  Frames() {
    stereoloop::LoadDefaultPluginModules();
    const stereoloop::StereoPair base = stereoloop::LoadScene("synthetic:width=640,height=480");
    const auto schedule = stereoloop::PhotometricSchedule::Parse("frames=16,exposure=1:0.8");
    for (int t = 0; t < schedule.frames; ++t) {
      pairs.push_back(stereoloop::ApplySchedule(base, schedule, t));
    }
  }
};

const Frames& TheFrames() {
  static const Frames frames;
  return frames;
}

stereoloop::RunConfig Config(stereoloop::AdaptiveConfig::Mode mode) {
  stereoloop::RunConfig c;
  c.matcher = "opencv-bm";
  c.parameters = {{"numDisparities", 64}, {"blockSize", 15}, {"uniquenessRatio", 10}};
  c.actuators = {{"uniquenessRatio", 0.0, 60.0}};
  c.horopter_px = std::make_pair(16.0, 56.0);
  c.adaptive.mode = mode;
  return c;
}

void BM_PlainMatcher(benchmark::State& state) {
  const Frames& frames = TheFrames();
  auto matcher = stereoloop::MatcherRegistry::Instance().Create("opencv-bm");
  const stereoloop::ParameterSet params =
      matcher->Spec().Complete(Config(stereoloop::AdaptiveConfig::Mode::kFixed).parameters);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& pair = frames.pairs[i++ % frames.pairs.size()];
    benchmark::DoNotOptimize(matcher->Compute(pair, params));
  }
}

void RunAdaptive(benchmark::State& state, stereoloop::AdaptiveConfig::Mode mode) {
  const Frames& frames = TheFrames();
  stereoloop::AdaptiveMatcher matcher(Config(mode));
  std::size_t i = 0;
  double matcher_ms = 0.0, adaptation_ms = 0.0;
  for (auto _ : state) {
    const auto& pair = frames.pairs[i++ % frames.pairs.size()];
    const stereoloop::AdaptiveFrame& f = matcher.Compute(pair.left, pair.right);
    matcher_ms += f.matcher_ms;
    adaptation_ms += f.adaptation_ms;
  }
  const stereoloop::AdaptiveStats stats = matcher.Stats();
  state.counters["adapted_fraction"] =
      stats.frames > 0 ? static_cast<double>(stats.adapted) / stats.frames : 0.0;
  // Within one run, so that load on the machine affects both alike: the frames' own matcher time
  // and adaptation time (metrics, objective, controller step), and their ratio.
  const double n = std::max<double>(1.0, static_cast<double>(i));
  state.counters["matcher_ms"] = matcher_ms / n;
  state.counters["adaptation_ms"] = adaptation_ms / n;
  state.counters["overhead_pct"] = matcher_ms > 0.0 ? 100.0 * adaptation_ms / matcher_ms : 0.0;
}

void BM_AdaptiveFixed(benchmark::State& state) {
  RunAdaptive(state, stereoloop::AdaptiveConfig::Mode::kFixed);
}
void BM_Adaptive(benchmark::State& state) {
  RunAdaptive(state, stereoloop::AdaptiveConfig::Mode::kAdaptive);
}

BENCHMARK(BM_PlainMatcher)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AdaptiveFixed)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Adaptive)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
