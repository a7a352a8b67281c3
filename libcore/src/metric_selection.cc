#include "stereoloop/metric_selection.h"

#include <algorithm>
#include <cmath>

#include "stereoloop/error.h"
#include "stereoloop/registry.h"

namespace stereoloop {

bool EnableCostRightViewFor(Matcher& matcher, const std::vector<std::string>& metric_names) {
  const bool wanted = std::any_of(metric_names.begin(), metric_names.end(), [](const auto& n) {
    return MetricRegistry::Instance().Create(n)->Info().uses_cost_right_view;
  });
  return wanted && matcher.SetCostRightView(true);
}

std::vector<SelectedMetric> SelectMetrics(const std::vector<std::string>& names,
                                          const StereoPair& pair, const cv::Rect& roi,
                                          const std::optional<Horopter>& horopter,
                                          const Matcher* matcher) {
  Disparity empty;
  empty.value = cv::Mat::zeros(pair.size(), CV_32FC1);
  empty.valid = cv::Mat::zeros(pair.size(), CV_8UC1);
  empty.roi = roi;
  // The probe carries what the matcher's results will carry, so that metrics needing it (the
  // uniqueness margin of a matcher that keeps its costs) are selected.
  if (matcher && matcher->ProvidesUniquenessMargin()) {
    empty.uniqueness_margin = cv::Mat::zeros(pair.size(), CV_32FC1);
  }
  std::optional<MatchSource> source;
  if (matcher) source = MatchSource{matcher, {}};
  const Observation probe(pair, std::move(empty), horopter, source);
  const auto& registry = MetricRegistry::Instance();
  std::vector<SelectedMetric> out;
  if (names.empty()) {
    for (const auto& entry : registry.Entries()) {
      auto metric = entry.factory();
      if (!metric->Applicable(probe, nullptr)) continue;
      out.push_back({entry.name, metric->Info(), std::move(metric)});
    }
    return out;
  }
  for (const auto& name : names) {
    if (std::any_of(out.begin(), out.end(), [&](const auto& m) { return m.name == name; })) {
      continue;
    }
    auto metric = registry.Create(name);
    std::string why;
    if (!metric->Applicable(probe, &why)) {
      throw InvalidArgument("--metric " + name + " cannot be evaluated on scene '" +
                            probe.pair().name + "': " + why);
    }
    out.push_back({name, metric->Info(), std::move(metric)});
  }
  return out;
}

std::vector<SelectedMetric> CloneMetrics(const std::vector<SelectedMetric>& metrics) {
  std::vector<SelectedMetric> out;
  out.reserve(metrics.size());
  for (const auto& m : metrics) {
    out.push_back({m.name, m.info, MetricRegistry::Instance().Create(m.name)});
  }
  return out;
}

const char* DirectionName(Direction direction) {
  return direction == Direction::kMaximize ? "maximize" : "minimize";
}

std::string NonNumberReason(const MetricValue& value) {
  if (!value.defined()) return value.undefined_reason;
  if (std::isnan(value.value)) return "nan";
  if (std::isinf(value.value)) return value.value > 0 ? "+inf" : "-inf";
  return "";
}

}  // namespace stereoloop
