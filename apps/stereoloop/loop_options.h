// The closed-loop flags `tune` and `track` share, and building a MatcherPlant and a controller
// from them.
//
// Checking happens in three steps, each before any work of the next: LoopOptions::IsValid (flag
// syntax, no registry or file), PrepareLoop (names: preset, controller and its options, the
// objective's metrics) and BuildLoop (against the matcher and the scene: actuators, ground truth,
// the controller's IsValid on the plant).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "json_output.h"
#include "matcher_options.h"
#include "presets.h"
#include "scene_options.h"
#include "stereoloop/config.h"
#include "stereoloop/controller.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/objective.h"

namespace stereoloop::cli {

// Defaults when neither a flag nor a preset says otherwise: libcore's built-in loop (objective.h:
// kDefaultController, kDefaultActuator, kDefaultObjectiveMetric with DefaultVoxelConstraint);
// tune measures the voxel count once at the start point before the loop runs.

struct LoopOptions {
  enum class Mode {
    kTune,   // Offline: Minimize within a budget.
    kTrack,  // Online: Start/Step, one evaluation per frame.
  };

  // --preset NAME: fills in what the other loop flags leave out (see presets.h).
  std::string preset;
  // --actuator NAME[=LO:HI], repeatable: the matcher parameters the controller moves, inside
  // LO..HI (default: the parameter's domain). None: the preset's, else uniquenessRatio.
  std::vector<std::string> actuators;
  // --objective EXPR: a metric or a weighted sum ("0.7*p8-entropy+0.3*gt-bad-2"); empty = the
  // preset's, else the default GT-free objective above.
  std::string objective;
  // --constraint EXPR, repeatable: "voxel-count>=20000"; added to the objective's.
  std::vector<std::string> constraints;
  // --controller NAME: a registered controller; empty = the preset's, else kDefaultController.
  std::string controller;
  // --option KEY=VALUE, repeatable: controller options (over the preset's, key by key).
  std::vector<std::string> options;
  // tune only. --budget N: matcher runs allowed, >= 1 (memo hits are free).
  int budget = 200;
  // tune only. --time-limit S: wall-time budget [s], >= 0; 0 = none.
  double time_limit = 0.0;
  // tune only. --seed N: for every random choice of the controller.
  std::uint64_t seed = 1;
  // tune only. --threads N: workers for batch evaluations, >= 0; 0 = all cores.
  int threads = 0;
  // From a --config file only (no flag): the objective's penalty weight (> 0), and where the
  // objective came from ("--config FILE") for reports.
  std::optional<double> penalty_weight;
  std::string objective_origin;

  void AddFlags(CLI::App* app, Mode mode);
  // Flag syntax only (no registry, no file): budget, time limit, threads, the form of
  // actuators, options, objective and constraints.
  bool IsValid(std::string* error) const;
};

// The loop keys of a stereoloop config under the flags (`app` tells which were given): actuators,
// objective, constraints, controller, budget, time limit, threads and seed fill in the flags
// not given; the file's controller_options apply when its controller is the one in effect, with
// --option keys over them one by one. The matcher must be registered (for the actuator boxes).
void ApplyRunConfigToLoop(const RunConfig& config, const std::string& file, const CLI::App& app,
                          LoopOptions* options);

// The loop as asked for, resolved before any scene is loaded.
struct LoopRequest {
  std::string controller_name;
  std::unique_ptr<Controller> controller;  // Options already set.
  std::map<std::string, std::string> controller_options;
  std::vector<std::string> actuators;  // Texts for Actuator::Parse.
  // The explicit objective (constraints included); empty = the default one, which needs a
  // measurement on the scene (BuildLoop).
  std::optional<Objective> objective;
  std::vector<std::string> constraints;  // Extra --constraint texts.
  std::string objective_source;          // "--objective" or "preset NAME"; empty for the default.
  std::optional<double> penalty_weight;  // From a config; absent = the objective's default.
};

// tune's recommendation: when none of --preset, --objective, --controller and --actuator is
// given (by flags or a --config), sets options->preset to the recommended preset for `matcher`
// (presets.h) and returns it; else, or when there is none for the matcher, returns null.
const Preset* UseRecommendedPreset(const std::string& matcher, LoopOptions* options);

// The fixed parameters of the preset in effect (Preset::set) into matcher->preset_set, where
// ConfigureMatcher applies them under --config and --set; nothing without a preset. NotFound for
// an unknown preset name.
void ApplyPresetParameters(const LoopOptions& options, MatcherOptions* matcher);

// Applies the preset and defaults, creates the controller (NotFound listing the known ones) and
// sets its options (InvalidArgument for an unknown key or bad value), parses the objective
// (NotFound for an unknown metric). In kTrack mode, a controller without an online mode is an
// InvalidArgument.
LoopRequest PrepareLoop(const LoopOptions& options, LoopOptions::Mode mode);

struct Loop {
  std::string controller_name;
  std::unique_ptr<Controller> controller;
  std::map<std::string, std::string> controller_options;
  std::vector<Actuator> actuators;
  Objective objective;
  std::string objective_source;  // "--objective", "preset NAME" or "default".
  // For the default objective: how its constraint was set, in words (for reports and JSON).
  std::string objective_note;
  std::optional<double> start_voxel_count;  // Measured for the default objective.
  std::vector<std::string> extra_metrics;   // Ground-truth metrics recorded besides the cost.
  std::unique_ptr<MatcherPlant> plant;
};

// Builds the plant on `scene.pair` (which must outlive it) with a clone of `matcher`, its
// parameters as the fixed values and the request's actuators; records every applicable
// ground-truth metric when `ground_truth_metrics`; asks the controller's IsValid (InvalidArgument
// with its message); then, for the default objective only, measures the start point once (one
// matcher run outside the budget) to set the voxel-count constraint.
Loop BuildLoop(LoopRequest request, const Scene& scene, const ConfiguredMatcher& matcher,
               const PlantBudget& budget, bool ground_truth_metrics);

// The ground-truth metrics applicable to the scene, in registry order.
std::vector<std::string> GroundTruthMetrics(const Scene& scene);

// The loop's set-up for result files, one flat object: controller, controller_options,
// actuators [{name, lo, hi, step}], objective (canonical expression), constraints, penalty_weight,
// objective_source, objective_note and start_voxel_count (default objective only), and
// recorded_metrics (what each evaluation measures).
Json LoopJson(const Loop& loop, const ParameterSpec& spec);

// "p8-entropy, voxel-count>=1423": the expression and its constraints.
std::string DescribeObjective(const Objective& objective);

// A CSV cell for a metric value: the number, or empty when undefined or not finite.
std::string MetricCell(const MetricValue& value);

}  // namespace stereoloop::cli
