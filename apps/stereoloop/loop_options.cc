#include "loop_options.h"

#include "cli_common.h"
#include "stereoloop/error.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/matcher.h"
#include "stereoloop/metric_selection.h"
#include "stereoloop/registry.h"

namespace stereoloop::cli {

void AddLoopFlags(CLI::App* app, LoopSpec* spec, LoopMode mode) {
  app->add_option("--preset", spec->preset,
                  "Named set-up filling in the loop flags not given (paper: the paper's ES on "
                  "uniquenessRatio with p8-entropy)");
  app->add_option("--actuator", spec->actuators,
                  "Matcher parameter to move, NAME or NAME=LO:HI, repeatable (default: " +
                      std::string(kDefaultActuator) + " over its domain)")
      ->allow_extra_args(false);
  app->add_option("--objective", spec->objective,
                  "Cost to minimise: a metric or a weighted sum, e.g. 0.7*p8-entropy+0.3*gt-bad-2 "
                  "(default: p8-entropy with voxel-count >= half the start point's)");
  app->add_option("--constraint", spec->constraints,
                  "Constraint on a metric, e.g. voxel-count>=20000, repeatable")
      ->allow_extra_args(false);
  app->add_option("--controller", spec->controller,
                  "Controller name, e.g. es, nlopt:LN_SBPLX, sweep (default: " +
                      std::string(kDefaultController) + "; see 'stereoloop plugins')");
  app->add_option("--option", spec->controller_options, "Controller option KEY=VALUE, repeatable")
      ->allow_extra_args(false);
  if (mode == LoopMode::kOffline) {
    app->add_option("--budget", spec->budget.max_evaluations,
                    "Matcher runs allowed, >= 1 (default 200)");
    app->add_option("--time-limit", spec->budget.time_limit_seconds,
                    "Wall-time budget in seconds (default 0: none)");
    app->add_option("--seed", spec->seed, "Seed for the controller's random choices (default 1)");
    app->add_option("--threads", spec->budget.threads,
                    "Workers for batch evaluations (default 0: all cores)");
  }
}

void ApplyRunConfigToLoop(const RunConfig& config, const std::string& file, const CLI::App& app,
                          LoopSpec* spec) {
  const auto given = [&app](const char* flag) { return app.count(flag) > 0; };
  if (!given("--actuator") && !config.actuators.empty()) {
    const auto matcher = MatcherRegistry::Instance().Create(config.matcher);
    spec->actuators.clear();
    for (const auto& a : config.actuators) spec->actuators.push_back(a.ToText(matcher->Spec()));
  }
  if (!given("--objective") && !config.objective.empty()) {
    spec->objective = config.objective;
    spec->objective_origin = "--config " + file;
  }
  if (!given("--constraint") && !config.constraints.empty()) {
    spec->constraints = config.constraints;
  }
  if (config.penalty_weight) spec->penalty_weight = config.penalty_weight;
  if (!given("--controller") && !config.controller.empty()) spec->controller = config.controller;
  const std::string in_effect =
      !spec->controller.empty() ? spec->controller : std::string(kDefaultController);
  if (!config.controller_options.empty() && in_effect == config.controller) {
    std::map<std::string, std::string> merged = config.controller_options;
    std::map<std::string, std::string> flags;
    try {
      flags = ParseOptionList(spec->controller_options);
    } catch (const InvalidArgument& e) {
      throw UsageError(e.what());
    }
    for (const auto& [key, value] : flags) merged[key] = value;
    spec->controller_options.clear();
    for (const auto& [key, value] : merged) spec->controller_options.push_back(key + "=" + value);
  }
  if (!given("--budget") && config.max_evaluations) {
    spec->budget.max_evaluations = *config.max_evaluations;
  }
  if (!given("--time-limit") && config.time_limit_seconds) {
    spec->budget.time_limit_seconds = *config.time_limit_seconds;
  }
  if (!given("--threads") && config.threads) spec->budget.threads = *config.threads;
  if (!given("--seed") && config.seed) spec->seed = *config.seed;
}

}  // namespace stereoloop::cli
