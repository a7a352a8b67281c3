#include "report_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace stereoloop::experiments::report {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Differences smaller than this are ties (win rates count strict improvements only).
constexpr double kTie = 1e-9;

std::string OracleKey(const JobRecord& r) {
  return r.labels.scene + "\n" + r.labels.matcher + "\n" + r.labels.actuators;
}

std::string GroupKey(const JobRecord& r) {
  return r.labels.matcher + "\n" + r.labels.actuators + "\n" + r.labels.objective + "\n" +
         r.labels.controller;
}

// The metric at the incumbent (lowest cost so far) after each measured evaluation of a trace.
std::vector<double> IncumbentCurve(const std::optional<EvaluationTable>& trace,
                                   const std::string& metric) {
  std::vector<double> curve;
  if (!trace) return curve;
  const int cost_col = trace->Column("cost"), gt_col = trace->Column(metric);
  if (cost_col < 0 || gt_col < 0) return curve;
  double best = std::numeric_limits<double>::infinity(), at_best = kNaN;
  for (const auto& row : trace->rows) {
    if (row[cost_col] < best) {  // NaN (an undefined cost) never is.
      best = row[cost_col];
      at_best = row[gt_col];
    }
    curve.push_back(at_best);
  }
  return curve;
}

// Adds a finished tuning job to its group.
void AddLoop(const ReportModel& model, const JobRecord& r, Group* g) {
  const LoopComparison c = CompareLoop(model, r);
  g->gt.push_back(c.gt);
  g->per_scene[r.labels.scene].push_back(c.gt);
  // A pick without a value loses against a measured default.
  const auto versus = [&](double def, int* wins, int* compared, std::vector<double>* diffs) {
    if (!std::isfinite(def)) return;
    ++*compared;
    const double d = std::isfinite(c.gt) ? model.BetterBy(c.gt, def) : -1.0;
    if (d > kTie) ++*wins;
    diffs->push_back(std::isfinite(c.gt) ? d : kNaN);
  };
  versus(c.opencv, &g->wins_opencv, &g->compared_opencv, &g->vs_opencv);
  if (r.best) {
    const double density = r.BestMetric("gt-density"), outliers = r.BestMetric("gt-err-2");
    const double default_density = model.DefaultMetric(r, "opencv-default", "gt-density");
    const double default_outliers = model.DefaultMetric(r, "opencv-default", "gt-err-2");
    if (std::isfinite(density) && std::isfinite(outliers) && std::isfinite(default_density) &&
        std::isfinite(default_outliers)) {
      ++g->compared_density;
      if (density > default_density && outliers <= default_outliers) ++g->denser_opencv;
    }
  }
  versus(c.ros, &g->wins_ros, &g->compared_ros, &g->vs_ros);
  if (std::isfinite(c.gt) && std::isfinite(c.oracle))
    g->gap.push_back(model.BetterBy(c.oracle, c.gt));
  g->evaluations.push_back(static_cast<double>(r.evaluations.value_or(0)));
  g->seconds.push_back(r.wall_seconds);
  g->curves.push_back(IncumbentCurve(r.trace, model.metric));
}

void AddSeries(const ReportModel& model, const JobRecord& r, Grouping* grouping) {
  const std::string& scene = r.labels.scene;
  if (r.kind == JobKind::kBaseline) {
    for (const auto& [name, evaluation] : *r.baselines) {
      Series& series = grouping->series[model.SeriesName(name, r, false)];
      series.kind = SummaryRowKind::kBaseline;
      series.per_scene[scene].push_back(evaluation.metrics.Get(model.metric));
    }
  } else if (r.kind == JobKind::kOracle) {
    Series& series = grouping->series[model.SeriesName("oracle", r, true)];
    series.kind = SummaryRowKind::kOracle;
    series.per_scene[scene].push_back(r.BestMetric(model.metric));
  }
}

}  // namespace

double ReportModel::BetterBy(double a, double b) const {
  return direction == Direction::kMinimize ? b - a : a - b;
}

const JobRecord* ReportModel::BaselineOf(const JobRecord& r) const {
  const auto it = baselines.find({r.labels.scene, r.labels.matcher});
  return it == baselines.end() ? nullptr : &records[it->second];
}

