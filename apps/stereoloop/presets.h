// Named presets for `tune` and `track` (--preset NAME): a tested set-up under one word. A preset
// fills in what the command line leaves out; every flag given explicitly wins over it (--option
// keys one by one, --set names one by one). `tune` with no loop flags at all uses the matcher's
// recommended preset.
#pragma once

#include <string>
#include <vector>

namespace stereoloop::cli {

struct Preset {
  std::string name;
  std::string help;                      // One line: what it reproduces.
  std::vector<std::string> actuators;    // --actuator values.
  std::string objective;                 // --objective; empty = the default objective.
  std::vector<std::string> constraints;  // --constraint values.
  std::string controller;                // --controller.
  std::vector<std::string> options;      // --option KEY=VALUE values.
  // --set NAME=VALUE values for parameters the loop does not move; applied over the matcher's
  // defaults and under --config and --set.
  std::vector<std::string> set;
  // Matchers whose `tune` uses this preset when none of --preset, --objective, --controller and
  // --actuator is given (the objective study's recommendation, docs/results.md).
  std::vector<std::string> recommended_for;
};

// Every preset, sorted by name.
const std::vector<Preset>& Presets();
// Throws NotFound listing the known names.
const Preset& FindPreset(const std::string& name);
// The preset recommended for `matcher`'s offline tuning, or null when no study backs one (then
// tune's built-in defaults apply: es on uniquenessRatio minimising the p8 entropy subject to
// the start point's voxel count, as preset p8-voxels).
const Preset* RecommendedPreset(const std::string& matcher);

}  // namespace stereoloop::cli
