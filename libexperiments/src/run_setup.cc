#include "stereoloop/experiments/run_setup.h"

namespace stereoloop::experiments {

RunSetup SetUpRun(const std::filesystem::path& out_dir, const std::string& command,
                  const SceneOptions& scene, const MatcherOptions& matcher) {
  std::shared_ptr<const OutputLock> lock = LockOutputFolder(out_dir, command);
  RunSetup setup{LoadSceneFromOptions(scene), {}, std::move(lock)};
  setup.configured = ConfigureMatcher(matcher);
  return setup;
}

}  // namespace stereoloop::experiments
