// What a run of one matcher on one scene starts from (`match`, `sweep`): its output folder, the
// loaded scene and the configured matcher.
#pragma once

#include <filesystem>

#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/experiments/scene_options.h"

namespace stereoloop::experiments {

struct RunSetup {
  Scene scene;
  ConfiguredMatcher configured;

  const ParameterSpec& spec() const { return configured.matcher->Spec(); }
};

// Creates `out_dir` (with its parents), loads the scene (its loader's notes on stderr) and
// configures the matcher, in that order; throws as EnsureOutputDirectory, LoadSceneFromOptions
// and ConfigureMatcher do.
RunSetup SetUpRun(const std::filesystem::path& out_dir, const SceneOptions& scene,
                  const MatcherOptions& matcher);

}  // namespace stereoloop::experiments
