// The closed loop as data (LoopSpec), and the one place it is built: `stereoloop tune`, `track`
// and `compare`, the Python module's tune() and AdaptiveMatcher all go through PrepareLoop and
// BuildLoop, so that the same request gives the same loop whichever face asked for it.
//
// Checking happens in three steps, each before any work of the next: LoopSpec::IsValid (syntax;
// no registry, no file), PrepareLoop (names: preset, controller and its options, the objective's
// metrics) and BuildLoop (against the matcher and the pair: actuators, ground truth, the fixed
// parameters, the controller's IsValid on the plant).
//
// Precedence, part by part: what the spec gives > the preset (LoopSpec::preset, or for offline
// tuning with no loop part chosen the matcher's recommended preset) > the built-in defaults
// (objective.h: kDefaultController on kDefaultActuator, minimising kDefaultObjectiveMetric subject
// to DefaultVoxelConstraint of the start point, measured once before the loop runs).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stereoloop/config.h"
#include "stereoloop/controller.h"
#include "stereoloop/horopter.h"
#include "stereoloop/matcher.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/objective.h"
#include "stereoloop/parameter.h"
#include "stereoloop/plant.h"
#include "stereoloop/preset.h"
#include "stereoloop/stereo_pair.h"

namespace stereoloop {

enum class LoopMode {
  kOffline,  // Controller::Minimize within a budget (tune, compare).
  kOnline,   // Controller::Start/Step, one evaluation per frame (track, AdaptiveMatcher).
};

// What a caller asks of the loop. Every loop part may be left empty for the preset's or the
// built-in default.
struct LoopSpec {
  std::string matcher;  // Registered matcher name.
  // Parameter values over the matcher's defaults and the preset's fixed values (Preset::set);
  // partial or complete. Actuated parameters take their start value from here.
  ParameterSet parameters;
  std::string preset;                    // Registered preset; empty = none (see above).
  std::vector<std::string> actuators;    // "NAME" or "NAME=LO:HI".
  std::string objective;                 // A metric or a weighted sum; empty = preset/default.
  std::string objective_origin;          // Where `objective` came from, for reports.
  std::vector<std::string> constraints;  // "voxel-count>=20000", added to the preset's.
  std::optional<double> penalty_weight;  // > 0; absent = Objective::kDefaultPenaltyWeight.
  std::string controller;                // Registered controller; empty = preset/default.
  // "KEY=VALUE", over the preset's key by key (the preset's apply only to its own controller).
  std::vector<std::string> controller_options;
  PlantBudget budget;                // Offline only.
  std::uint64_t seed = 1;            // For every random choice of the controller.
  std::optional<Horopter> horopter;  // Segmentation band for the horopter metrics.

  // The form only (no registry): budget, actuator texts, controller options, constraints and
  // the objective's syntax. False with the violated rule in words.
  bool IsValid(std::string* error) const;
};

// The loop keys of a stereoloop config (config.h) as a spec: matcher, parameters, actuators,
// objective, constraints, penalty weight, controller and its options, budget, seed, horopter.
// InvalidArgument "key 'horopter': ..." for a horopter in metres without a camera.
LoopSpec LoopSpecFromConfig(const RunConfig& config);

// True when the spec chooses no part of the loop (no preset, objective, controller or actuator).
bool ChoosesNoLoop(const LoopSpec& spec);

// The preset in effect: spec.preset; else, with no loop part chosen, the matcher's recommended
// preset for the mode (offline: RecommendedPreset; online: RecommendedOnlinePreset; then
// spec->preset is set to it and `recommended`, if given, to true); else none (false). NotFound
// for an unknown preset name.
bool ResolvePreset(LoopSpec* spec, LoopMode mode, Preset* preset, bool* recommended = nullptr);

// The matcher's parameters for the loop: defaults < the preset's fixed values < spec.parameters.
// NotFound / InvalidArgument for an unknown parameter or a malformed preset value.
ParameterSet LoopParameters(const LoopSpec& spec, const ParameterSpec& matcher_spec);

// The loop with its names resolved, before any scene is loaded.
struct LoopRequest {
  std::string controller_name;
  std::unique_ptr<Controller> controller;  // Options already set.
  std::map<std::string, std::string> controller_options;
  std::vector<std::string> actuators;  // Texts for Actuator::Parse.
  // The explicit objective (constraints included); empty = the default one, which needs a
  // measurement on the scene (BuildLoop).
  std::optional<Objective> objective;
  std::vector<std::string> constraints;  // Every constraint text (preset's and spec's).
  std::string objective_source;          // "--objective", "preset NAME" or the origin; "" default.
  std::optional<double> penalty_weight;
};

// Applies the preset (ResolvePreset must have run; spec.preset names it) and the defaults,
// creates the controller (NotFound listing the known ones) and sets its options
// (InvalidArgument for an unknown key or bad value), parses the objective (NotFound for an
// unknown metric). Online, a controller without an online mode is an InvalidArgument naming
// those that have one.
LoopRequest PrepareLoop(const LoopSpec& spec, LoopMode mode);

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
  // The objective as given, its bounds relative to the start unresolved ("predicted-err-2<=start"):
  // what a loop that resolves them again on every frame starts from. Equal to `objective` when
  // it has none.
  Objective relative_objective;
  std::vector<std::string> extra_metrics;   // Ground-truth metrics recorded besides the cost.
  std::unique_ptr<MatcherPlant> plant;
};

// Builds the plant on `pair` (which must outlive it) with a clone of `matcher`, `parameters` as
// the fixed values and the request's actuators; records every applicable ground-truth metric
// when `ground_truth_metrics`; checks the fixed values and asks the controller's IsValid
// (InvalidArgument with its message); then, for the default objective only, measures the start
// point once (one matcher run outside the budget) to set the voxel-count constraint, and warns
// on stderr when there is no voxel to constrain.
Loop BuildLoop(LoopRequest request, const StereoPair& pair, const std::optional<Horopter>& horopter,
               const Matcher& matcher, const ParameterSet& parameters, const PlantBudget& budget,
               bool ground_truth_metrics);

// The whole way from a spec to a loop on one pair, as the Python module and tests use it:
// ResolvePreset, LoopParameters, PrepareLoop, BuildLoop with spec.budget and ground-truth
// metrics. `preset`, if given, receives the preset in effect (empty name for none).
Loop BuildLoop(LoopSpec spec, LoopMode mode, const StereoPair& pair, Preset* preset = nullptr);

// The ground-truth metrics applicable to the pair, in registry order; none without GT.
std::vector<std::string> GroundTruthMetrics(const StereoPair& pair,
                                            const std::optional<Horopter>& horopter);

// "p8-entropy, voxel-count>=1423": the expression and its constraints.
std::string DescribeObjective(const Objective& objective);

}  // namespace stereoloop
