// stereoloop tune: a controller minimises the objective over the actuators on one scene; writes
// the result, the trace, a convergence plot, the exports and the match outputs at the best. The
// run is the engine's (stereoloop/experiments/tune_run.h); this binds the flags onto it.
#include <iostream>

#include "cli_common.h"
#include "commands.h"
#include "loop_options.h"
#include "run_flags.h"
#include "stereoloop/experiments/parameter_config.h"
#include "stereoloop/experiments/tune_run.h"

namespace stereoloop::cli {

namespace {

// A stereoloop config (e.g. an earlier run's best_config.yaml) fills in the flags not given:
// flags > config file > --preset (or the matcher's recommended one) > built-in defaults.
void ApplyConfigFile(const CLI::App& app, TuneOptions* options) {
  if (options->matcher.config.empty()) return;
  const ParameterConfig config =
      ReadParameterConfig(options->matcher.config, options->matcher.matcher);
  options->loop.matcher =
      options->matcher.matcher.empty() ? config.matcher : options->matcher.matcher;
  if (!config.run) return;
  ApplyRunConfigToScene(*config.run, app, &options->scene);
  RunConfig run = *config.run;
  if (!options->matcher.matcher.empty()) run.matcher = options->matcher.matcher;
  ApplyRunConfigToLoop(run, options->matcher.config, app, &options->loop);
}

}  // namespace

int RunTune(int argc, char** argv) {
  TuneOptions options;
  std::string out;
  bool no_plot = false;
  CLI::App app{
      "Tune matcher parameters in closed loop: the controller moves the --actuator "
      "parameters to minimise the objective on one scene. Writes into --out: "
      "result.json, trace.csv, convergence.png, best_config.yaml (the whole run at the best "
      "parameters; read it back with --config), best_opencv.yaml, best_ros2.yaml and the "
      "files of 'stereoloop match' at the best parameters. Every measurement is appended to "
      "tune.journal.jsonl as it finishes: a rerun of the same command after a kill replays "
      "those and measures only the rest.",
      "stereoloop tune"};
  AddSceneFlags(&app, &options.scene);
  AddMatcherFlags(&app, &options.matcher);
  AddLoopFlags(&app, &options.loop, LoopMode::kOffline);
  app.add_option("--out", out, "Output folder (created)");
  app.add_flag("--no-plot", no_plot, "Do not draw convergence.png");
  app.add_flag("--fresh", options.fresh,
               "Start over: ignore the tune.journal.jsonl an earlier run left in --out");
  std::string warm_start;
  app.add_option("--warm-start", warm_start,
                 "Start from an earlier run: its trace.csv (the lowest-cost points), result.json "
                 "or best_config.yaml (its best point), or a .json list of points "
                 "[{\"NAME\": value, ...}]; of the same matcher and actuators. The points are "
                 "measured first, with the start, within the budget");
  app.add_option("--warm-start-points", options.warm_start_points,
                 "Points a --warm-start keeps (a trace's lowest-cost ones); 0 = 2n + 1 for n "
                 "actuators")
      ->default_val(0);
  ParseArguments(app, argc, argv);
  ApplyConfigFile(app, &options);
  options.out = out;
  options.warm_start = warm_start;
  options.plot = !no_plot;
  std::string error;
  RequireValid(options.IsValid(&error), error);
  RequireValid(!out.empty(), "--out DIR is required (the folder the results go to)");
  experiments::RunTune(std::move(options), &std::cout);
  return kExitOk;
}

}  // namespace stereoloop::cli
