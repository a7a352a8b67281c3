// Reading matcher parameters from a YAML file (--config).
//
// Two styles are accepted:
//  - stereoloop's own configuration file (stereoloop/config.h, every key in docs/embedding.md):
//                        matcher: opencv-bm
//                        parameters: {blockSize: 21, uniquenessRatio: 15}
//                        actuators: ..., objective: ..., controller: ..., horopter: ...
//    Its loop and scene keys are applied by ApplyRunConfig* below, under the command line:
//    a flag given explicitly wins over the file, the file over a --preset, the preset over the
//    built-in defaults.
//  - OpenCV FileStorage, as written by cv::StereoBM::write or cv::Algorithm::save:
//                        %YAML:1.0
//                        ---
//                        my_object:            (optional wrapping node)
//                           format: 3
//                           name: "StereoMatcher.BM"
//                           blockSize: 21 ...
// The file is parsed here (not by cv::StereoBM::read, which turns missing keys into 0): every key
// must be a parameter of the matcher, missing ones keep their defaults.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "stereoloop/config.h"
#include "stereoloop/experiments/scene_options.h"
#include "stereoloop/parameter.h"

namespace stereoloop::experiments {

struct ParameterConfig {
  std::filesystem::path file;
  // The matcher the file names: stereoloop's "matcher:" key, or the registered matcher that
  // corresponds to OpenCV's name tag ("StereoMatcher.BM" -> "opencv-bm"); empty if none.
  std::string matcher;
  // Parameter names and their text values, in file order.
  std::vector<std::pair<std::string, std::string>> values;
  // The whole configuration when the file is in stereoloop's own style (not OpenCV's).
  std::optional<RunConfig> run;
};

// Reads and checks the file; throws IoError / NotFound / InvalidArgument naming the file, the
// offending key and the reason. `matcher_hint` (--matcher) parses the parameters of a stereoloop
// file that names no matcher.
ParameterConfig ReadParameterConfig(const std::filesystem::path& file,
                                    const std::string& matcher_hint = "");

// Scene keys of a stereoloop config under what was given: `scene` when the options name no
// source, `horopter` unless `horopter_given` (a horopter flag or argument).
void ApplyRunConfigToScene(const RunConfig& config, bool horopter_given, SceneOptions* scene);
// Applies the config's values onto `params` through `spec` (unknown key: NotFound naming the file,
// the key and the known parameters; unparsable value: InvalidArgument naming file and key).
void ApplyParameterConfig(const ParameterConfig& config, const std::string& matcher_name,
                          const ParameterSpec& spec, ParameterSet* params);

}  // namespace stereoloop::experiments