const JobRecord* ReportModel::OracleOf(const JobRecord& r) const {
  const auto it = oracles.find(OracleKey(r));
  return it == oracles.end() ? nullptr : &records[it->second];
}

double ReportModel::DefaultMetric(const JobRecord& r, const std::string& which,
                                  const std::string& metric_name) const {
  const JobRecord* baseline = BaselineOf(r);
  const EvaluationRecord* evaluation = baseline ? baseline->Baseline(which) : nullptr;
  return evaluation ? evaluation->metrics.Get(metric_name) : kNaN;
}

std::string ReportModel::SeriesName(const std::string& base, const JobRecord& r,
                                    bool with_actuators) const {
  std::vector<std::string> parts;
  if (with_actuators && actuator_sets.size() > 1) parts.push_back(r.labels.actuators);
  if (matchers.size() > 1) parts.push_back(r.labels.matcher);
  std::string name = base;
  for (std::size_t i = 0; i < parts.size(); ++i) name += (i == 0 ? " (" : ", ") + parts[i];
  return parts.empty() ? name : name + ")";
}

ReportModel MakeReportModel(std::vector<JobRecord> records, std::string metric,
                            Direction direction) {
  ReportModel model;
  model.metric = std::move(metric);
  model.direction = direction;
  model.records = std::move(records);
  for (std::size_t i = 0; i < model.records.size(); ++i) {
    const JobRecord& r = model.records[i];
    if (!r.ok) continue;
    if (r.kind == JobKind::kBaseline) model.baselines[{r.labels.scene, r.labels.matcher}] = i;
    if (r.kind == JobKind::kOracle) model.oracles[OracleKey(r)] = i;
    model.matchers.insert(r.labels.matcher);
    if (r.kind != JobKind::kBaseline) model.actuator_sets.insert(r.labels.actuators);
  }
  return model;
}

LoopComparison CompareLoop(const ReportModel& model, const JobRecord& loop) {
  const JobRecord* oracle = model.OracleOf(loop);
  return {loop.BestMetric(model.metric), model.DefaultMetric(loop, "opencv-default", model.metric),
          model.DefaultMetric(loop, "ros-default", model.metric),
          oracle ? oracle->BestMetric(model.metric) : kNaN};
}

Grouping GroupRecords(const ReportModel& model) {
  Grouping grouping;
  std::map<std::string, std::size_t> index;
  for (const JobRecord& r : model.records) {
    if (r.kind != JobKind::kLoop) {
      if (r.ok) AddSeries(model, r, &grouping);
      continue;
    }
    const auto [it, fresh] = index.emplace(GroupKey(r), grouping.groups.size());
    if (fresh) {
      Group g;
      g.matcher = r.labels.matcher;
      g.actuators = r.labels.actuators;
      g.objective = r.labels.objective;
      g.controller = r.labels.controller;
      grouping.groups.push_back(std::move(g));
      grouping.actuator_sets.insert(r.labels.actuators);
      grouping.matchers.insert(r.labels.matcher);
    }
    Group& g = grouping.groups[it->second];
    ++g.jobs;
    if (r.ok) {
      AddLoop(model, r, &g);
    } else {
      ++g.failed;
    }
  }
  return grouping;
}

std::string GroupLabel(const Grouping& grouping, const Group& group) {
  std::string label = group.controller + " / " + group.objective;
  if (grouping.actuator_sets.size() > 1) label += " / " + group.actuators;
  if (grouping.matchers.size() > 1) label += " / " + group.matcher;
  return label;
}

double Mean(const std::vector<double>& values) {
  double sum = 0.0;
  int n = 0;
  for (const double x : values) {
    if (std::isfinite(x)) sum += x, ++n;
  }
  return n == 0 ? kNaN : sum / n;
}

double Median(std::vector<double> values) {
  values.erase(
      std::remove_if(values.begin(), values.end(), [](double x) { return !std::isfinite(x); }),
      values.end());
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

std::vector<double> AllValues(const PerScene& per_scene) {
  std::vector<double> all;
  for (const auto& [scene, values] : per_scene) all.insert(all.end(), values.begin(), values.end());
  return all;
}

}  // namespace stereoloop::experiments::report
