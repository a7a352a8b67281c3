// stereoloop match: one matcher on one scene; writes the disparity, a point cloud and metrics.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli_common.h"
#include "commands.h"
#include "run_flags.h"
#include "stereoloop/experiments/match_output.h"
#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/experiments/parameter_config.h"
#include "stereoloop/experiments/run_setup.h"
#include "stereoloop/experiments/scene_options.h"
#include "stereoloop/metric_selection.h"

namespace fs = std::filesystem;

namespace stereoloop::cli {

namespace {

struct MatchOptions {
  SceneOptions scene;
  MatcherOptions matcher;
  // --metric NAME, repeatable: the metrics to report; empty = every applicable metric.
  std::vector<std::string> metrics;
  // --out DIR: output folder, created if missing; nothing is written outside it.
  std::string out;

  bool IsValid(std::string* error) const {
    if (!scene.IsValid(error) || !matcher.IsValid(error)) return false;
    if (out.empty()) {
      if (error) *error = "--out DIR is required (the folder the results go to)";
      return false;
    }
    return true;
  }
};

}  // namespace

int RunMatch(int argc, char** argv) {
  MatchOptions options;
  CLI::App app{
      "Run one matcher on one scene. Writes into --out: disparity.pfm (float px, +inf = "
      "none), disparity.png (16-bit, 256*d, 0 = none), disparity_color.png, "
      "segmentation.png (the horopter segmentation), cloud.ply (with a camera) and "
      "metrics.json.",
      "stereoloop match"};
  AddSceneFlags(&app, &options.scene);
  AddMatcherFlags(&app, &options.matcher);
  app.add_option("--metric", options.metrics,
                 "Metric to report, repeatable (default: every applicable metric)")
      ->allow_extra_args(false);
  app.add_option("--out", options.out, "Output folder (created)");
  ParseArguments(app, argc, argv);
  if (!options.matcher.config.empty()) {
    // A stereoloop config also names the scene and the horopter; flags given win.
    const ParameterConfig config =
        ReadParameterConfig(options.matcher.config, options.matcher.matcher);
    if (config.run) ApplyRunConfigToScene(*config.run, app, &options.scene);
  }
  RequireValid(options);

  const fs::path out_dir(options.out);
  const RunSetup setup = SetUpRun(out_dir, "match", options.scene, options.matcher);
  const Scene& scene = setup.scene;
  const StereoPair& pair = scene.pair;
  const ConfiguredMatcher& configured = setup.configured;
  const ParameterSpec& spec = setup.spec();
  spec.CheckValid(configured.parameters, pair.size());
  WarnIfSearchRangeTooSmall(pair, spec, configured.parameters);

  const std::vector<SelectedMetric> metrics =
      SelectMetrics(options.metrics, pair, scene.roi, scene.horopter, configured.matcher.get());

  const MatchOutput output = RunAndWriteMatch(scene, *configured.matcher, configured.name,
                                              configured.parameters, metrics, out_dir);

  std::cout << "scene:    " << pair.name << " (" << pair.size().width << "x" << pair.size().height
            << (pair.ground_truth ? ", ground truth" : "") << (pair.camera ? ", camera" : "")
            << ")\n"
            << "roi:      " << scene.roi.x << "," << scene.roi.y << "," << scene.roi.width << ","
            << scene.roi.height << "\n"
            << "horopter: " << scene.DescribeHoropter() << "\n"
            << "matcher:  " << configured.name << " "
            << FormatParameters(spec, configured.parameters) << "\n";
  char line[160];
  std::snprintf(line, sizeof line, "time:     %.3f s (valid pixels in roi: %d of %d)\n",
                output.seconds, output.valid_pixels, scene.roi.area());
  std::cout << line << "metrics:\n";
  PrintMetricLines(std::cout, output);
  if (output.cloud_points >= 0) {
    std::cout << "cloud:    " << output.cloud_points << " points\n";
  }
  if (!output.confidence_model.empty()) {
    std::cout << "confidence: " << output.confidence_model << " (" << output.confidence_note
              << ")\n";
  }
  std::cout << "wrote:    " << out_dir.string() << "/{" << Join(output.written, ",") << "}\n";
  return kExitOk;
}

}  // namespace stereoloop::cli
