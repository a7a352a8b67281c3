#include "stereoloop/experiments/match_output.h"

#include <chrono>
#include <cstdio>
#include <iostream>

#include "stereoloop/experiments/json_output.h"
#include "stereoloop/io.h"
#include "stereoloop/confidence_model.h"
#include "stereoloop/observation.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

// The colour map spans the matcher's search range when it has one, so runs compare visually.
std::pair<double, double> ColourRange(const ParameterSpec& spec, const ParameterSet& values) {
  if (spec.Find("minDisparity") && spec.Find("numDisparities")) {
    const double lo = values.at("minDisparity");
    return {lo, lo + values.at("numDisparities") - 1.0};
  }
  return {0.0, 0.0};
}

}  // namespace

MatchOutput RunAndWriteMatch(const Scene& scene, Matcher& matcher, const std::string& matcher_name,
                             const ParameterSet& parameters,
                             const std::vector<SelectedMetric>& metrics, const fs::path& out_dir) {
  const StereoPair& pair = scene.pair;
  const ParameterSpec& spec = matcher.Spec();
  MatchOutput output;

  std::vector<std::string> names;
  for (const auto& m : metrics) names.push_back(m.name);
  EnableCostRightViewFor(matcher, names);
  const auto start = std::chrono::steady_clock::now();
  Disparity disparity = matcher.Compute(pair, parameters);
  output.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  disparity.roi = scene.roi;
  output.valid_pixels = disparity.ValidCount();
  const Observation observation(pair, disparity, scene.horopter,
                                MatchSource{&matcher, parameters});

  Json metric_json = Json::object();
  Json undefined_json = Json::object();
  for (const auto& m : metrics) {
    output.values.emplace_back(&m, m.metric->Evaluate(observation));
    AddMetricJson(m.name, output.values.back().second, &metric_json, &undefined_json);
  }

  const auto path = [&](const char* name) {
    output.written.push_back(name);
    return out_dir / name;
  };
  WriteDisparityPfm(path("disparity.pfm"), disparity);
  const int clipped = WriteDisparityPng16(path("disparity.png"), disparity);
  if (clipped > 0) {
    std::cerr << "note: disparity.png: " << clipped
              << " valid disparities <= 0 or >= 256 px cannot be stored as 256*d in 16 bits and "
                 "were written as 0 (none) or clamped; disparity.pfm has them exactly\n";
  }
  const auto [cmin, cmax] = ColourRange(spec, parameters);
  WriteDisparityColor(path("disparity_color.png"), disparity, cmin, cmax);
  // The paper's depth segmentation I_th (Fig. 6): 255 where a valid disparity lies in the
  // horopter (every valid pixel when there is none).
  WriteImageAtomically(path("segmentation.png"), observation.HoropterMask());
  // The learned confidence, 8-bit: 255 * P(|d - gt| <= 2 px), 0 where invalid.
  std::string why;
  if (ConfidenceApplicable(observation, &why)) {
    const ConfidenceMap& confidence = observation.Confidence();
    cv::Mat png;
    confidence.probability.convertTo(png, CV_8U, 255.0);
    WriteImageAtomically(path("confidence.png"), png);
    output.confidence_model = confidence.model;
    output.confidence_note =
        confidence.inputs == FeatureInputs::kDisparityAndCosts
            ? "disparity and matching-cost features"
            : (disparity.best_cost.empty()
                   ? "disparity-only features: " + matcher_name + " exposes no matching costs"
                   : std::string("disparity-only features: no cost model for this family"));
  }
  if (observation.has_camera()) {
    output.cloud_points = WritePly(path("cloud.ply"), observation, scene.horopter_from_flags);
  } else {
    std::cerr << "note: no cloud.ply: scene '" << pair.name
              << "' has no camera model (give --calib with --left/--right)\n";
  }

  Json result = {
      {"scene", pair.name},
      {"matcher", matcher_name},
      {"parameters", ParametersJson(spec, parameters)},
      {"horopter", HoropterJson(scene)},
      {"roi", RoiJson(scene.roi)},
      {"image_size", {pair.size().width, pair.size().height}},
      {"metrics", metric_json},
      {"undefined", undefined_json},
      {"seconds", output.seconds},
      {"valid_pixels", output.valid_pixels},
  };
  if (output.cloud_points >= 0) result["cloud_points"] = output.cloud_points;
  // Which model the confidence metrics used: the disparity-only one for a matcher that exposes no
  // costs, the cost model for fast-bm.
  if (!output.confidence_model.empty()) {
    result["confidence_model"] = {{"file", output.confidence_model},
                                  {"note", output.confidence_note}};
  }
  WriteTextAtomically(path("metrics.json"), DumpJson(result));
  return output;
}

void PrintMetricLines(std::ostream& out, const MatchOutput& output) {
  char line[160];
  for (const auto& [m, value] : output.values) {
    const std::string reason = NonNumberReason(value);
    if (reason.empty()) {
      std::snprintf(line, sizeof line, "  %-18s %12.6g %-8s (%s)\n", m->name.c_str(), value.value,
                    m->info.unit.c_str(), DirectionName(m->info.direction));
    } else {
      std::snprintf(line, sizeof line, "  %-18s    undefined (%s)\n", m->name.c_str(),
                    reason.c_str());
    }
    out << line;
  }
}

}  // namespace stereoloop::experiments
