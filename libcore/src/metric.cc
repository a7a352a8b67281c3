#include "stereoloop/metric.h"

namespace stereoloop {

bool Metric::Applicable(const Observation& observation, std::string* why) const {
  if (Info().needs_ground_truth && !observation.has_ground_truth()) {
    if (why) *why = "needs ground truth, and this scene has none";
    return false;
  }
  return true;
}

std::optional<MaskedSums> Metric::Decompose(const Observation& observation) const {
  (void)observation;
  return std::nullopt;
}

}  // namespace stereoloop
