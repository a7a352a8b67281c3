// The closed-loop flags `tune` and `track` share, bound straight onto a LoopSpec (libcore's
// loop.h builds the loop from it), and the loop's set-up as JSON for result files.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "json_output.h"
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

// The loop's set-up for result files, one flat object: controller, controller_options,
// actuators [{name, lo, hi, step}], objective (canonical expression), constraints, penalty_weight,
// objective_source, objective_note and start_voxel_count (default objective only), and
// recorded_metrics (what each evaluation measures).
Json LoopJson(const Loop& loop, const ParameterSpec& spec);

// A CSV cell for a metric value: the number, or empty when undefined or not finite.
std::string MetricCell(const MetricValue& value);

}  // namespace stereoloop::cli
