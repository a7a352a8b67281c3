#include "stereoloop/experiments/run_setup.h"

#include "stereoloop/io.h"

namespace stereoloop::experiments {

RunSetup SetUpRun(const std::filesystem::path& out_dir, const SceneOptions& scene,
                  const MatcherOptions& matcher) {
  EnsureOutputDirectory(out_dir);
  RunSetup setup{LoadSceneFromOptions(scene), {}};
  setup.configured = ConfigureMatcher(matcher);
  return setup;
}

}  // namespace stereoloop::experiments
