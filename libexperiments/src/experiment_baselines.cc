#include "stereoloop/experiments/experiment_baselines.h"

#include <utility>
#include <vector>

namespace stereoloop::experiments {

std::optional<ParameterSet> RosDefaults(const Matcher& matcher) {
  const ParameterSpec& spec = matcher.Spec();
  if (matcher.Ros2Parameters(spec.Defaults()).empty()) return std::nullopt;
  const bool sgbm = spec.Find("P1") != nullptr;
  std::vector<std::pair<const char*, double>> ros = {
      {"preFilterSize", 9},       {"preFilterCap", 31},   {"blockSize", 15},
      {"minDisparity", 0},        {"numDisparities", 64}, {"textureThreshold", 10},
      {"speckleWindowSize", 100}, {"speckleRange", 4},    {"uniquenessRatio", 15},
  };
  if (sgbm) {
    ros.insert(ros.end(), {{"P1", 200}, {"P2", 400}, {"disp12MaxDiff", 0}, {"mode", 0}});
  }
  ParameterSet values = spec.Defaults();
  for (const auto& [name, value] : ros) {
    const Parameter* p = spec.Find(name);
    if (p != nullptr) values[name] = p->Snap(value);
  }
  return values;
}

ParameterSet FixedValues(const ParameterSpec& spec, const ParameterSet& configured) {
  ParameterSet fixed;
  const ParameterSet defaults = spec.Defaults();
  for (const auto& [name, value] : configured) {
    const auto it = defaults.find(name);
    if (it == defaults.end() || it->second != value) fixed[name] = value;
  }
  return fixed;
}

}  // namespace stereoloop::experiments
