// stereoloop sweep: metrics over a grid of parameter values, evaluated in parallel on TBB.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "cli_common.h"
#include "run_flags.h"
#include "commands.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/experiments/evaluation_journal.h"
#include "stereoloop/experiments/json_output.h"
#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/metric_selection.h"
#include "stereoloop/experiments/plot.h"
#include "stereoloop/experiments/progress.h"
#include "stereoloop/experiments/run_fingerprint.h"
#include "stereoloop/experiments/scene_options.h"
#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/observation.h"
#include "sweep_grid.h"
#include "stereoloop/experiments/sweep_results.h"

namespace fs = std::filesystem;

namespace stereoloop::cli {

namespace {

struct SweepOptions {
  SceneOptions scene;
  MatcherOptions matcher;
  // --actuator NAME=LO:HI[:STEP], repeatable: the parameters to move; the grid is their
  // cartesian product.
  std::vector<std::string> actuators;
  // --metric NAME, repeatable: the metrics to record; empty = every applicable metric.
  std::vector<std::string> metrics;
  // --out DIR: output folder, created if missing.
  std::string out;
  // --threads N: worker threads, >= 1; 0 = one per hardware thread.
  int threads = 0;
  // --no-plot: skip sweep.png.
  bool no_plot = false;
  // --fresh: ignore (and replace) the journal of an earlier run in --out.
  bool fresh = false;

