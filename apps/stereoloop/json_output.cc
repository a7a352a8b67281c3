#include "json_output.h"

#include <cmath>

#include "stereoloop/metric_selection.h"

namespace stereoloop::cli {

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

}  // namespace stereoloop::cli
