#include "stereoloop/matcher.h"

#include <algorithm>

#include "stereoloop/error.h"

namespace stereoloop {

std::unique_ptr<DecisionBatch> Matcher::DecideBatch(const StereoPair& pair,
                                                    const std::vector<ParameterSet>& points) {
  (void)pair;
  (void)points;
  throw InvalidArgument(
      "this matcher has no batch decisions (Matcher::DecisionParameters() is empty): compute "
      "the points one by one");
}

ParameterSet Matcher::Undecided(const ParameterSet& params) const {
  (void)params;
  throw InvalidArgument(
      "this matcher has no batch decisions (Matcher::DecisionParameters() is empty), so it has "
      "no undecided map");
}

std::vector<ParameterSet> CompleteBatchPoints(const Matcher& matcher, cv::Size size,
                                              const std::vector<ParameterSet>& points) {
  if (points.empty()) throw InvalidArgument("a batch of decisions needs at least one point");
  const ParameterSpec& spec = matcher.Spec();
  const std::vector<std::string> decisions = matcher.DecisionParameters();
  auto is_decision = [&decisions](const std::string& name) {
    return std::find(decisions.begin(), decisions.end(), name) != decisions.end();
  };
  std::vector<ParameterSet> out;
  out.reserve(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    ParameterSet p = spec.Complete(points[k]);
    try {
      spec.CheckValid(p, size);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument("point " + std::to_string(k) + " of the batch: " + e.what());
    }
    if (!out.empty()) {
      // Both are complete: the same names in the same order.
      for (auto a = p.begin(), b = out.front().begin(); a != p.end(); ++a, ++b) {
        if (a->second != b->second && !is_decision(a->first)) {
          throw InvalidArgument("point " + std::to_string(k) + " of the batch has " + a->first +
                                " = " + spec.Get(a->first).Format(a->second) + " and point 0 has " +
                                spec.Get(a->first).Format(b->second) +
                                ": the points of one batch may differ only in the decision "
                                "parameters");
        }
      }
    }
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace stereoloop
