// stereoloop train-confidence SPEC: trains, calibrates and validates a learned confidence model
// (stereoloop/experiments/confidence_train.h) from a JSON spec of scenes with ground truth.
// experiments/confidence/train runs it for every shipped model.
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "cli_common.h"
#include "commands.h"
#include "stereoloop/experiments/confidence_train.h"

namespace stereoloop::cli {

int RunTrainConfidence(int argc, char** argv) {
  std::string spec, out, report, data;
  long seed = -1;
  CLI::App app{
      "Train a per-pixel confidence model P(|d - gt| <= 2 px | features): maps from across the "
      "spec's parameter box on its fit scenes, boosted stumps, an isotonic calibration on its "
      "calibration scenes, AUC and calibration error on its test scenes.",
      "stereoloop train-confidence"};
  app.add_option("spec", spec, "JSON spec: family, matcher, box, scenes (fit, calibration, test)")
      ->required();
  app.add_option("--out", out, "Model file to write (YAML)")->required();
  app.add_option("--report", report, "Validation report to write (JSON)");
  app.add_option("--data", data,
                 "Folder the spec's scene paths are relative to (default: $STEREOLOOP_DATA)");
  app.add_option("--seed", seed, "Overrides the spec's seed (>= 0)");
  ParseArguments(app, argc, argv);
  if (data.empty()) {
    const char* env = std::getenv("STEREOLOOP_DATA");
    RequireValid(env != nullptr && *env != '\0',
                 "the spec's scenes need a data folder: give --data DIR or set STEREOLOOP_DATA");
    data = env;
  }
  experiments::ConfidenceTrainOptions options = experiments::ReadConfidenceSpec(spec, data);
  if (seed >= 0) options.seed = seed;
  options.out = out;
  options.report = report;
  if (options.command.empty()) {  // The spec may name the command that wrote it.
    std::ostringstream command;
    command << "stereoloop train-confidence " << spec << " --out " << out;
    if (seed >= 0) command << " --seed " << seed;
    options.command = command.str();
  }
  std::string error;
  RequireValid(options.IsValid(&error), error);
  experiments::TrainConfidence(options, &std::cout);
  return kExitOk;
}

}  // namespace stereoloop::cli
