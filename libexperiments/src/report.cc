#include "stereoloop/experiments/report.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include "stereoloop/experiments/csv.h"
#include "stereoloop/experiments/plot.h"
#include "stereoloop/io.h"
#include "stereoloop/metric.h"
#include "stereoloop/registry.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Differences smaller than this are ties (win rates count strict improvements only).
constexpr double kTie = 1e-9;

std::optional<Json> ReadRecord(const fs::path& jobs_dir, const Json& job) {
  const fs::path path = jobs_dir / (job.at("id").get<std::string>() + ".json");
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  try {
    Json record = Json::parse(std::string(std::istreambuf_iterator<char>(in), {}));
    if (record.at("inputs") != job.at("inputs")) return std::nullopt;
    return record;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// The value of `metric` in an EvaluateAll object, NaN when missing or undefined.
double MetricOf(const Json& evaluation, const std::string& metric) {
  if (!evaluation.is_object() || !evaluation.contains("metrics")) return kNaN;
  const Json& m = evaluation.at("metrics");
  if (!m.contains(metric) || !m.at(metric).is_number()) return kNaN;
  return m.at(metric).get<double>();
}

std::string SceneOf(const Json& r) { return r.at("inputs").at("scene").at("label"); }
std::string MatcherOf(const Json& r) { return r.at("inputs").at("matcher").at("label"); }
std::string ActuatorsOf(const Json& r) { return r.at("inputs").at("actuators").at("label"); }

struct Group {
  std::string matcher, actuators, objective, controller;
  std::vector<double> gt, vs_opencv, vs_ros, gap, evaluations, seconds;
  int wins_opencv = 0, compared_opencv = 0, wins_ros = 0, compared_ros = 0;
  // Denser than OpenCV's default (gt-density) without more outliers (gt-err-2), on scenes where
  // both are measured for the pick and the default.
  int denser_opencv = 0, compared_density = 0;
  int jobs = 0, failed = 0;
  std::map<std::string, std::vector<double>> per_scene;
  std::vector<std::vector<double>> curves;  // GT at the incumbent, per evaluation.
};

double Mean(const std::vector<double>& v) {
  double sum = 0.0;
  int n = 0;
  for (const double x : v) {
    if (std::isfinite(x)) sum += x, ++n;
  }
  return n == 0 ? kNaN : sum / n;
}

double Median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string Cell(double v) { return std::isfinite(v) ? FormatNumber(v) : ""; }

std::string Md(double v, int decimals = 2) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string Percent(int wins, int n) {
  if (n == 0) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f %% (%d/%d)", 100.0 * wins / n, wins, n);
  return buf;
}

// GT at the incumbent (lowest cost so far) after each measured evaluation of a trace table.
std::vector<double> IncumbentCurve(const Json& trace, const std::string& metric) {
  std::vector<double> curve;
  if (!trace.is_object()) return curve;
  const auto& columns = trace.at("columns");
  const auto find = [&](const std::string& name) -> int {
    for (std::size_t i = 0; i < columns.size(); ++i) {
      if (columns[i] == name) return static_cast<int>(i);
    }
    return -1;
  };
  const int cost_col = find("cost"), gt_col = find(metric);
  if (cost_col < 0 || gt_col < 0) return curve;
  double best = std::numeric_limits<double>::infinity(), at_best = kNaN;
  for (const auto& row : trace.at("rows")) {
    const double cost = row[cost_col].is_number() ? row[cost_col].get<double>() : kNaN;
    if (cost < best) {
      best = cost;
      at_best = row[gt_col].is_number() ? row[gt_col].get<double>() : kNaN;
    }
    curve.push_back(at_best);
  }
  return curve;
}

}  // namespace

ReportStats WriteReport(const Json& matrix, const fs::path& jobs_dir, const fs::path& out_dir,
                        const ReportOptions& options) {
  ReportStats stats;
  const std::string metric = matrix.at("report_metric");
  const Direction direction = MetricRegistry::Instance().Create(metric)->Info().direction;
  // Positive = the first argument is better.
  const auto better_by = [&](double a, double b) {
    return direction == Direction::kMinimize ? b - a : a - b;
  };

  std::vector<Json> records;
  for (const auto& job : matrix.at("jobs")) {
    ++stats.jobs;
    auto record = ReadRecord(jobs_dir, job);
    if (!record) continue;
    ++stats.present;
    if (record->value("status", "") != "ok") ++stats.failed;
    records.push_back(std::move(*record));
  }

  // Baselines by (scene, matcher), oracles by (scene, matcher, actuators).
  std::map<std::pair<std::string, std::string>, const Json*> baselines;
  std::map<std::string, const Json*> oracles;
  for (const auto& r : records) {
    if (r.value("status", "") != "ok") continue;
    if (r.at("kind") == "baseline") baselines[{SceneOf(r), MatcherOf(r)}] = &r;
    if (r.at("kind") == "oracle")
      oracles[SceneOf(r) + "\n" + MatcherOf(r) + "\n" + ActuatorsOf(r)] = &r;
  }
  const auto baseline_metric = [&](const Json& r, const char* which, const std::string& name) {
    const auto it = baselines.find({SceneOf(r), MatcherOf(r)});
    if (it == baselines.end() || !it->second->at("baselines").contains(which)) return kNaN;
    return MetricOf(it->second->at("baselines").at(which), name);
  };
  const auto baseline_value = [&](const Json& r, const char* which) {
    return baseline_metric(r, which, metric);
  };
  const auto oracle_record = [&](const Json& r) -> const Json* {
    const auto it = oracles.find(SceneOf(r) + "\n" + MatcherOf(r) + "\n" + ActuatorsOf(r));
    return it == oracles.end() ? nullptr : it->second;
  };

  // Baseline and oracle series are named per matcher (and the oracle per actuator set) when the
  // experiment has several, so that each is compared with its own.
  std::set<std::string> record_matchers, record_actuators;
  for (const auto& r : records) {
    if (r.value("status", "") != "ok") continue;
    record_matchers.insert(MatcherOf(r));
    if (r.at("kind") != "baseline") record_actuators.insert(ActuatorsOf(r));
  }
  const auto series_name = [&](const std::string& base, const Json& r, bool with_actuators) {
    std::vector<std::string> parts;
    if (with_actuators && record_actuators.size() > 1) parts.push_back(ActuatorsOf(r));
    if (record_matchers.size() > 1) parts.push_back(MatcherOf(r));
    std::string name = base;
    for (std::size_t i = 0; i < parts.size(); ++i) name += (i == 0 ? " (" : ", ") + parts[i];
    return parts.empty() ? name : name + ")";
  };

  // ---- results.jsonl and the groups --------------------------------------------------------
  std::string jsonl;
  std::vector<Group> groups;
  std::map<std::string, std::size_t> group_index;
  std::map<std::string, std::map<std::string, std::vector<double>>> baseline_series;
  for (const auto& r : records) {
    Json line = r;
    line.erase("trace");
    line.erase("grid");
    const bool ok = r.value("status", "") == "ok";
    if (r.at("kind") == "baseline" && ok) {
      for (const auto& [name, evaluation] : r.at("baselines").items()) {
        baseline_series[series_name(name, r, false)][SceneOf(r)].push_back(
            MetricOf(evaluation, metric));
      }
    } else if (r.at("kind") == "oracle" && ok) {
      line["gt"] = MetricOf(r.at("best"), metric);
      baseline_series[series_name("oracle", r, true)][SceneOf(r)].push_back(
          MetricOf(r.at("best"), metric));
    } else if (r.at("kind") == "loop") {
      const Json& in = r.at("inputs");
      const std::string key = MatcherOf(r) + "\n" + ActuatorsOf(r) + "\n" +
                              in.at("objective").at("label").get<std::string>() + "\n" +
                              in.at("controller").at("label").get<std::string>();
      auto [it, fresh] = group_index.emplace(key, groups.size());
      if (fresh) {
        Group g;
        g.matcher = MatcherOf(r);
        g.actuators = ActuatorsOf(r);
        g.objective = in.at("objective").at("label").get<std::string>();
        g.controller = in.at("controller").at("label").get<std::string>();
        groups.push_back(std::move(g));
      }
      Group& g = groups[it->second];
      ++g.jobs;
      if (!ok) {
        ++g.failed;
      } else {
        const double gt = r.at("best").is_null() ? kNaN : MetricOf(r.at("best"), metric);
        const double opencv = baseline_value(r, "opencv-default");
        const double ros = baseline_value(r, "ros-default");
        const Json* oracle = oracle_record(r);
        const double oracle_gt = oracle ? MetricOf(oracle->at("best"), metric) : kNaN;
        Json vs = Json::object();
        if (std::isfinite(opencv)) {
          vs["opencv-default"] = {
              {"value", opencv},
              {"improvement", std::isfinite(gt) ? Json(better_by(gt, opencv)) : Json(nullptr)}};
        }
        if (std::isfinite(ros)) {
          vs["ros-default"] = {
              {"value", ros},
              {"improvement", std::isfinite(gt) ? Json(better_by(gt, ros)) : Json(nullptr)}};
        }
        line["gt"] = std::isfinite(gt) ? Json(gt) : Json(nullptr);
        line["vs_default"] = vs;
        line["oracle"] = std::isfinite(oracle_gt) ? Json(oracle_gt) : Json(nullptr);
        line["gap_to_oracle"] = std::isfinite(gt) && std::isfinite(oracle_gt)
                                    ? Json(better_by(oracle_gt, gt))
                                    : Json(nullptr);
        g.gt.push_back(gt);
        g.per_scene[SceneOf(r)].push_back(gt);
        if (std::isfinite(opencv)) {
          ++g.compared_opencv;
          const double d = std::isfinite(gt) ? better_by(gt, opencv) : -1.0;
          if (d > kTie) ++g.wins_opencv;
          g.vs_opencv.push_back(std::isfinite(gt) ? d : kNaN);
        }
        if (!r.at("best").is_null()) {
          const double density = MetricOf(r.at("best"), "gt-density");
          const double outliers = MetricOf(r.at("best"), "gt-err-2");
          const double default_density = baseline_metric(r, "opencv-default", "gt-density");
          const double default_outliers = baseline_metric(r, "opencv-default", "gt-err-2");
          if (std::isfinite(density) && std::isfinite(outliers) && std::isfinite(default_density) &&
              std::isfinite(default_outliers)) {
            ++g.compared_density;
            if (density > default_density && outliers <= default_outliers) ++g.denser_opencv;
          }
        }
        if (std::isfinite(ros)) {
          ++g.compared_ros;
          const double d = std::isfinite(gt) ? better_by(gt, ros) : -1.0;
          if (d > kTie) ++g.wins_ros;
          g.vs_ros.push_back(std::isfinite(gt) ? d : kNaN);
        }
        if (std::isfinite(gt) && std::isfinite(oracle_gt))
          g.gap.push_back(better_by(oracle_gt, gt));
        g.evaluations.push_back(r.value("evaluations", 0));
        g.seconds.push_back(r.value("wall_seconds", 0.0));
        g.curves.push_back(IncumbentCurve(r.value("trace", Json()), metric));
      }
    }
    jsonl += line.dump() + "\n";
  }
  WriteTextAtomically(out_dir / "results.jsonl", jsonl);
  stats.written.push_back("results.jsonl");

  // "controller / objective", with the actuator set and matcher when the experiment has several.
  std::set<std::string> all_actuators, all_matchers;
  for (const auto& g : groups) all_actuators.insert(g.actuators), all_matchers.insert(g.matcher);
  const auto group_label = [&](const Group& g) {
    std::string label = g.controller + " / " + g.objective;
    if (all_actuators.size() > 1) label += " / " + g.actuators;
    if (all_matchers.size() > 1) label += " / " + g.matcher;
    return label;
  };

  // ---- summary.csv ---------------------------------------------------------------------------
  std::string csv =
      CsvRow({"matcher", "actuators", "objective", "controller", "jobs", "failed", "metric", "mean",
              "median", "win_rate_vs_opencv", "win_rate_vs_ros", "mean_improvement_vs_opencv",
              "mean_improvement_vs_ros", "mean_gap_to_oracle", "mean_evaluations",
              "mean_wall_seconds", "denser_no_more_outliers_vs_opencv"});
  const auto rate = [](int wins, int n) { return n == 0 ? kNaN : static_cast<double>(wins) / n; };
  for (const auto& g : groups) {
    csv += CsvRow({g.matcher, g.actuators, g.objective, g.controller, std::to_string(g.jobs),
                   std::to_string(g.failed), metric, Cell(Mean(g.gt)), Cell(Median(g.gt)),
                   Cell(rate(g.wins_opencv, g.compared_opencv)),
                   Cell(rate(g.wins_ros, g.compared_ros)), Cell(Mean(g.vs_opencv)),
                   Cell(Mean(g.vs_ros)), Cell(Mean(g.gap)), Cell(Mean(g.evaluations)),
                   Cell(Mean(g.seconds)), Cell(rate(g.denser_opencv, g.compared_density))});
  }
  for (const auto& [name, per_scene] : baseline_series) {
    std::vector<double> all;
    for (const auto& [scene, values] : per_scene)
      all.insert(all.end(), values.begin(), values.end());
    csv += CsvRow({"", "", "", name, std::to_string(all.size()), "0", metric, Cell(Mean(all)),
                   Cell(Median(all)), "", "", "", "", "", "", "", ""});
  }
  WriteTextAtomically(out_dir / "summary.csv", csv);
  stats.written.push_back("summary.csv");

  // ---- summary.md ----------------------------------------------------------------------------
  const std::string better = direction == Direction::kMinimize ? "lower" : "higher";
  std::string md = "# " + matrix.at("name").get<std::string>() + "\n\n";
  md += "Experiment file `" + matrix.at("file").get<std::string>() + "`; ground-truth metric `" +
        metric + "` (" + better + " is better) at each job's best point. " +
        std::to_string(stats.present) + " of " + std::to_string(stats.jobs) + " jobs have a " +
        "record" + (stats.failed > 0 ? ", " + std::to_string(stats.failed) + " failed" : "") +
        ".\n\n";
  md +=
      "## Per controller and objective\n\n"
      "Win rate: share of jobs whose " +
      metric + " is strictly " + better + " than the " +
      "default's on the same scene. Improvement: how much better than the default (positive " +
      "= better). Gap to oracle: how much worse than the GT oracle's best over the same search " +
      "space (0 = as good). Denser: share of jobs whose pick has more gt-density than "
      "OpenCV's default without a higher gt-err-2 (more of the image filled, no more "
      "outliers).\n\n"
      "| matcher | actuators | objective | controller | jobs | mean | median | win vs OpenCV "
      "| win vs ROS | impr. vs OpenCV | gap to oracle | denser vs OpenCV | evaluations "
      "| time [s] |\n"
      "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& g : groups) {
    md += "| " + g.matcher + " | " + g.actuators + " | " + g.objective + " | " + g.controller +
          " | " + std::to_string(g.jobs) +
          (g.failed ? " (" + std::to_string(g.failed) + " failed)" : "") + " | " + Md(Mean(g.gt)) +
          " | " + Md(Median(g.gt)) + " | " + Percent(g.wins_opencv, g.compared_opencv) + " | " +
          Percent(g.wins_ros, g.compared_ros) + " | " + Md(Mean(g.vs_opencv)) + " | " +
          Md(Mean(g.gap)) + " | " + Percent(g.denser_opencv, g.compared_density) + " | " +
          Md(Mean(g.evaluations), 1) + " | " + Md(Mean(g.seconds), 2) + " |\n";
  }
  md += "\n## Baselines\n\n| baseline | scenes | mean | median |\n|---|---:|---:|---:|\n";
  for (const auto& [name, per_scene] : baseline_series) {
    std::vector<double> all;
    for (const auto& [scene, values] : per_scene)
      all.insert(all.end(), values.begin(), values.end());
    md += "| " + name + " | " + std::to_string(per_scene.size()) + " | " + Md(Mean(all)) + " | " +
          Md(Median(all)) + " |\n";
  }
  md += "\n## Per scene (" + metric + ", mean over seeds and set-ups)\n\n| scene |";
  std::vector<std::string> series_names;
  for (const auto& [name, values] : baseline_series) series_names.push_back(name);
  for (const auto& name : series_names) md += " " + name + " |";
  for (const auto& g : groups) md += " " + group_label(g) + " |";
  md += "\n|---|";
  for (std::size_t i = 0; i < series_names.size() + groups.size(); ++i) md += "---:|";
  md += "\n";
  for (const auto& scene : matrix.at("scenes")) {
    const std::string s = scene.get<std::string>();
    md += "| " + s + " |";
    for (const auto& name : series_names) {
      const auto& per_scene = baseline_series[name];
      const auto it = per_scene.find(s);
      md += " " + (it == per_scene.end() ? std::string("–") : Md(Mean(it->second))) + " |";
    }
    for (const auto& g : groups) {
      const auto it = g.per_scene.find(s);
      md += " " + (it == g.per_scene.end() ? std::string("–") : Md(Mean(it->second))) + " |";
    }
    md += "\n";
  }
  int listed = 0;
  for (const auto& r : records) {
    if (r.value("status", "") == "ok") continue;
    if (listed++ == 0) md += "\n## Failed jobs\n\n";
    if (listed > 20) break;
    md += "- `" + r.at("id").get<std::string>() + "` (" + SceneOf(r) +
          "): " + r.value("error", std::string("?")) + "\n";
  }
  if (stats.present < stats.jobs) {
    md += "\n" + std::to_string(stats.jobs - stats.present) +
          " jobs have no record yet (a shard of the experiment, or an interrupted run: rerun "
          "the same command to finish, or merge the shards with --merge).\n";
  }
  WriteTextAtomically(out_dir / "summary.md", md);
  stats.written.push_back("summary.md");

  if (!options.plots) return stats;

  // ---- plots ---------------------------------------------------------------------------------
  Json data = {{"metric", metric},
               {"direction", direction == Direction::kMinimize ? "minimize" : "maximize"},
               {"title", matrix.at("name")},
               {"scenes", matrix.at("scenes")}};
  Json series = Json::array();
  const auto per_scene_means = [](const std::map<std::string, std::vector<double>>& m) {
    Json out = Json::object();
    for (const auto& [scene, values] : m) {
      const double v = Mean(values);
      out[scene] = std::isfinite(v) ? Json(v) : Json(nullptr);
    }
    return out;
  };
  for (const auto& [name, per_scene] : baseline_series) {
    series.push_back({{"label", name}, {"values", per_scene_means(per_scene)}});
  }
  Json convergence = Json::array();
  for (const auto& g : groups) {
    series.push_back({{"label", group_label(g)}, {"values", per_scene_means(g.per_scene)}});
    std::size_t length = 0;
    for (const auto& c : g.curves) length = std::max(length, c.size());
    Json mean = Json::array();
    for (std::size_t i = 0; i < length; ++i) {
      std::vector<double> at;
      for (const auto& c : g.curves) {
        if (!c.empty()) at.push_back(c[std::min(i, c.size() - 1)]);  // The final pick holds.
      }
      const double v = Mean(at);
      mean.push_back(std::isfinite(v) ? Json(v) : Json(nullptr));
    }
    convergence.push_back({{"label", group_label(g)}, {"curve", mean}});
  }
  Json oracle_panels = Json::array();
  for (const auto& r : records) {
    if (r.at("kind") != "oracle" || r.value("status", "") != "ok") continue;
    Json picks = Json::array();
    for (const auto& l : records) {
      if (l.at("kind") != "loop" || l.value("status", "") != "ok" || l.at("best").is_null()) {
        continue;
      }
      if (oracle_record(l) != &r) continue;
      for (const auto& g : groups) {
        if (g.controller == l.at("inputs").at("controller").at("label") &&
            g.objective == l.at("inputs").at("objective").at("label") &&
            g.actuators == ActuatorsOf(l) && g.matcher == MatcherOf(l)) {
          picks.push_back({{"label", group_label(g)},
                           {"actuators", l.value("best_actuators", Json::object())},
                           {"metrics", l.at("best").at("metrics")}});
        }
      }
    }
    Json defaults = Json::array();
    const auto it = baselines.find({SceneOf(r), MatcherOf(r)});
    if (it != baselines.end()) {
      for (const auto& [name, evaluation] : it->second->at("baselines").items()) {
        if (evaluation.contains("metrics")) {
          defaults.push_back({{"label", name},
                              {"parameters", evaluation.at("parameters")},
                              {"metrics", evaluation.at("metrics")}});
        }
      }
    }
    oracle_panels.push_back({{"title", SceneOf(r) + " | " + MatcherOf(r) + " | " + ActuatorsOf(r)},
                             {"actuators", r.at("inputs").at("actuators").at("list")},
                             {"grid", r.at("grid")},
                             {"best_actuators", r.at("best_actuators")},
                             {"best_metrics", r.at("best").at("metrics")},
                             {"picks", picks},
                             {"defaults", defaults}});
  }
  data["series"] = series;
  data["convergence"] = convergence;
  data["oracles"] = oracle_panels;
  const fs::path data_path = out_dir / "plot_data.json";
  WriteTextAtomically(data_path, data.dump());
  stats.written.push_back("plot_data.json");
  for (const auto& [kind, file] :
       std::vector<std::pair<std::string, std::string>>{{"per_scene", "per_scene.png"},
                                                        {"convergence", "convergence.png"},
                                                        {"io_curves", "io_curves.png"},
                                                        {"pareto", "pareto.png"}}) {
    if ((kind == "io_curves" || kind == "pareto") && oracle_panels.empty()) continue;
    if (kind == "convergence" && convergence.empty()) continue;
    const std::string why = RunPlot("compare_" + kind, data_path, out_dir / file);
    if (why.empty()) {
      stats.written.push_back(file);
    } else {
      stats.warnings.push_back("no " + file + ": " + why);
    }
  }
  return stats;
}

}  // namespace stereoloop::experiments
