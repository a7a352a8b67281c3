// JSON pieces shared by the subcommands' result files.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "stereoloop/experiments/scene_options.h"
#include "stereoloop/loop.h"
#include "stereoloop/metric.h"
#include "stereoloop/parameter.h"

namespace stereoloop::experiments {

// Keys keep their insertion order, so result files read in the order they are written.
using Json = nlohmann::ordered_json;

// {name: value} in the spec's order; integral kinds as JSON integers, choices by their code.
Json ParametersJson(const ParameterSpec& spec, const ParameterSet& values);
// A parameter value as a JSON number (integer for integral kinds).
Json ParameterValueJson(const Parameter& parameter, double value);
// null, or {"dmin_px", "dmax_px", "zmin_m", "zmax_m" (null unless given in metres), "source"}.
Json HoropterJson(const Scene& scene);
// [x, y, w, h].
Json RoiJson(const cv::Rect& roi);
// Sets metrics[name] to the value, or to null with undefined[name] = the reason (the undefined
// reason, or "+inf" / "-inf" / "nan" for a non-finite value).
void AddMetricJson(const std::string& name, const MetricValue& value, Json* metrics,
                   Json* undefined);
// Pretty-printed with a trailing newline.
std::string DumpJson(const Json& json);

// The loop's set-up for result files, one flat object: controller, controller_options,
// actuators [{name, lo, hi, step}], objective (canonical expression), constraints, penalty_weight,
// objective_source, objective_note and start_voxel_count (default objective only), and
// recorded_metrics (what each evaluation measures).
Json LoopJson(const Loop& loop, const ParameterSpec& spec);

// A CSV cell for a metric value: the number, or empty when undefined or not finite.
std::string MetricCell(const MetricValue& value);

}  // namespace stereoloop::experiments
