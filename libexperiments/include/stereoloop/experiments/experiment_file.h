// Experiment files of `stereoloop compare`: a YAML file naming scenes, matchers, actuator sets,
// objectives, controllers, budgets and seeds, parsed and checked before any job runs.
//
// Every problem (unknown key, wrong type, unknown plugin or parameter, missing scene) is a
// UsageError whose message starts with "FILE: KEY: " (KEY like "controllers[2].options"), so the
// command exits with code 2 before anything is computed. The format is in docs/experiments.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace stereoloop::experiments {

struct ExperimentScene {
  std::string key;  // Where it came from, e.g. "scenes[1]" (a glob's matches share it).
  std::string
      label;         // Unique name in results: the source spec, or the folder relative to its root.
  std::string spec;  // What LoadScene takes: "synthetic:seed=3" or an absolute folder.
  std::string horopter_px, horopter_m, frame;  // As the scene flags of `tune` take them.
  std::optional<double> gt_scale;
  // Fixed parameters for this scene, "NAME=VALUE" (e.g. its numDisparities), applied over every
  // matcher's `set`.
  std::vector<std::string> set;
};

struct ExperimentMatcher {
  std::string key;
  std::string label;             // Unique; default: the matcher name.
  std::string name;              // Registered matcher.
  std::vector<std::string> set;  // Fixed parameters, "NAME=VALUE".
  std::string config;            // Parameter file (absolute), or empty.
};

struct ExperimentActuatorSet {
  std::string key;
  std::string label;                   // Unique; default: the actuator texts joined by "+".
  std::vector<std::string> actuators;  // "NAME" or "NAME=LO:HI", as --actuator takes them.
};

struct ExperimentObjective {
  std::string key;
  std::string label;       // Unique; default: the expression ("default" for the default one).
  std::string expression;  // Empty: the default GT-free objective of `tune`.
  std::vector<std::string> constraints;
};

struct ExperimentController {
  std::string key;
  std::string label;                 // Unique; default: the name (with its options).
  std::string name;                  // Registered controller.
  std::vector<std::string> options;  // "KEY=VALUE".
};

struct Experiment {
  std::filesystem::path file;  // As given.
  std::string name;            // name: (default: the file's stem).
  std::vector<ExperimentScene> scenes;
  std::vector<ExperimentMatcher> matchers;
  std::vector<ExperimentActuatorSet> actuator_sets;
  std::vector<ExperimentObjective> objectives;
  std::vector<ExperimentController> controllers;
  int budget = 50;                         // budget: matcher runs per tuning job, >= 1.
  double time_limit = 0.0;                 // time_limit: seconds per tuning job, >= 0 (0 = none).
  std::vector<std::uint64_t> seeds = {1};  // seeds: (or repeats: N = seeds 1..N).
  // oracle: the GT oracle per scene, matcher and actuator set.
  bool oracle = true;                      // oracle.enabled
  std::string oracle_metric = "gt-bad-2";  // oracle.metric: a registered GT metric.
  int oracle_points = 400;                 // oracle.max_points: grid points at most, >= 2.
  // oracle.record: metrics recorded at every grid point besides the GT ones and density (e.g.
  // the GT-free metrics whose agreement with the GT a study measures).
  std::vector<std::string> oracle_record;
  // baselines:
  bool ros_baseline = true;  // baselines.ros: ROS stereo_image_proc's defaults too.
  bool keep_fixed = true;    // baselines.keep_fixed: baselines keep the matchers' `set` values.
  // report.metric: the GT metric of the summary (default: the oracle's).
  std::string report_metric;
};

// Reads, resolves (scene folders and globs against the file's folder and $STEREOLOOP_DATA) and
// checks the file against the registries. Throws UsageError "FILE: KEY: reason".
Experiment ParseExperimentFile(const std::filesystem::path& path);

// The fixed parameters of matcher `m` in the jobs on `scene`: the matcher's `set`, then the
// scene's (a later assignment wins).
std::vector<std::string> JobSet(const ExperimentMatcher& m, const ExperimentScene& scene);

// The folder dataset scenes are resolved against: $STEREOLOOP_DATA, else empty.
std::filesystem::path DataRoot();

}  // namespace stereoloop::experiments
