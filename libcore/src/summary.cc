#include "stereoloop/summary.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace stereoloop {

const char* ToString(TerminationType type) {
  switch (type) {
    case TerminationType::kConvergence: return "CONVERGENCE";
    case TerminationType::kNoConvergence: return "NO_CONVERGENCE";
    case TerminationType::kFailure: return "FAILURE";
    case TerminationType::kUserSuccess: return "USER_SUCCESS";
    case TerminationType::kUserFailure: return "USER_FAILURE";
  }
  return "UNKNOWN";
}

namespace {
std::string Number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
}  // namespace

std::string Summary::BriefReport() const {
  std::ostringstream os;
  os << controller << ": " << ToString(termination) << ", best cost " << Number(best_cost)
     << " after " << evaluations << " evaluations (" << calls << " calls) in "
     << Number(wall_seconds) << " s";
  if (controller_seconds >= 0.0) os << " (" << Number(controller_seconds) << " s in the controller)";
  if (!message.empty()) os << " — " << message;
  return os.str();
}

std::string Summary::FullReport() const {
  std::ostringstream os;
  os << BriefReport() << "\n";
  os << "  best parameters:";
  for (const auto& [name, value] : best_parameters) os << " " << name << "=" << Number(value);
  os << "\n  metrics at the best:";
  for (const auto& [name, value] : best_metrics) {
    os << " " << name << "=" << (value.defined() ? Number(value.value) : "undefined");
  }
  os << "\n  iterations: " << iterations.size() << "\n";
  return os.str();
}

}  // namespace stereoloop
