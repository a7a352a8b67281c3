#include "stereoloop/experiments/run_setup.h"

#include <iostream>

#include "stereoloop/io.h"

namespace stereoloop::experiments {

RunSetup SetUpRun(const std::filesystem::path& out_dir, const std::string& command,
                  const SceneOptions& scene, const MatcherOptions& matcher) {
  EnsureOutputDirectory(out_dir);
  auto lock = std::make_shared<const OutputLock>(out_dir, command);
  if (!lock->note().empty()) std::cerr << "note: " << lock->note() << "\n";
  RunSetup setup{LoadSceneFromOptions(scene), {}, std::move(lock)};
  setup.configured = ConfigureMatcher(matcher);
  return setup;
}

}  // namespace stereoloop::experiments
