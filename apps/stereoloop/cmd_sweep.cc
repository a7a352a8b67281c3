// stereoloop sweep: metrics over a grid of parameter values; the engine is RunAndWriteSweep
// (stereoloop/experiments/sweep_run.h), this command binds its flags and prints its summary.
#include <cstdio>
#include <iostream>
#include <string>

#include "cli_common.h"
#include "commands.h"
#include "run_flags.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/experiments/progress.h"
#include "stereoloop/experiments/sweep_run.h"
#include "stereoloop/metric_selection.h"

namespace stereoloop::cli {

namespace {

void AddSweepFlags(CLI::App* app, SweepOptions* options) {
  AddSceneFlags(app, &options->scene);
  AddMatcherFlags(app, &options->matcher);
  app->add_option("--actuator", options->actuators,
                  "Parameter to sweep NAME=LO:HI[:STEP], repeatable (STEP default: the "
                  "parameter's lattice step)")
      ->allow_extra_args(false);
  app->add_option("--metric", options->metrics,
                  "Metric to record, repeatable (default: every applicable metric)")
      ->allow_extra_args(false);
  app->add_option("--out", options->out, "Output folder (created)");
  app->add_option("--threads", options->threads, "Worker threads (default 0: all cores)");
  app->add_flag("--no-plot", options->no_plot, "Do not draw sweep.png");
  app->add_flag("--fresh", options->fresh,
                "Start over: ignore the sweep.journal.jsonl an earlier run left in --out");
}

void PrintPlan(const SweepPlan& plan) {
  std::cout << "scene:    " << plan.scene << " (" << plan.image_size.width << "x"
            << plan.image_size.height << ")\nhoropter: " << plan.horopter
            << "\nmatcher:  " << plan.matcher << " " << plan.fixed_parameters << "\ngrid:     ";
  for (const SweepPlan::Axis& axis : plan.axes) {
    std::cout << axis.name << " (" << axis.values << " values) ";
  }
  std::cout << "= " << plan.points << " points on " << plan.threads << " thread(s)\n" << std::flush;
}

void PrintResume(const SweepResume& resume, long points) {
  if (!resume.note.empty()) std::cerr << "note: " << resume.note << "\n";
  if (resume.resumed > 0) {
    std::cout << "resumed:  " << resume.resumed << " of " << points << " points from "
              << resume.journal.string() << "; evaluating the other " << resume.to_evaluate << "\n"
              << std::flush;
  }
}

void PrintBest(const SweepBest& best) {
  if (!best.found) {
    std::cout << "  " << best.metric << ": no point has a value\n";
    return;
  }
  std::cout << "  " << best.metric << " = " << FormatShort(best.value) << " " << best.unit << " ("
            << DirectionName(best.direction) << ") at " << best.parameters << "\n";
}

void PrintSummary(const SweepSummary& summary) {
  std::cout << "done:     " << summary.points << " points"
            << (summary.resumed > 0
                    ? " (" + std::to_string(summary.evaluated) + " evaluated by this run)"
                    : std::string())
            << " in " << FormatDuration(summary.seconds) << " (" << summary.failed
            << " failed)\nbest:\n";
  for (const SweepBest& best : summary.best) PrintBest(best);
  for (const std::string& warning : summary.warnings) {
    std::cerr << "warning: " << warning << "\n";
  }
  std::cout << "wrote:    " << summary.out.string() << "/{" << Join(summary.written, ",") << "}\n";
}

}  // namespace

int RunSweep(int argc, char** argv) {
  SweepOptions options;
  CLI::App app{
      "Evaluate metrics over the grid of all --actuator values (cartesian product), in "
      "parallel. Writes into --out: sweep.csv (one row per point, in grid order), "
      "sweep.json (inputs and the best point per metric) and sweep.png (each metric "
      "against the first actuator; needs python3 with matplotlib). Each finished point is "
      "appended to sweep.journal.jsonl: a rerun of the same command after a kill "
      "evaluates only the points missing there.",
      "stereoloop sweep"};
  AddSweepFlags(&app, &options);
  ParseArguments(app, argc, argv);
  RequireValid(options);

  SweepCallbacks callbacks;
  long points = 0;
  callbacks.on_plan = [&](const SweepPlan& plan) {
    points = plan.points;
    PrintPlan(plan);
  };
  callbacks.on_resume = [&](const SweepResume& resume) { PrintResume(resume, points); };
  PrintSummary(RunAndWriteSweep(options, callbacks));
  return kExitOk;
}

}  // namespace stereoloop::cli
