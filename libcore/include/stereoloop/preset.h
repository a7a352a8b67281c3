// Named loop presets: a tested set-up of the closed loop under one word (`tune --preset NAME`,
// `stereoloop.tune(preset=NAME)`, a compare experiment's `preset:`). A preset fills in what a
// LoopSpec leaves out; everything given explicitly wins over it (controller options key by key,
// fixed parameters name by name). Offline tuning with nothing chosen uses the matcher's
// recommended preset (PrepareLoop in loop.h).
//
// The built-in presets are registered by libcore; a plugin module may add its own with
// AddPreset (a duplicate name is an Error).
#pragma once

#include <string>
#include <vector>

namespace stereoloop {

struct Preset {
  std::string name;
  std::string help;                      // One line: what it reproduces.
  std::vector<std::string> actuators;    // Actuator texts, "NAME" or "NAME=LO:HI".
  std::string objective;                 // Objective expression; empty = the default objective.
  std::vector<std::string> constraints;  // "voxel-count>=20000" ...
  std::string controller;                // Registered controller name.
  std::vector<std::string> options;      // Controller options, "KEY=VALUE".
  // "NAME=VALUE" for parameters the loop does not move; applied over the matcher's defaults and
  // under every value given explicitly.
  std::vector<std::string> set;
  // Matchers whose offline tuning uses this preset when no loop part is chosen (the objective
  // study's recommendation, docs/results.md).
  std::vector<std::string> recommended_for;
  // Matchers whose online adaptation (`track`, AdaptiveMatcher) uses this preset when no loop
  // part is chosen (Study 7).
  std::vector<std::string> recommended_online_for;
};

// Every preset, sorted by name.
std::vector<Preset> Presets();
// Throws NotFound listing the known names.
Preset FindPreset(const std::string& name);
// The preset recommended for `matcher`'s offline tuning, or false when no study backs one (then
// the built-in defaults apply: es on uniquenessRatio minimising the p8 entropy subject to the
// start point's voxel count, as preset p8-voxels).
bool RecommendedPreset(const std::string& matcher, Preset* preset);
// The same for online adaptation: the preset `track` and AdaptiveMatcher use for `matcher` when
// no loop part is chosen; false when none (then p8-voxels' loop applies).
bool RecommendedOnlinePreset(const std::string& matcher, Preset* preset);
// Registers a preset; throws Error for an empty or already registered name.
void AddPreset(Preset preset);

}  // namespace stereoloop