  bool IsValid(std::string* error) const {
    if (!scene.IsValid(error) || !matcher.IsValid(error)) return false;
    std::string why;
    if (actuators.empty()) {
      why = "give at least one --actuator NAME=LO:HI[:STEP], e.g. uniquenessRatio=0:30:5";
    } else if (out.empty()) {
      why = "--out DIR is required (the folder the results go to)";
    } else if (threads < 0) {
      why = "--threads " + std::to_string(threads) + ": must be >= 1 (or 0 for all cores)";
    }
    for (const auto& a : actuators) {
      if (why.empty()) CheckActuatorSyntax(a, &why);
    }
    if (why.empty()) return true;
    if (error) *error = why;
    return false;
  }
};

// One point's outcome, until SweepResults stores it compactly.
struct PointResult {
  std::vector<MetricValue> values;  // One per metric; empty when the point failed.
  std::string status;               // "ok", "undefined: ..." or "error: ...".
};

// What each worker thread owns: its matcher (not re-entrant) and metric instances.
struct Worker {
  std::unique_ptr<Matcher> matcher;
  std::vector<SelectedMetric> metrics;
};

PointResult EvaluatePoint(Worker& worker, const Scene& scene, const ParameterSet& params) {
  PointResult result;
  std::string why;
  if (!worker.matcher->Spec().Validate(params, scene.pair.size(), &why)) {
    result.status = "error: " + why;
    return result;
  }
  try {
    Disparity disparity = worker.matcher->Compute(scene.pair, params);
    disparity.roi = scene.roi;
    const Observation observation(scene.pair, std::move(disparity), scene.horopter,
                                  MatchSource{worker.matcher.get(), params});
    std::string undefined;
    for (const auto& m : worker.metrics) {
      result.values.push_back(m.metric->Evaluate(observation));
      const std::string reason = NonNumberReason(result.values.back());
      if (!reason.empty()) undefined += (undefined.empty() ? "" : "; ") + m.name + " (" + reason + ")";
    }
    result.status = undefined.empty() ? "ok" : "undefined: " + undefined;
  } catch (const std::exception& e) {
    // A failing point (a rule the spec could not check, an OpenCV error) is a result, not a crash.
    result.values.clear();
    result.status = std::string("error: ") + e.what();
  }
  return result;
}

// The journal of finished points: sweep.journal.jsonl in the output folder.
constexpr const char* kJournalFile = "sweep.journal.jsonl";

EvaluationJournal::Json PointRecord(long index, const std::vector<double>& point,
                                    const PointResult& r) {
  EvaluationJournal::Json values = EvaluationJournal::Json::array();
  for (const MetricValue& v : r.values) values.push_back(MetricValueToJournal(v));
  EvaluationJournal::Json coordinates = EvaluationJournal::Json::array();
  for (double v : point) coordinates.push_back(EvaluationJournal::Number(v));
  return {{"index", index},
          {"point", coordinates},
          {"status", r.status},
          {"values", values}};
}

// A journal record of `grid` with `metric_count` metrics back as a result; false (and nothing
// set) when it is not one: another index range, point or metric count.
bool ReadPointRecord(const EvaluationJournal::Json& record, const SweepGrid& grid,
                     std::size_t metric_count, long* index, PointResult* result) {
  const long i = record.at("index").get<long>();
  if (i < 0 || i >= grid.size()) return false;
  const std::vector<double> point = grid.Point(i);
  const auto& coordinates = record.at("point");
  if (coordinates.size() != point.size()) return false;
  for (std::size_t k = 0; k < point.size(); ++k) {
    if (EvaluationJournal::ToDouble(coordinates[k]) != point[k]) return false;
  }
  PointResult r;
  for (const auto& v : record.at("values")) r.values.push_back(MetricValueFromJournal(v));
  if (!r.values.empty() && r.values.size() != metric_count) return false;
  r.status = record.at("status").get<std::string>();
  *index = i;
  *result = std::move(r);
  return true;
}

bool Better(Direction direction, double a, double b) {
  return direction == Direction::kMaximize ? a > b : a < b;
}

}  // namespace

int RunSweep(int argc, char** argv) {
  SweepOptions options;
  CLI::App app{"Evaluate metrics over the grid of all --actuator values (cartesian product), in "
               "parallel. Writes into --out: sweep.csv (one row per point, in grid order), "
               "sweep.json (inputs and the best point per metric) and sweep.png (each metric "
               "against the first actuator; needs python3 with matplotlib). Each finished point is "
               "appended to sweep.journal.jsonl: a rerun of the same command after a kill "
               "evaluates only the points missing there.",
               "stereoloop sweep"};
  AddSceneFlags(&app, &options.scene);
  AddMatcherFlags(&app, &options.matcher);
  app.add_option("--actuator", options.actuators,
                 "Parameter to sweep NAME=LO:HI[:STEP], repeatable (STEP default: the "
                 "parameter's lattice step)")
      ->allow_extra_args(false);
  app.add_option("--metric", options.metrics,
                 "Metric to record, repeatable (default: every applicable metric)")
      ->allow_extra_args(false);
  app.add_option("--out", options.out, "Output folder (created)");
  app.add_option("--threads", options.threads, "Worker threads (default 0: all cores)");
  app.add_flag("--no-plot", options.no_plot, "Do not draw sweep.png");
  app.add_flag("--fresh", options.fresh,
               "Start over: ignore the sweep.journal.jsonl an earlier run left in --out");
  ParseArguments(app, argc, argv);
  std::string error;
  RequireValid(options.IsValid(&error), error);

  const fs::path out_dir(options.out);
  EnsureOutputDirectory(out_dir);
  const Scene scene = LoadSceneFromOptions(options.scene);
  const StereoPair& pair = scene.pair;
  ConfiguredMatcher configured = ConfigureMatcher(options.matcher);
  const ParameterSpec& spec = configured.matcher->Spec();
  std::vector<ActuatorRange> axes;
  for (const auto& a : options.actuators) axes.push_back(ParseActuator(spec, a));
  const SweepGrid grid(std::move(axes));
  // The fixed parameters must be legal on their own; rules between parameters are checked per
  // point, since a rule may hold for some grid points and not for others.
  ParameterSet fixed = configured.parameters;
  for (const auto& axis : grid.axes()) fixed.erase(axis.name);
  CheckDomains(spec, fixed);
  // Warn only if even the widest search range of the grid misses the scene's disparities.
  ParameterSet widest = configured.parameters;
  for (const auto& axis : grid.axes()) widest[axis.name] = axis.values.back();
  WarnIfSearchRangeTooSmall(pair, spec, widest);

  const std::vector<SelectedMetric> metrics =
      SelectMetrics(options.metrics, pair, scene.roi, scene.horopter, configured.matcher.get());
  if (metrics.empty()) throw InvalidArgument("no metric applies to scene '" + pair.name + "'");

  const int threads = options.threads > 0
                          ? options.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::cout << "scene:    " << pair.name << " (" << pair.size().width << "x" << pair.size().height
            << ")\nhoropter: " << scene.DescribeHoropter() << "\nmatcher:  " << configured.name
            << " " << FormatParameters(spec, fixed) << "\ngrid:     ";
  for (const auto& axis : grid.axes()) {
    std::cout << axis.name << " (" << axis.values.size() << " values) ";
  }
  std::cout << "= " << grid.size() << " points on " << threads << " thread(s)\n" << std::flush;

  // ---- the journal: points finished by an earlier run of the same sweep -------------------
  // Everything that determines the results (not --threads, --out or --no-plot).
  Json metric_names = Json::array();
  for (const auto& m : metrics) metric_names.push_back(m.name);
  Json grid_json = Json::array();
  for (const auto& axis : grid.axes()) {
    Json values = Json::array();
    for (double v : axis.values) values.push_back(EvaluationJournal::Number(v));
    grid_json.push_back({{"name", axis.name}, {"values", values}});
  }
  const Json run = {{"scene", SceneFingerprintJson(options.scene, scene)},
                    {"matcher", configured.name},
                    {"parameters", ParametersJson(spec, configured.parameters)},
                    {"grid", grid_json},
                    {"metrics", metric_names}};
  // Per point only numbers and a status index are kept (the disparity and the observation die
  // with the evaluation), so memory grows by about 8 bytes per metric and point.
  SweepResults results(grid.size(), metrics.size());
  std::vector<char> done(static_cast<std::size_t>(grid.size()), 0);
  const auto read_record = [&](const EvaluationJournal::Json& record, long* index,
                               PointResult* result) {
    return ReadPointRecord(record, grid, metrics.size(), index, result);
  };
  if (options.fresh) {
    std::error_code ignored;
    fs::remove(out_dir / kJournalFile, ignored);
  }
  EvaluationJournal journal(out_dir / kJournalFile, "sweep", run,
                            [&](const EvaluationJournal::Json& record) {
                              long index = 0;
                              PointResult r;
                              return read_record(record, &index, &r);
                            });
  if (!journal.note().empty()) std::cerr << "note: " << journal.note() << "\n";
  if (journal.start() != EvaluationJournal::Start::kResumed) {
    // A new journal: a sweep.json left in the folder is another run's (or predates the journal).
    std::error_code ignored;
    fs::remove(out_dir / "sweep.json", ignored);
  }
  long resumed = 0;
  for (const auto& record : journal.TakeRecords()) {
    long index = 0;
    PointResult r;
    read_record(record, &index, &r);
    if (!done[static_cast<std::size_t>(index)]) ++resumed;
    done[static_cast<std::size_t>(index)] = 1;
    results.Set(index, r.values, r.status);
  }
  std::vector<long> todo;
  for (long i = 0; i < grid.size(); ++i) {
    if (!done[static_cast<std::size_t>(i)]) todo.push_back(i);
  }
  if (resumed > 0) {
    std::cout << "resumed:  " << resumed << " of " << grid.size() << " points from "
              << journal.path().string() << "; evaluating the other " << todo.size() << "\n"
              << std::flush;
  }

  // ---- evaluation -------------------------------------------------------------------------
  const auto start = std::chrono::steady_clock::now();
  if (!todo.empty()) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(threads));
    const Matcher& prototype = *configured.matcher;
    tbb::enumerable_thread_specific<Worker> workers(
        [&] { return Worker{prototype.Clone(), CloneMetrics(metrics)}; });
    Progress progress("sweep", static_cast<long>(todo.size()));
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, todo.size(), 1),
        [&](const tbb::blocked_range<std::size_t>& range) {
          Worker& worker = workers.local();
          for (std::size_t t = range.begin(); t != range.end(); ++t) {
            const long i = todo[t];
            ParameterSet params = configured.parameters;
            const std::vector<double> point = grid.Point(i);
            for (std::size_t k = 0; k < point.size(); ++k) {
              params[grid.axes()[k].name] = point[k];
            }
            const PointResult r = EvaluatePoint(worker, scene, params);
            journal.Append(PointRecord(i, point, r));  // Serialised inside.
            results.Set(i, r.values, r.status);
            progress.Advance();
          }
        });
    progress.Finish();
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // ---- sweep.csv --------------------------------------------------------------------------
  std::vector<std::string> header;
  for (const auto& axis : grid.axes()) header.push_back(axis.name);
  for (const auto& m : metrics) header.push_back(m.name);
  header.push_back("status");
  long failed = 0;
  // Streamed row by row into the temporary file: the table is never held as one string.
  const fs::path csv_path = out_dir / "sweep.csv";
  WriteAtomically(csv_path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw IoError("cannot write '" + csv_path.string() + "': cannot open a file there");
    out << CsvRow(header);
    std::vector<std::string> row;
    for (long i = 0; i < grid.size(); ++i) {
      row.clear();
      for (double v : grid.Point(i)) row.push_back(FormatNumber(v));
      for (std::size_t k = 0; k < metrics.size(); ++k) {
        // Undefined and non-finite values are empty cells; "status" says why.
        row.push_back(results.has_value(i, k) ? FormatNumber(results.value(i, k)) : "");
      }
      row.push_back(results.status(i));
      if (results.failed(i)) ++failed;
      out << CsvRow(row);
    }
    out.flush();
    if (!out) throw IoError("cannot write '" + csv_path.string() + "' (disk full?)");
  });

  // ---- sweep.json -------------------------------------------------------------------------
  Json actuators = Json::array();
  for (const auto& axis : grid.axes()) {
    const Parameter& p = spec.Get(axis.name);
    Json values = Json::array();
    for (double v : axis.values) values.push_back(ParameterValueJson(p, v));
    actuators.push_back({{"name", axis.name},
                         {"lo", ParameterValueJson(p, axis.lo)},
                         {"hi", ParameterValueJson(p, axis.hi)},
                         {"step", axis.step},
                         {"values", values}});
  }
  Json best = Json::object();
  std::cout << "done:     " << grid.size() << " points"
            << (resumed > 0 ? " (" + std::to_string(todo.size()) + " evaluated by this run)"
                            : std::string())
            << " in " << FormatDuration(wall) << " (" << failed << " failed)\nbest:\n";
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    long best_index = -1;
    for (long i = 0; i < grid.size(); ++i) {
      if (!results.has_value(i, k)) continue;
      if (best_index < 0 || Better(metrics[k].info.direction, results.value(i, k),
                                   results.value(best_index, k))) {
        best_index = i;
      }
    }
    if (best_index < 0) {
      best[metrics[k].name] = nullptr;
      std::cout << "  " << metrics[k].name << ": no point has a value\n";
      continue;
    }
    Json at = Json::object();
    const std::vector<double> point = grid.Point(best_index);
    std::string where;
    for (std::size_t a = 0; a < point.size(); ++a) {
      const Parameter& p = spec.Get(grid.axes()[a].name);
      at[p.name] = ParameterValueJson(p, point[a]);
      where += (where.empty() ? "" : " ") + p.name + "=" + p.Format(point[a]);
    }
    const double value = results.value(best_index, k);
    best[metrics[k].name] = {{"value", value},
                             {"direction", DirectionName(metrics[k].info.direction)},
                             {"row", best_index + 1},
                             {"parameters", at}};
    char line[64];
    std::snprintf(line, sizeof line, "%.6g", value);
    std::cout << "  " << metrics[k].name << " = " << line << " " << metrics[k].info.unit << " ("
              << DirectionName(metrics[k].info.direction) << ") at " << where << "\n";
  }
  Json metric_info = Json::array();
  for (const auto& m : metrics) {
    metric_info.push_back({{"name", m.name},
                           {"unit", m.info.unit},
                           {"direction", DirectionName(m.info.direction)}});
  }
  Json summary = {
      {"scene", pair.name},
      {"image_size", {pair.size().width, pair.size().height}},
      {"roi", RoiJson(scene.roi)},
      {"horopter", HoropterJson(scene)},
      {"matcher", configured.name},
      {"fixed_parameters", ParametersJson(spec, fixed)},
      {"actuators", actuators},
      {"metrics", metric_info},
      {"points", grid.size()},
      {"failed_points", failed},
      {"threads", threads},
      {"seconds", wall},
      {"best", best},
  };
  WriteTextAtomically(out_dir / "sweep.json", DumpJson(summary));

  // ---- sweep.png --------------------------------------------------------------------------
  std::string wrote = "sweep.csv,sweep.json";
  if (!options.no_plot) {
    SweepPlotRequest plot;
    plot.csv = csv_path;
    plot.png = out_dir / "sweep.png";
    plot.actuator_count = static_cast<int>(grid.axes().size());
    for (const auto& m : metrics) plot.metrics.push_back({m.name, m.info.unit, m.info.direction});
    plot.title = pair.name + ", " + configured.name;
    const std::string why = PlotSweep(plot);
    if (why.empty()) {
      wrote += ",sweep.png";
    } else {
      std::cerr << "warning: no sweep.png: " << why << "; sweep.csv holds the results\n";
    }
  }
  std::cout << "wrote:    " << out_dir.string() << "/{" << wrote << "}\n";
  return kExitOk;
}

}  // namespace stereoloop::cli
