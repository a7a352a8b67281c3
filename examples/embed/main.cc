// The adaptive matcher in a robot loop, from an outside project that links only stereoloop::core
// (see CMakeLists.txt). Frames come from the synthetic scene under a falling exposure; a real
// node would take them from its rectified camera topics.
//
//   embed_example [CONFIG.yaml]   (default: opencv-bm, es on uniquenessRatio, p8-entropy)
#include <cmath>
#include <cstdio>
#include <exception>

#include <stereoloop/sequence.h>  // PhotometricSchedule, ApplySchedule: the synthetic frames
#include <stereoloop/stereoloop.h>

int main(int argc, char** argv) {
  try {
    // The built-in plugins come from the plugin folder next to the installed library.
    stereoloop::LoadDefaultPluginModules();
    stereoloop::RunConfig config;
    if (argc > 1) {
      config = stereoloop::ReadConfig(argv[1]);
    } else {
      config.matcher = "opencv-bm";
      config.parameters = {{"numDisparities", 48}, {"blockSize", 11}, {"uniquenessRatio", 5}};
      config.actuators = {{"uniquenessRatio", 0.0, 60.0}};
      config.horopter_px = std::make_pair(10.0, 40.0);
      config.adaptive.mode = stereoloop::AdaptiveConfig::Mode::kAdaptive;
      config.adaptive.frame_budget_ms = 200.0;
    }
    stereoloop::AdaptiveMatcher matcher(config);

    const stereoloop::StereoPair base = stereoloop::LoadScene("synthetic:width=320,height=240");
    const auto schedule = stereoloop::PhotometricSchedule::Parse("frames=8,exposure=1:0.6,noise=1");
    int bad = 0;
    for (int t = 0; t < schedule.frames; ++t) {
      const stereoloop::StereoPair frame = stereoloop::ApplySchedule(base, schedule, t);
      const stereoloop::AdaptiveFrame& f = matcher.Compute(frame.left, frame.right);
      const int valid = f.disparity.ValidCount();
      std::printf("frame %d: uniquenessRatio=%g valid=%d cost=%.4f %s(%.1f ms)\n", f.frame,
                  f.parameters.at("uniquenessRatio"), valid, f.cost,
                  f.adapted ? "adapted " : "", f.total_ms);
      if (valid == 0 || f.disparity.value.type() != CV_32FC1) ++bad;
    }
    const stereoloop::AdaptiveStats stats = matcher.Stats();
    std::printf("%d frames, %d adapted, %d skipped, %.1f ms per frame\n", stats.frames,
                stats.adapted, stats.skipped, stats.mean_total_ms);
    return bad == 0 && stats.frames == schedule.frames ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
