#include "stereoloop/experiments/parameter_config.h"

#include <cstdio>

#include <yaml-cpp/yaml.h>

#include "stereoloop/error.h"
#include "stereoloop/text.h"
#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/matcher.h"
#include "stereoloop/registry.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

// OpenCV's FileStorage name tags and the built-in matchers that implement them.
std::string MatcherForOpenCvName(const std::string& tag) {
  if (tag == "StereoMatcher.BM") return "opencv-bm";
  if (tag == "StereoMatcher.SGBM") return "opencv-sgbm";
  return "";
}

std::string ScalarOf(const YAML::Node& node, const fs::path& file, const std::string& key) {
  if (!node.IsScalar()) {
    throw IoError("--config '" + file.string() + "': key '" + key +
                  "' must have a single value (a number or a choice label)");
  }
  return node.Scalar();
}

void ReadParameterMap(const YAML::Node& map, const fs::path& file, ParameterConfig* config,
                      bool opencv_style) {
  for (const auto& item : map) {
    const std::string key = item.first.as<std::string>();
    if (opencv_style && key == "format") continue;  // FileStorage's format version.
    if (opencv_style && key == "name") {
      const std::string tag = ScalarOf(item.second, file, key);
      config->matcher = MatcherForOpenCvName(tag);
      if (config->matcher.empty()) {
        throw IoError("--config '" + file.string() + "': name '" + tag +
                      "' is no OpenCV matcher stereoloop knows (StereoMatcher.BM, "
                      "StereoMatcher.SGBM)");
      }
      continue;
    }
    config->values.emplace_back(key, ScalarOf(item.second, file, key));
  }
}

}  // namespace

ParameterConfig ReadParameterConfig(const fs::path& file, const std::string& matcher_hint) {
  std::string text = ReadTextFile(file, "--config");
  // FileStorage writes the non-standard directive "%YAML:1.0", which yaml-cpp rejects.
  const bool opencv_directive = text.rfind("%YAML:", 0) == 0;
  if (opencv_directive) text.erase(0, text.find('\n') == std::string::npos ? text.size()
                                                                           : text.find('\n') + 1);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw IoError("--config '" + file.string() + "' is not valid YAML: " + e.what());
  }
  if (!root.IsMap()) {
    throw IoError("--config '" + file.string() +
                  "' must be a map (matcher: NAME, parameters: {...}, or an OpenCV matcher file)");
  }

  ParameterConfig config;
  config.file = file;
  // An Algorithm::save file wraps the map in one top-level node (e.g. "my_object").
  if (root.size() == 1 && root.begin()->second.IsMap() && root.begin()->second["name"]) {
    ReadParameterMap(root.begin()->second, file, &config, /*opencv_style=*/true);
    return config;
  }
  if (opencv_directive || root["name"]) {
    ReadParameterMap(root, file, &config, /*opencv_style=*/true);
    return config;
  }
  // stereoloop's own file: the whole configuration, checked against the registries.
  RunConfig run = ParseConfig(text, "--config '" + file.string() + "'", matcher_hint,
                              /*check=*/false);
  RunConfig checked = run;
  if (checked.matcher.empty()) checked.matcher = matcher_hint;
  if (!checked.matcher.empty()) CheckConfig(checked, "--config '" + file.string() + "'");
  config.matcher = run.matcher;
  if (!run.parameters.empty()) {
    const auto matcher = MatcherRegistry::Instance().Create(checked.matcher);
    for (const auto& p : matcher->Spec().parameters()) {
      const auto it = run.parameters.find(p.name);
      if (it != run.parameters.end()) config.values.emplace_back(p.name, p.Format(it->second));
    }
  }
  config.run = std::move(run);
  return config;
}

void ApplyParameterConfig(const ParameterConfig& config, const std::string& matcher_name,
                          const ParameterSpec& spec, ParameterSet* params) {
  for (const auto& [key, text] : config.values) {
    const Parameter* p = spec.Find(key);
    if (p == nullptr) {
      std::vector<std::string> known;
      for (const auto& q : spec.parameters()) known.push_back(q.name);
      throw NotFound("--config '" + config.file.string() + "': unknown key '" + key +
                     "' for matcher '" + matcher_name + "' (known: " + Join(known) + ")");
    }
    try {
      (*params)[key] = p->Parse(text);
    } catch (const Error& e) {
      throw InvalidArgument("--config '" + config.file.string() + "': key '" + key + "': " +
                            e.what());
    }
  }
}

namespace {

std::string Band(const std::pair<double, double>& band) {
  char buf[80];
  std::snprintf(buf, sizeof buf, "%.17g:%.17g", band.first, band.second);
  return buf;
}

}  // namespace

void ApplyRunConfigToScene(const RunConfig& config, bool horopter_given, SceneOptions* scene) {
  if (!scene->HasSource() && !config.scene.empty()) scene->scene = config.scene;
  if (!horopter_given) {
    if (config.horopter_px) scene->horopter_px = Band(*config.horopter_px);
    if (config.horopter_m) scene->horopter_m = Band(*config.horopter_m);
  }
}

}  // namespace stereoloop::experiments
