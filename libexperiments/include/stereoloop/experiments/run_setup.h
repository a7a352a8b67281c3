// What a run of one matcher on one scene starts from (`match`, `sweep`): its output folder, the
// loaded scene and the configured matcher.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/experiments/output_lock.h"
#include "stereoloop/experiments/scene_options.h"

namespace stereoloop::experiments {

struct RunSetup {
  Scene scene;
  ConfiguredMatcher configured;
  // The output folder's lock, held as long as any copy of the setup lives.
  std::shared_ptr<const OutputLock> lock;

  const ParameterSpec& spec() const { return configured.matcher->Spec(); }
};

// Creates `out_dir` (with its parents) and locks it for `command` (a note on stderr when it takes
// over a killed run's folder), loads the scene (its loader's notes on stderr) and configures the
// matcher, in that order; throws as EnsureOutputDirectory, OutputLock, LoadSceneFromOptions and
// ConfigureMatcher do.
RunSetup SetUpRun(const std::filesystem::path& out_dir, const std::string& command,
                  const SceneOptions& scene, const MatcherOptions& matcher);

}  // namespace stereoloop::experiments
