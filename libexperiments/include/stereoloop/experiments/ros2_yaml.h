// Writing ROS 2 parameter files (the YAML `ros2 run ... --ros-args --params-file F` reads).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "stereoloop/matcher.h"

namespace stereoloop::experiments {

// The file's text:
//   NODE:
//     ros__parameters:
//       NAME: VALUE
// with integers without a decimal point, doubles always with one (15.0: ROS 2 refuses an integer
// for a parameter declared double) and booleans as true/false; `comment` lines first, as "# ...".
std::string Ros2ParameterYaml(const std::string& node, const std::vector<RosParameter>& params,
                              const std::vector<std::string>& comment = {});

// Ros2ParameterYaml written atomically.
void WriteRos2ParameterFile(const std::filesystem::path& path, const std::string& node,
                            const std::vector<RosParameter>& params,
                            const std::vector<std::string>& comment = {});

}  // namespace stereoloop::experiments
