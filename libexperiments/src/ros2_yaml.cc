#include "stereoloop/experiments/ros2_yaml.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "stereoloop/io.h"

namespace stereoloop::experiments {

namespace {

// Shortest text that reads back as the same double and always shows it is one.
std::string DoubleText(double v) {
  char buf[40];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  std::string text = buf;
  if (std::isfinite(v) && text.find_first_of(".eE") == std::string::npos) text += ".0";
  return text;
}

}  // namespace

std::string Ros2ParameterYaml(const std::string& node, const std::vector<RosParameter>& params,
                              const std::vector<std::string>& comment) {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << node << YAML::Value << YAML::BeginMap << YAML::Key
      << "ros__parameters" << YAML::Value << YAML::BeginMap;
  for (const auto& p : params) {
    out << YAML::Key << p.name << YAML::Value;
    switch (p.type) {
      case RosParameter::Type::kInteger:
        out << static_cast<long long>(std::llround(p.value));
        break;
      case RosParameter::Type::kDouble:
        out << DoubleText(p.value);
        break;
      case RosParameter::Type::kBool:
        out << (p.value != 0.0);
        break;
    }
  }
  out << YAML::EndMap << YAML::EndMap << YAML::EndMap;
  std::string text;
  for (const auto& line : comment) text += "# " + line + "\n";
  return text + out.c_str() + "\n";
}

void WriteRos2ParameterFile(const std::filesystem::path& path, const std::string& node,
                            const std::vector<RosParameter>& params,
                            const std::vector<std::string>& comment) {
  WriteTextAtomically(path, Ros2ParameterYaml(node, params, comment));
}

}  // namespace stereoloop::experiments
