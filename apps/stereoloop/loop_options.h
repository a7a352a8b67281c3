// The closed-loop flags `tune` and `track` share, bound straight onto a LoopSpec (libcore's
// loop.h builds the loop from it), and the loop's set-up as JSON for result files.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "stereoloop/config.h"
#include "stereoloop/loop.h"

namespace stereoloop::cli {

// --preset, --actuator, --objective, --constraint, --controller, --option; offline also --budget,
// --time-limit, --seed and --threads.
void AddLoopFlags(CLI::App* app, LoopSpec* spec, LoopMode mode);

// The loop keys of a stereoloop config under the flags (`app` tells which were given): actuators,
// objective, constraints, controller, budget, time limit, threads and seed fill in the flags
// not given; the file's controller_options apply when its controller is the one in effect, with
// --option keys over them one by one. The matcher must be registered (for the actuator boxes).
void ApplyRunConfigToLoop(const RunConfig& config, const std::string& file, const CLI::App& app,
                          LoopSpec* spec);

}  // namespace stereoloop::cli
