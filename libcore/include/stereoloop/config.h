// The stereoloop configuration file: one YAML document that holds everything a run needs to be
// repeated (matcher and every parameter, actuators with their boxes, objective and constraints,
// controller and its options, horopter, camera, budget and seed, and the AdaptiveMatcher's
// settings). `stereoloop tune` writes one as best_config.yaml; `match --config`, `tune --config`
// and AdaptiveMatcher read it. Every key is listed in docs/embedding.md.
//
//   version: 1
//   matcher: opencv-bm
//   parameters: {blockSize: 21, uniquenessRatio: 15, preFilterType: XSOBEL, ...}
//   actuators: [{name: uniquenessRatio, lo: 0, hi: 60}]
//   objective: p8-entropy
//   constraints: [voxel-count>=1423]
//   controller: es
//   controller_options: {preset: paper}
//   budget: {max_evaluations: 200, time_limit_seconds: 0, threads: 0}
//   seed: 1
//   horopter: {dmin_px: 20, dmax_px: 60}        (or {zmin_m: 0.7, zmax_m: 1.5})
//   camera: {focal_px: 500, baseline_m: 0.1, cx: 160, cy: 120, doffs_px: 0}
//   scene: synthetic
//   adaptive: {mode: adaptive, frame_budget_ms: 0, max_overhead: 0.15}
//
// Every key but `matcher` is optional; a key that is absent leaves the reader's default. Unknown
// keys and bad values are rejected with the file, the key and the reason.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "stereoloop/camera.h"
#include "stereoloop/parameter.h"

namespace stereoloop {

// An actuator as written in a config: a box [lo, hi] in the parameter's own units; absent ends
// mean the parameter's domain.
struct ActuatorConfig {
  std::string name;
  std::optional<double> lo;
  std::optional<double> hi;

  // "uniquenessRatio", "uniquenessRatio=0:60": the text Actuator::Parse reads.
  std::string ToText(const ParameterSpec& spec) const;
};

// What AdaptiveMatcher does per frame (adaptive_matcher.h).
struct AdaptiveConfig {
  enum class Mode {
    kFixed,     // Run the configured matcher with the configured parameters; no controller.
    kAdaptive,  // One online controller step per frame.
  };
  Mode mode = Mode::kAdaptive;
  // Per-frame time budget [ms], >= 0; 0 = none. When the matcher's time plus the expected
  // adaptation time would exceed it, the frame's metrics and controller step are skipped and the
  // parameters are reused.
  double frame_budget_ms = 0.0;
  // For controllers that search on frames (Controller::SearchesEachFrame, e.g. frame-search):
  // the most the searches may add to the matcher's time, as a fraction of it on average, >= 0;
  // 0 = no bound. A search runs only when the time saved up (this fraction of every frame's
  // matcher time, less what the searches took) covers the expected cost of one; the frames
  // between keep their parameters at the matcher's own cost.
  double max_overhead = 0.15;
  // Metrics reported per frame besides the objective's (registered names).
  std::vector<std::string> metrics;

  bool IsValid(std::string* error) const;
};

const char* ToString(AdaptiveConfig::Mode mode);  // "fixed", "adaptive"

struct RunConfig {
  static constexpr int kVersion = 1;  // The `version` key; files of another version are refused.

  std::string matcher;      // Registered matcher name; required.
  ParameterSet parameters;  // Parameter values; missing ones take the matcher's defaults.
  std::vector<ActuatorConfig> actuators;  // Empty = the reader's default.
  std::string objective;                  // Objective expression; empty = the reader's default.
  std::vector<std::string> constraints;   // "voxel-count>=1423" ...
  std::optional<double> penalty_weight;   // > 0; absent = Objective::kDefaultPenaltyWeight.
  std::string controller;                 // Registered controller; empty = the reader's default.
  std::map<std::string, std::string> controller_options;  // KEY: VALUE, as --option takes them.
  std::optional<int> max_evaluations;        // budget.max_evaluations, >= 1.
  std::optional<double> time_limit_seconds;  // budget.time_limit_seconds, >= 0 (0 = none).
  std::optional<int> threads;                // budget.threads, >= 0 (0 = all cores).
  std::optional<std::uint64_t> seed;
  // The horopter as a disparity band [px] or a depth band [m]; at most one is set.
  std::optional<std::pair<double, double>> horopter_px;
  std::optional<std::pair<double, double>> horopter_m;
  std::optional<Camera> camera;
  std::string scene;  // A --scene spec (dataset folder or NAME[:ARGS]); empty = none.
  AdaptiveConfig adaptive;

  // Checks what needs no registry: ranges of numbers, horopter order, at most one horopter,
  // the camera, the adaptive section. False with "key 'budget.max_evaluations': ..." otherwise.
  bool IsValid(std::string* error) const;
};

// Parses YAML text; `origin` (a file name) starts every message. Structure errors (not YAML, not
// a map, unknown key, wrong type, other version) throw IoError; values are checked with
// CheckConfig unless `check` is false. `matcher_hint` names the matcher whose spec parses
// `parameters` when the text names none (CheckConfig then still requires one).
RunConfig ParseConfig(const std::string& yaml, const std::string& origin,
                      const std::string& matcher_hint = "", bool check = true);
// Reads and parses a file (IoError when it cannot be read).
RunConfig ReadConfig(const std::filesystem::path& file, const std::string& matcher_hint = "",
                     bool check = true);

// Validates against the registries, throwing with "ORIGIN: key 'K': reason":
//  - IsValid;
//  - matcher registered (NotFound), every parameter known and inside its domain, the rules
//    between parameters (InvalidArgument; image-size rules are checked when frames come);
//  - actuators parse against the spec (Actuator::Parse), none named twice;
//  - objective and constraints parse (metrics registered);
//  - controller registered and its options accepted (SetOptions);
//  - adaptive.metrics registered.
void CheckConfig(const RunConfig& config, const std::string& origin);

// YAML text of the config; every key that is set, parameters in spec order with choice labels.
// Needs the matcher to be registered (for the labels). ParseConfig(FormatConfig(c)) == c.
std::string FormatConfig(const RunConfig& config);
// FormatConfig written atomically (IoError on failure).
void WriteConfig(const RunConfig& config, const std::filesystem::path& file);

bool operator==(const ActuatorConfig& a, const ActuatorConfig& b);
bool operator==(const AdaptiveConfig& a, const AdaptiveConfig& b);
bool operator==(const RunConfig& a, const RunConfig& b);

}  // namespace stereoloop
