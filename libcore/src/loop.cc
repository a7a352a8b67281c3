#include "stereoloop/loop.h"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "stereoloop/error.h"
#include "stereoloop/metric_selection.h"
#include "stereoloop/registry.h"
#include "stereoloop/text.h"

namespace stereoloop {

namespace {

// "NAME" or "NAME=LO:HI": the form only; names and values are checked against the matcher's
// spec by BuildLoop.
std::string ActuatorSyntaxError(const std::string& text) {
  const auto eq = text.find('=');
  const std::string name = text.substr(0, eq);
  const std::string fix = "expected NAME or NAME=LO:HI, e.g. uniquenessRatio=0:60";
  if (name.empty()) return "--actuator '" + text + "': " + fix;
  if (eq == std::string::npos) return "";
  const std::string box = text.substr(eq + 1);
  const auto colon = box.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == box.size() ||
      box.find(':', colon + 1) != std::string::npos) {
    return "--actuator '" + text + "': " + fix;
  }
  return "";
}

std::map<std::string, std::string> MergedOptions(const std::vector<std::string>& preset,
                                                 const std::vector<std::string>& given) {
  std::map<std::string, std::string> merged = ParseOptionList(preset);
  for (const auto& [key, value] : ParseOptionList(given)) merged[key] = value;
  return merged;
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace

bool LoopSpec::IsValid(std::string* error) const {
  std::string why;
  if (budget.max_evaluations < 1) {
    why = "--budget " + std::to_string(budget.max_evaluations) +
          ": must be >= 1 (matcher runs allowed)";
  } else if (!(budget.time_limit_seconds >= 0.0) || !std::isfinite(budget.time_limit_seconds)) {
    why = "--time-limit " + std::to_string(budget.time_limit_seconds) +
          ": must be >= 0 seconds (0 = none)";
  } else if (budget.threads < 0) {
    why = "--threads " + std::to_string(budget.threads) + ": must be >= 1 (or 0 for all cores)";
  } else if (penalty_weight && !(*penalty_weight > 0.0 && std::isfinite(*penalty_weight))) {
    why = "penalty weight " + std::to_string(*penalty_weight) + ": must be > 0";
  }
  for (const auto& a : actuators) {
    if (why.empty()) why = ActuatorSyntaxError(a);
  }
  if (why.empty()) {
    try {
      ParseOptionList(controller_options);
    } catch (const InvalidArgument& e) {
      why = e.what();
    }
  }
  for (const auto& c : constraints) {
    if (!why.empty()) break;
    try {
      Constraint::Parse(c);
    } catch (const InvalidArgument& e) {
      why = e.what();
    }
  }
  if (why.empty() && !objective.empty()) {
    // A malformed expression is a usage error; an unknown metric is found by PrepareLoop.
    try {
      Objective::Parse(objective);
    } catch (const NotFound&) {
    } catch (const InvalidArgument& e) {
      why = e.what();
    }
  }
  if (why.empty()) return true;
  if (error) *error = why;
  return false;
}

LoopSpec LoopSpecFromConfig(const RunConfig& config) {
  LoopSpec spec;
  spec.matcher = config.matcher;
  spec.parameters = config.parameters;
  if (!config.actuators.empty()) {
    const auto matcher = MatcherRegistry::Instance().Create(config.matcher);
    for (const auto& a : config.actuators) spec.actuators.push_back(a.ToText(matcher->Spec()));
  }
  spec.objective = config.objective;
  spec.constraints = config.constraints;
  spec.penalty_weight = config.penalty_weight;
  spec.controller = config.controller;
  for (const auto& [key, value] : config.controller_options) {
    spec.controller_options.push_back(key + "=" + value);
  }
  if (config.max_evaluations) spec.budget.max_evaluations = *config.max_evaluations;
  if (config.time_limit_seconds) spec.budget.time_limit_seconds = *config.time_limit_seconds;
  if (config.threads) spec.budget.threads = *config.threads;
  if (config.seed) spec.seed = *config.seed;
  if (config.horopter_px) {
    spec.horopter = Horopter::FromPixels(config.horopter_px->first, config.horopter_px->second);
  } else if (config.horopter_m) {
    if (!config.camera) {
      throw InvalidArgument(
          "key 'horopter': a horopter in metres needs the camera; add camera: {focal_px, "
          "baseline_m, ...} or give dmin_px/dmax_px");
    }
    spec.horopter =
        Horopter::FromMetres(config.horopter_m->first, config.horopter_m->second, *config.camera);
  }
  return spec;
}

bool ChoosesNoLoop(const LoopSpec& spec) {
  return spec.preset.empty() && spec.objective.empty() && spec.controller.empty() &&
         spec.actuators.empty();
}

bool ResolvePreset(LoopSpec* spec, LoopMode mode, Preset* preset, bool* recommended) {
  if (recommended) *recommended = false;
  if (!spec->preset.empty()) {
    const Preset found = FindPreset(spec->preset);
    if (preset) *preset = found;
    return true;
  }
  Preset found;
  const bool recommended_for_mode = mode == LoopMode::kOffline
                                        ? RecommendedPreset(spec->matcher, &found)
                                        : RecommendedOnlinePreset(spec->matcher, &found);
  if (ChoosesNoLoop(*spec) && recommended_for_mode) {
    spec->preset = found.name;
    if (recommended) *recommended = true;
    if (preset) *preset = found;
    return true;
  }
  return false;
}

ParameterSet LoopParameters(const LoopSpec& spec, const ParameterSpec& matcher_spec) {
  ParameterSet values = matcher_spec.Defaults();
  if (!spec.preset.empty()) {
    for (const auto& text : FindPreset(spec.preset).set) {
      const auto [name, value] = ParseAssignment(matcher_spec, text);
      values[name] = value;
    }
  }
  for (const auto& [name, value] : spec.parameters) {
    matcher_spec.Get(name);  // NotFound listing the parameters.
    values[name] = value;
  }
  return values;
}

LoopRequest PrepareLoop(const LoopSpec& spec, LoopMode mode) {
  std::optional<Preset> preset;
  if (!spec.preset.empty()) preset = FindPreset(spec.preset);
  LoopRequest request;

  request.controller_name = !spec.controller.empty() ? spec.controller
                            : preset                 ? preset->controller
                                                     : kDefaultController;
  request.controller = ControllerRegistry::Instance().Create(request.controller_name);
  request.controller_options = MergedOptions(
      preset && spec.controller.empty() ? preset->options : std::vector<std::string>{},
      spec.controller_options);
  try {
    request.controller->SetOptions(request.controller_options);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument("--controller " + request.controller_name + ": " + e.what());
  }
  const auto online_capable = [](const Controller& c) {
    return c.SupportsOnline() || c.SearchesEachFrame();
  };
  if (mode == LoopMode::kOnline && !online_capable(*request.controller)) {
    std::vector<std::string> online;
    for (const auto& e : ControllerRegistry::Instance().Entries()) {
      if (online_capable(*e.factory())) online.push_back(e.name);
    }
    throw InvalidArgument("controller '" + request.controller_name +
                          "' has no online mode (frame-by-frame Start/Step, or a search on each frame), which online "
                          "adaptation (track, AdaptiveMatcher) needs; "
                          "use one that has: " +
                          (online.empty() ? std::string("none registered") : JoinNames(online)));
  }

  request.actuators = !spec.actuators.empty() ? spec.actuators
                      : preset                ? preset->actuators
                                              : std::vector<std::string>{kDefaultActuator};
  std::vector<std::string> constraints = spec.constraints;
  if (!spec.objective.empty()) {
    request.objective = Objective::Parse(spec.objective, constraints);
    request.objective_source =
        spec.objective_origin.empty() ? "--objective" : spec.objective_origin;
  } else if (preset && !preset->objective.empty()) {
    constraints.insert(constraints.begin(), preset->constraints.begin(), preset->constraints.end());
    request.objective = Objective::Parse(preset->objective, constraints);
    request.objective_source = "preset " + preset->name;
  } else {
    // The default objective's metrics are registered built-ins; the constraints still are the
    // caller's, so check their metric names now rather than after a measurement.
    Objective::Parse(kDefaultObjectiveMetric, constraints);
  }
  request.constraints = constraints;
  request.penalty_weight = spec.penalty_weight;
  return request;
}

std::vector<std::string> GroundTruthMetrics(const StereoPair& pair,
                                            const std::optional<Horopter>& horopter) {
  std::vector<std::string> names;
  if (!pair.ground_truth) return names;
  for (const auto& m : SelectMetrics({}, pair, cv::Rect(), horopter)) {
    if (m.info.needs_ground_truth) names.push_back(m.name);
  }
  return names;
}

Loop BuildLoop(LoopRequest request, const StereoPair& pair, const std::optional<Horopter>& horopter,
               const Matcher& matcher, const ParameterSet& parameters, const PlantBudget& budget,
               bool ground_truth_metrics) {
  const ParameterSpec& spec = matcher.Spec();
  Loop loop;
  loop.controller_name = std::move(request.controller_name);
  loop.controller = std::move(request.controller);
  loop.controller_options = std::move(request.controller_options);
  for (const auto& text : request.actuators) {
    try {
      loop.actuators.push_back(Actuator::Parse(text, spec));
    } catch (const NotFound& e) {
      throw NotFound("--actuator '" + text + "': " + e.what());
    }
  }
  if (ground_truth_metrics) loop.extra_metrics = GroundTruthMetrics(pair, horopter);

  MatcherPlant::Options plant_options;
  plant_options.budget = budget;
  plant_options.extra_metrics = loop.extra_metrics;
  plant_options.horopter = horopter;

  // The controller judges the plant before anything is measured; with the default objective the
  // plant is rebuilt once its constraint is known (construction measures nothing).
  const bool default_objective = !request.objective;
  loop.objective = default_objective
                       ? Objective::Parse(kDefaultObjectiveMetric, request.constraints)
                       : std::move(*request.objective);
  loop.objective_source = default_objective ? "default" : std::move(request.objective_source);
  if (request.penalty_weight) loop.objective.set_penalty_weight(*request.penalty_weight);
  const auto make_plant = [&] {
    return std::make_unique<MatcherPlant>(pair, matcher.Clone(), parameters, loop.actuators,
                                          loop.objective, plant_options);
  };
  loop.plant = make_plant();
  // A rule broken by fixed parameters (SGBM's P2 > P1 with P2 left at its default, say) would
  // make every point of the search degenerate.
  try {
    loop.plant->CheckStartPoint();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(std::string(e.what()) +
                          "; change the fixed values with --set, or make one of them an "
                          "--actuator");
  }
  std::string why;
  if (!loop.controller->IsValid(*loop.plant, &why)) {
    throw InvalidArgument("controller '" + loop.controller_name + "' cannot run this loop: " + why);
  }
  if (default_objective) {
    // One measurement at the start point, outside the budget, on a plant of its own.
    MatcherPlant::Options probe_options;
    probe_options.budget.max_evaluations = 1;
    probe_options.horopter = horopter;
    MatcherPlant probe(pair, matcher.Clone(), parameters, loop.actuators,
                       Objective::Parse("voxel-count"), probe_options);
    const Evaluation start = probe.Evaluate(probe.DefaultPoint());
    const MetricValue& voxels = start.metrics.at("voxel-count");
    std::vector<std::string> constraints = request.constraints;
    if (const std::optional<Constraint> c = DefaultVoxelConstraint(voxels)) {
      loop.start_voxel_count = voxels.value;
      constraints.insert(constraints.begin(), c->ToString());
      loop.objective_note = "default GT-free objective: p8-entropy subject to " + c->ToString() +
                            " (half the voxel count " + std::to_string(std::llround(voxels.value)) +
                            " measured at the start point before tuning)";
    } else {
      loop.objective_note =
          "default GT-free objective: p8-entropy; no voxel-count constraint, since the start "
          "point has no voxel in the horopter (" +
          (voxels.defined() ? std::string("count 0") : voxels.undefined_reason) + ")";
      std::cerr << "warning: " << loop.objective_note << "\n";
    }
    loop.objective = Objective::Parse(kDefaultObjectiveMetric, constraints);
    if (request.penalty_weight) loop.objective.set_penalty_weight(*request.penalty_weight);
    loop.plant = make_plant();
  }
  loop.relative_objective = loop.objective;
  if (loop.objective.HasRelativeConstraints()) {
    // Bounds relative to the start ("predicted-err-2<=start"): one measurement of their metrics
    // at the start point, outside the budget, on a plant of its own, as for the voxel count.
    std::vector<std::string> names;
    for (const auto& c : loop.objective.constraints()) {
      if (c.relative_to_start && std::find(names.begin(), names.end(), c.metric) == names.end()) {
        names.push_back(c.metric);
      }
    }
    MatcherPlant::Options probe_options;
    probe_options.budget.max_evaluations = 1;
    probe_options.horopter = horopter;
    MatcherPlant probe(pair, matcher.Clone(), parameters, loop.actuators,
                       Objective::Parse(Join(names, "+")), probe_options);
    const Evaluation start = probe.Evaluate(probe.DefaultPoint());
    std::vector<std::string> notes;
    loop.objective.ResolveRelativeConstraints(start.metrics, &notes);
    for (const auto& n : notes) {
      loop.objective_note += (loop.objective_note.empty() ? "" : "; ") + n;
    }
    loop.plant = make_plant();
  }
  return loop;
}

Loop BuildLoop(LoopSpec spec, LoopMode mode, const StereoPair& pair, Preset* preset) {
  std::string why;
  if (!spec.IsValid(&why)) throw InvalidArgument(why);
  Preset in_effect;
  if (!ResolvePreset(&spec, mode, &in_effect)) in_effect = Preset();
  if (preset) *preset = in_effect;
  const auto matcher = MatcherRegistry::Instance().Create(spec.matcher);
  const ParameterSet parameters = LoopParameters(spec, matcher->Spec());
  LoopRequest request = PrepareLoop(spec, mode);
  return BuildLoop(std::move(request), pair, spec.horopter, *matcher, parameters, spec.budget,
                   /*ground_truth_metrics=*/true);
}

std::string DescribeObjective(const Objective& objective) {
  std::string out = objective.ToString();
  for (const auto& c : objective.constraints()) out += ", " + c.ToString();
  return out;
}

}  // namespace stereoloop
