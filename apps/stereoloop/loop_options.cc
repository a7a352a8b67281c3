#include "loop_options.h"

#include <cmath>
#include <iostream>

#include "cli_common.h"
#include "csv.h"
#include "metric_selection.h"
#include "presets.h"
#include "stereoloop/error.h"
#include "stereoloop/matcher.h"
#include "stereoloop/registry.h"

namespace stereoloop::cli {

namespace {

// "--actuator NAME" or "--actuator NAME=LO:HI": the form only; names and values are checked
// against the matcher's spec later.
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

}  // namespace

void LoopOptions::AddFlags(CLI::App* app, Mode mode) {
  app->add_option("--preset", preset,
                  "Named set-up filling in the loop flags not given (paper: the paper's ES on "
                  "uniquenessRatio with p8-entropy)");
  app->add_option("--actuator", actuators,
                  "Matcher parameter to move, NAME or NAME=LO:HI, repeatable (default: " +
                      std::string(kDefaultActuator) + " over its domain)")
      ->allow_extra_args(false);
  app->add_option("--objective", objective,
                  "Cost to minimise: a metric or a weighted sum, e.g. 0.7*p8-entropy+0.3*gt-bad-2 "
                  "(default: p8-entropy with voxel-count >= half the start point's)");
  app->add_option("--constraint", constraints,
                  "Constraint on a metric, e.g. voxel-count>=20000, repeatable")
      ->allow_extra_args(false);
  app->add_option("--controller", controller,
                  "Controller name, e.g. es, nlopt:LN_SBPLX, sweep (default: " +
                      std::string(kDefaultController) + "; see 'stereoloop plugins')");
  app->add_option("--option", options, "Controller option KEY=VALUE, repeatable")
      ->allow_extra_args(false);
  if (mode == Mode::kTune) {
    app->add_option("--budget", budget, "Matcher runs allowed, >= 1 (default 200)");
    app->add_option("--time-limit", time_limit, "Wall-time budget in seconds (default 0: none)");
    app->add_option("--seed", seed, "Seed for the controller's random choices (default 1)");
    app->add_option("--threads", threads, "Workers for batch evaluations (default 0: all cores)");
  }
}

bool LoopOptions::IsValid(std::string* error) const {
  std::string why;
  if (budget < 1) {
    why = "--budget " + std::to_string(budget) + ": must be >= 1 (matcher runs allowed)";
  } else if (!(time_limit >= 0.0) || !std::isfinite(time_limit)) {
    why = "--time-limit " + std::to_string(time_limit) + ": must be >= 0 seconds (0 = none)";
  } else if (threads < 0) {
    why = "--threads " + std::to_string(threads) + ": must be >= 1 (or 0 for all cores)";
  }
  for (const auto& a : actuators) {
    if (why.empty()) why = ActuatorSyntaxError(a);
  }
  if (why.empty()) {
    try {
      ParseOptionList(options);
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

const Preset* UseRecommendedPreset(const std::string& matcher, LoopOptions* options) {
  if (!options->preset.empty() || !options->objective.empty() || !options->controller.empty() ||
      !options->actuators.empty()) {
    return nullptr;
  }
  const Preset* preset = RecommendedPreset(matcher);
  if (preset != nullptr) options->preset = preset->name;
  return preset;
}

void ApplyPresetParameters(const LoopOptions& options, MatcherOptions* matcher) {
  if (!options.preset.empty()) matcher->preset_set = FindPreset(options.preset).set;
}

LoopRequest PrepareLoop(const LoopOptions& options, LoopOptions::Mode mode) {
  const Preset* preset = options.preset.empty() ? nullptr : &FindPreset(options.preset);
  LoopRequest request;

  request.controller_name = !options.controller.empty() ? options.controller
                            : preset                    ? preset->controller
                                                        : kDefaultController;
  request.controller = ControllerRegistry::Instance().Create(request.controller_name);
  request.controller_options = MergedOptions(
      preset && options.controller.empty() ? preset->options : std::vector<std::string>{},
      options.options);
  try {
    request.controller->SetOptions(request.controller_options);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument("--controller " + request.controller_name + ": " + e.what());
  }
  if (mode == LoopOptions::Mode::kTrack && !request.controller->SupportsOnline()) {
    std::vector<std::string> online;
    for (const auto& e : ControllerRegistry::Instance().Entries()) {
      if (e.factory()->SupportsOnline()) online.push_back(e.name);
    }
    throw InvalidArgument("controller '" + request.controller_name +
                          "' has no online mode (frame-by-frame Start/Step), which track needs; "
                          "use one that has: " +
                          (online.empty() ? std::string("none registered") : Join(online)));
  }

  request.actuators = !options.actuators.empty() ? options.actuators
                      : preset                   ? preset->actuators
                                                 : std::vector<std::string>{kDefaultActuator};
  std::vector<std::string> constraints = options.constraints;
  if (!options.objective.empty()) {
    request.objective = Objective::Parse(options.objective, constraints);
    request.objective_source =
        options.objective_origin.empty() ? "--objective" : options.objective_origin;
  } else if (preset && !preset->objective.empty()) {
    constraints.insert(constraints.begin(), preset->constraints.begin(), preset->constraints.end());
    request.objective = Objective::Parse(preset->objective, constraints);
    request.objective_source = "preset " + preset->name;
  } else {
    // The default objective's metrics are registered built-ins; the constraints still are the
    // user's, so check their metric names now rather than after a measurement.
    Objective::Parse(kDefaultObjectiveMetric, constraints);
  }
  request.constraints = constraints;
  request.penalty_weight = options.penalty_weight;
  return request;
}

void ApplyRunConfigToLoop(const RunConfig& config, const std::string& file, const CLI::App& app,
                          LoopOptions* options) {
  const auto given = [&app](const char* flag) { return app.count(flag) > 0; };
  if (!given("--actuator") && !config.actuators.empty()) {
    const auto matcher = MatcherRegistry::Instance().Create(config.matcher);
    options->actuators.clear();
    for (const auto& a : config.actuators) options->actuators.push_back(a.ToText(matcher->Spec()));
  }
  if (!given("--objective") && !config.objective.empty()) {
    options->objective = config.objective;
    options->objective_origin = "--config " + file;
  }
  if (!given("--constraint") && !config.constraints.empty()) {
    options->constraints = config.constraints;
  }
  if (config.penalty_weight) options->penalty_weight = config.penalty_weight;
  if (!given("--controller") && !config.controller.empty()) options->controller = config.controller;
  const std::string in_effect =
      !options->controller.empty() ? options->controller : std::string(kDefaultController);
  if (!config.controller_options.empty() && in_effect == config.controller) {
    std::map<std::string, std::string> merged = config.controller_options;
    std::map<std::string, std::string> flags;
    try {
      flags = ParseOptionList(options->options);
    } catch (const InvalidArgument& e) {
      throw UsageError(e.what());
    }
    for (const auto& [key, value] : flags) merged[key] = value;
    options->options.clear();
    for (const auto& [key, value] : merged) options->options.push_back(key + "=" + value);
  }
  if (!given("--budget") && config.max_evaluations) options->budget = *config.max_evaluations;
  if (!given("--time-limit") && config.time_limit_seconds) {
    options->time_limit = *config.time_limit_seconds;
  }
  if (!given("--threads") && config.threads) options->threads = *config.threads;
  if (!given("--seed") && config.seed) options->seed = *config.seed;
}

std::vector<std::string> GroundTruthMetrics(const Scene& scene) {
  std::vector<std::string> names;
  if (!scene.pair.ground_truth) return names;
  for (const auto& m : SelectMetrics({}, scene.pair, scene.roi, scene.horopter)) {
    if (m.info.needs_ground_truth) names.push_back(m.name);
  }
  return names;
}

Loop BuildLoop(LoopRequest request, const Scene& scene, const ConfiguredMatcher& matcher,
               const PlantBudget& budget, bool ground_truth_metrics) {
  const ParameterSpec& spec = matcher.matcher->Spec();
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
  if (ground_truth_metrics) loop.extra_metrics = GroundTruthMetrics(scene);

  MatcherPlant::Options plant_options;
  plant_options.budget = budget;
  plant_options.extra_metrics = loop.extra_metrics;
  plant_options.horopter = scene.horopter;

  // The controller judges the plant before anything is measured; with the default objective the
  // plant is rebuilt once its constraint is known (construction measures nothing).
  const bool default_objective = !request.objective;
  loop.objective = default_objective
                       ? Objective::Parse(kDefaultObjectiveMetric, request.constraints)
                       : std::move(*request.objective);
  loop.objective_source = default_objective ? "default" : std::move(request.objective_source);
  if (request.penalty_weight) loop.objective.set_penalty_weight(*request.penalty_weight);
  const auto make_plant = [&] {
    return std::make_unique<MatcherPlant>(scene.pair, matcher.matcher->Clone(), matcher.parameters,
                                          loop.actuators, loop.objective, plant_options);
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
    probe_options.horopter = scene.horopter;
    MatcherPlant probe(scene.pair, matcher.matcher->Clone(), matcher.parameters, loop.actuators,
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
  return loop;
}

Json LoopJson(const Loop& loop, const ParameterSpec& spec) {
  Json options = Json::object();
  for (const auto& [key, value] : loop.controller_options) options[key] = value;
  Json actuators = Json::array();
  for (const auto& a : loop.actuators) {
    const Parameter& p = spec.Get(a.name);
    actuators.push_back({{"name", a.name},
                         {"lo", ParameterValueJson(p, a.lo)},
                         {"hi", ParameterValueJson(p, a.hi)},
                         {"step", p.LatticeStep()}});
  }
  Json constraints = Json::array();
  for (const auto& c : loop.objective.constraints()) constraints.push_back(c.ToString());
  Json out = {{"controller", loop.controller_name},
              {"controller_options", options},
              {"actuators", actuators},
              {"objective", loop.objective.ToString()},
              {"constraints", constraints},
              {"penalty_weight", loop.objective.penalty_weight()},
              {"objective_source", loop.objective_source}};
  if (!loop.objective_note.empty()) out["objective_note"] = loop.objective_note;
  if (loop.start_voxel_count) out["start_voxel_count"] = *loop.start_voxel_count;
  out["recorded_metrics"] = loop.plant->metric_names();
  return out;
}

std::string DescribeObjective(const Objective& objective) {
  std::string out = objective.ToString();
  for (const auto& c : objective.constraints()) out += ", " + c.ToString();
  return out;
}

std::string MetricCell(const MetricValue& value) {
  return NonNumberReason(value).empty() ? FormatNumber(value.value) : "";
}

}  // namespace stereoloop::cli
