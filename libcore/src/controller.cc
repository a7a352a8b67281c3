#include "stereoloop/controller.h"

#include <algorithm>
#include <cmath>

#include "stereoloop/controller_options.h"
#include "stereoloop/error.h"

namespace stereoloop {

bool Controller::IsValid(const Plant&, std::string*) const { return true; }

std::vector<double> Controller::Start(const Plant&, const std::vector<double>&) {
  throw InvalidArgument("this controller has no online mode; use one that supports "
                        "frame-by-frame adaptation (es)");
}

std::vector<double> Controller::Step(double) {
  throw InvalidArgument("this controller has no online mode; use one that supports "
                        "frame-by-frame adaptation (es)");
}

void Controller::StartFrames(const Plant& plant) {
  (void)plant;
  throw InvalidArgument("this controller does not search each frame (SearchesEachFrame() is false)");
}

std::optional<Evaluation> Controller::AdaptFrame(Plant& plant, const std::vector<double>& x) {
  (void)plant;
  (void)x;
  throw InvalidArgument("this controller does not search each frame (SearchesEachFrame() is false)");
}

int Controller::FrameEvaluations(const Plant& plant) const {
  (void)plant;
  return 1;
}

bool ResolveStart(const Plant& plant, const MinimizeOptions& options, std::vector<double>* x0,
                  std::string* why) {
  *x0 = options.x0.empty() ? plant.DefaultPoint() : options.x0;
  if (static_cast<int>(x0->size()) != plant.dimension()) {
    *why = "x0 has " + std::to_string(x0->size()) + " coordinates; the plant has " +
           std::to_string(plant.dimension()) + " actuators";
    return false;
  }
  for (double v : *x0) {
    if (!std::isfinite(v)) {
      *why = "x0 is not finite";
      return false;
    }
  }
  return true;
}

Summary RunController(Controller& controller, Plant& plant, const MinimizeOptions& options) {
  const double measuring_before = plant.measuring_seconds();
  Summary summary = controller.Minimize(plant, options);
  summary.measuring_seconds = plant.measuring_seconds() - measuring_before;
  summary.controller_seconds = std::max(0.0, summary.wall_seconds - summary.measuring_seconds);
  return summary;
}

std::map<std::string, std::string> ParseOptionList(const std::vector<std::string>& items) {
  std::map<std::string, std::string> out;
  for (const auto& item : items) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) {
      throw InvalidArgument("--option '" + item + "': expected KEY=VALUE");
    }
    const std::string key = item.substr(0, eq);
    if (!out.emplace(key, item.substr(eq + 1)).second) {
      throw InvalidArgument("--option " + key + " is given twice");
    }
  }
  return out;
}

double ParseOptionDouble(const std::string& controller, const std::string& key,
                         const std::string& value) {
  double v = 0.0;
  if (!option_internal::Parse(value, &v)) {
    throw InvalidArgument(controller + " option " + key + " = '" + value +
                          "': " + option_internal::Malformed(&v));
  }
  return v;
}

int ParseOptionInt(const std::string& controller, const std::string& key,
                   const std::string& value) {
  int v = 0;
  if (!option_internal::Parse(value, &v)) {
    throw InvalidArgument(controller + " option " + key + " = '" + value +
                          "': " + option_internal::Malformed(&v));
  }
  return v;
}

bool ParseOptionBool(const std::string& controller, const std::string& key,
                     const std::string& value) {
  bool v = false;
  if (!option_internal::Parse(value, &v)) {
    throw InvalidArgument(controller + " option " + key + " = '" + value +
                          "': " + option_internal::Malformed(&v));
  }
  return v;
}

}  // namespace stereoloop
