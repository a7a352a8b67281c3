// stereoloop compare: runs an experiment file's whole matrix (tuning jobs, baselines and GT
// oracles) in parallel, resumably and optionally as one shard of several; or merges the output
// folders of shards. Writes results.jsonl, summary.md, summary.csv and plots.
#include <iostream>

#include "cli_common.h"
#include "commands.h"
#include "stereoloop/experiments/compare_run.h"

namespace stereoloop::cli {

int RunCompare(int argc, char** argv) {
  CompareOptions options;
  CLI::App app{
      "Run an experiment: every scene x matcher x actuator set x objective x controller x seed "
      "of EXPERIMENT (YAML; docs/experiments.md), with the defaults (OpenCV, ROS "
      "stereo_image_proc) and a GT oracle per scene as baselines. Writes into --out: jobs/ (one "
      "record per job; a rerun keeps finished ones), results.jsonl, summary.md, summary.csv and "
      "plots. With --merge, combines the folders of --shard runs instead.",
      "stereoloop compare"};
  app.add_option("experiment", options.experiment, "Experiment file (YAML)");
  app.add_option("--out", options.out, "Output folder (created; a rerun resumes)");
  app.add_option("--jobs", options.jobs, "Jobs at a time (default 0: one per hardware thread)");
  app.add_option("--shard", options.shard, "Run the slice I/N of the job matrix (0 <= I < N)");
  app.add_option("--merge", options.merge, "Shard output folders to combine into --out")
      ->allow_extra_args(true);
  app.add_flag("--no-plot", options.no_plot, "Do not draw the PNG plots");
  app.add_flag("--quiet", options.quiet, "No progress and no summary on stdout");
  app.add_flag("--dry-run", options.dry_run,
               "Check the file and load the scenes; list the jobs, run nothing");
  ParseArguments(app, argc, argv);
  std::string error;
  RequireValid(options.IsValid(&error), error);
  const CompareResult result = experiments::RunCompare(options, &std::cout);
  return result.ok ? kExitOk : kExitRuntimeError;
}

}  // namespace stereoloop::cli
