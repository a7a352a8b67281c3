// The scene and matcher flags every subcommand that works on a stereo pair shares, bound straight
// onto the engine's option structs (stereoloop/experiments/scene_options.h, matcher_options.h).
#pragma once

#include <CLI/CLI.hpp>

#include "stereoloop/config.h"
#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/experiments/scene_options.h"

namespace stereoloop::cli {

using namespace stereoloop::experiments;

// --scene, --frame, --gt-scale, --left, --right, --gt, --mask, --calib, --horopter-m,
// --horopter-px, --roi.
void AddSceneFlags(CLI::App* app, SceneOptions* options);
// --matcher, --config, --set.
void AddMatcherFlags(CLI::App* app, MatcherOptions* options);
// ApplyRunConfigToScene with the horopter flags' presence read off `app`.
void ApplyRunConfigToScene(const RunConfig& config, const CLI::App& app, SceneOptions* scene);

}  // namespace stereoloop::cli
