// Target "experiment": ParseExperimentFile on arbitrary text, written to a scratch folder (scene
// folders resolve against that folder and an empty $STEREOLOOP_DATA). Oracle:
// an accepted experiment has at least one of each axis and unique labels.
#include <cstdlib>
#include <optional>
#include <set>
#include <stdexcept>

#include "stereoloop/experiments/experiment_file.h"
#include "fuzz_input.h"
#include "fuzz_target.h"

namespace stereoloop::fuzz {

namespace {

template <typename T>
void RequireUniqueLabels(const std::vector<T>& items, const char* axis) {
  if (items.empty()) throw std::logic_error(std::string("an accepted experiment has no ") + axis);
  std::set<std::string> labels;
  for (const auto& item : items) {
    if (!labels.insert(item.label).second) {
      throw std::logic_error(std::string("an accepted experiment repeats the ") + axis +
                             " label '" + item.label + "'");
    }
  }
}

// Points $STEREOLOOP_DATA at an empty folder while it lives, so that no input reaches the
// user's data (or walks a large folder with a glob); restores the old value.
class EmptyDataRoot {
 public:
  explicit EmptyDataRoot(const std::filesystem::path& folder) {
    if (const char* old = std::getenv("STEREOLOOP_DATA")) old_ = old;
    std::filesystem::create_directories(folder);
    ::setenv("STEREOLOOP_DATA", folder.c_str(), 1);
  }
  ~EmptyDataRoot() {
    if (old_) {
      ::setenv("STEREOLOOP_DATA", old_->c_str(), 1);
    } else {
      ::unsetenv("STEREOLOOP_DATA");
    }
  }
  EmptyDataRoot(const EmptyDataRoot&) = delete;
  EmptyDataRoot& operator=(const EmptyDataRoot&) = delete;

 private:
  std::optional<std::string> old_;
};

}  // namespace

void FuzzExperiment(std::string_view input) {
  const auto folder = FreshScratchFolder();
  const auto file = WriteFile(folder, "experiment.yaml", input);
  const EmptyDataRoot data_root(folder / "data");
  const experiments::Experiment e = experiments::ParseExperimentFile(file);
  RequireUniqueLabels(e.scenes, "scene");
  RequireUniqueLabels(e.matchers, "matcher");
  RequireUniqueLabels(e.actuator_sets, "actuator set");
  RequireUniqueLabels(e.objectives, "objective");
  RequireUniqueLabels(e.controllers, "controller");
  if (e.budget < 1 || e.seeds.empty()) throw std::logic_error("accepted budget < 1 or no seeds");
}

std::vector<Seed> ExperimentSeeds() {
  return {
      {"small.yaml",
       "name: small\nscenes:\n  - synthetic:width=96,height=64,seed=3\n"
       "  - {scene: \"synthetic:width=96,height=64,seed=4,noise=4\", name: noisy, "
       "set: {numDisparities: 32}}\n"
       "matchers:\n  - {name: opencv-bm, label: bm, set: {numDisparities: 16}}\n  - fast-bm\n"
       "actuators:\n  - [uniquenessRatio=0:40]\n"
       "  - {label: two, list: [uniquenessRatio=0:40, blockSize=5:31]}\n"
       "objectives:\n  - default\n  - {label: mix, expression: \"outlier-fraction+lr-consistency\", "
       "constraints: [\"density>=30\"]}\n"
       "controllers:\n  - es\n  - nlopt:LN_SBPLX\n  - {name: sweep, options: {allow_partial: true}}\n"
       "budget: 20\nseeds: [1, 2]\noracle: {metric: gt-bad-2, max_points: 50}\n"
       "baselines: {ros: true, keep_fixed: true}\n"},
      {"repeats.yaml",
       "scenes: [synthetic]\nmatchers: [opencv-sgbm]\nactuators: [[P1, P2]]\n"
       "objectives: [p8-entropy]\ncontrollers: [ceres-surrogate]\nrepeats: 3\ntime_limit: 5\n"
       "oracle: {enabled: false}\nreport: {metric: gt-err-2}\n"},
      {"missing-scene.yaml",
       "scenes: [middlebury2001_2003/teddy]\nmatchers: [opencv-bm]\n"
       "actuators: [[uniquenessRatio]]\nobjectives: [default]\ncontrollers: [es]\n",
       false},
      {"unknown-controller.yaml",
       "scenes: [synthetic]\nmatchers: [opencv-bm]\nactuators: [[uniquenessRatio]]\n"
       "objectives: [default]\ncontrollers: [gradient-descent]\n",
       false},
  };
}

}  // namespace stereoloop::fuzz
