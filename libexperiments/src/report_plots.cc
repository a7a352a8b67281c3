// plot_data.json: the numbers behind per_scene.png, convergence.png, io_curves.png and pareto.png.
#include <algorithm>
#include <cmath>

#include "report_model.h"

namespace stereoloop::experiments::report {

namespace {


Json MetricsJson(const MetricValues& metrics) {
  Json out = Json::object();
  for (const auto& [name, value] : metrics.values) out[name] = value;  // NaN is written as null.
  return out;
}

// {scene: mean} in scene-label order.
Json PerSceneMeans(const PerScene& per_scene) {
  Json out = Json::object();
  for (const auto& [scene, values] : per_scene) out[scene] = NumberOrNull(Mean(values));
  return out;
}

// The mean over a group's jobs of the metric at the incumbent, per evaluation; a job that
// stopped earlier keeps its final pick.
Json MeanCurve(const Group& g) {
  std::size_t length = 0;
  for (const auto& c : g.curves) length = std::max(length, c.size());
  Json mean = Json::array();
  for (std::size_t i = 0; i < length; ++i) {
    std::vector<double> at;
    for (const auto& c : g.curves) {
      if (!c.empty()) at.push_back(c[std::min(i, c.size() - 1)]);
    }
    mean.push_back(NumberOrNull(Mean(at)));
  }
  return mean;
}

// The picks of the finished tuning jobs judged against `oracle`, labelled by their group.
Json Picks(const ReportModel& model, const Grouping& grouping, const JobRecord& oracle) {
  Json picks = Json::array();
  for (const auto& l : model.records) {
    if (l.kind != JobKind::kLoop || !l.ok || !l.best || model.OracleOf(l) != &oracle) continue;
    for (const auto& g : grouping.groups) {
      if (g.controller == l.labels.controller && g.objective == l.labels.objective &&
          g.actuators == l.labels.actuators && g.matcher == l.labels.matcher) {
        picks.push_back({{"label", GroupLabel(grouping, g)},
                         {"actuators", l.best_actuators.value_or(Json::object())},
                         {"metrics", MetricsJson(l.best->metrics)}});
      }
    }
  }
  return picks;
}

// The measured defaults on the oracle's scene and matcher.
Json Defaults(const ReportModel& model, const JobRecord& oracle) {
  Json defaults = Json::array();
  const JobRecord* baseline = model.BaselineOf(oracle);
  if (baseline == nullptr) return defaults;
  for (const auto& [name, evaluation] : *baseline->baselines) {
    if (!evaluation.IsEvaluated()) continue;
    defaults.push_back({{"label", name},
                        {"parameters", evaluation.parameters},
                        {"metrics", MetricsJson(evaluation.metrics)}});
  }
  return defaults;
}

Json OraclePanel(const ReportModel& model, const Grouping& grouping, const JobRecord& r) {
  const JobLabels& l = r.labels;
  return {{"title", l.scene + " | " + l.matcher + " | " + l.actuators},
          {"actuators", l.actuator_list},
          {"grid", r.grid->ToJson()},
          {"best_actuators", *r.best_actuators},
          {"best_metrics", MetricsJson(r.best->metrics)},
          {"picks", Picks(model, grouping, r)},
          {"defaults", Defaults(model, r)}};
}

}  // namespace

Json PlotData(const Json& matrix, const ReportModel& model, const Grouping& grouping) {
  Json data = {{"metric", model.metric},
               {"direction", model.direction == Direction::kMinimize ? "minimize" : "maximize"},
               {"title", matrix.at("name")},
               {"scenes", matrix.at("scenes")}};
  Json series = Json::array();
  for (const auto& [name, s] : grouping.series) {
    series.push_back({{"label", name}, {"values", PerSceneMeans(s.per_scene)}});
  }
  Json convergence = Json::array();
  for (const auto& g : grouping.groups) {
    series.push_back({{"label", GroupLabel(grouping, g)}, {"values", PerSceneMeans(g.per_scene)}});
    convergence.push_back({{"label", GroupLabel(grouping, g)}, {"curve", MeanCurve(g)}});
  }
  Json oracles = Json::array();
  for (const auto& r : model.records) {
    if (r.kind == JobKind::kOracle && r.ok) oracles.push_back(OraclePanel(model, grouping, r));
  }
  data["series"] = series;
  data["convergence"] = convergence;
  data["oracles"] = oracles;
  return data;
}

}  // namespace stereoloop::experiments::report
