#include "stereoloop/experiments/json_output.h"

#include <cmath>

#include "stereoloop/experiments/csv.h"
#include "stereoloop/metric_selection.h"

namespace stereoloop::experiments {

Json ParameterValueJson(const Parameter& parameter, double value) {
  if (parameter.IsIntegral() && std::isfinite(value)) {
    return static_cast<long long>(std::llround(value));
  }
  return value;
}

Json ParametersJson(const ParameterSpec& spec, const ParameterSet& values) {
  Json out = Json::object();
  for (const auto& p : spec.parameters()) {
    if (const auto it = values.find(p.name); it != values.end()) {
      out[p.name] = ParameterValueJson(p, it->second);
    }
  }
  return out;
}

Json HoropterJson(const Scene& scene) {
  if (!scene.horopter) return nullptr;
  const Horopter& h = *scene.horopter;
  Json out = {{"dmin_px", h.dmin_px}, {"dmax_px", h.dmax_px},
                        {"zmin_m", nullptr},    {"zmax_m", nullptr},
                        {"source", scene.horopter_origin}};
  if (h.zmin_m) out["zmin_m"] = *h.zmin_m;
  if (h.zmax_m) out["zmax_m"] = *h.zmax_m;
  return out;
}

Json RoiJson(const cv::Rect& roi) { return {roi.x, roi.y, roi.width, roi.height}; }

void AddMetricJson(const std::string& name, const MetricValue& value, Json* metrics,
                   Json* undefined) {
  const std::string reason = NonNumberReason(value);
  if (reason.empty()) {
    (*metrics)[name] = value.value;
  } else {
    (*metrics)[name] = nullptr;
    (*undefined)[name] = reason;
  }
}

std::string DumpJson(const Json& json) { return json.dump(2) + "\n"; }

Json LoopJson(const Loop& loop, const ParameterSpec& spec) {
  Json options = Json::object();
  for (const auto& [key, value] : loop.controller_options) options[key] = value;
  Json actuators = Json::array();
  for (const auto& a : loop.actuators) {
    const Parameter& p = spec.Get(a.name);
    actuators.push_back({{"name", a.name},
                         {"lo", ParameterValueJson(p, a.lo)},
                         {"hi", ParameterValueJson(p, a.hi)},
                         {"step", p.LatticeStep()}});
  }
  Json constraints = Json::array();
  for (const auto& c : loop.objective.constraints()) constraints.push_back(c.ToString());
  Json out = {{"controller", loop.controller_name},
              {"controller_options", options},
              {"actuators", actuators},
              {"objective", loop.objective.ToString()},
              {"constraints", constraints},
              {"penalty_weight", loop.objective.penalty_weight()},
              {"objective_source", loop.objective_source}};
  if (!loop.objective_note.empty()) out["objective_note"] = loop.objective_note;
  if (loop.start_voxel_count) out["start_voxel_count"] = *loop.start_voxel_count;
  out["recorded_metrics"] = loop.plant->metric_names();
  return out;
}

std::string MetricCell(const MetricValue& value) {
  return NonNumberReason(value).empty() ? FormatNumber(value.value) : "";
}

}  // namespace stereoloop::experiments
