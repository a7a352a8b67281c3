// stereoloop sweep: metrics over a grid of parameter values (an ActuatorSpace's grid), measured
// by a MatcherPlant in parallel batches (EvaluateBatch on TBB, one matcher clone per worker).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "cli_common.h"
#include "commands.h"
#include "run_flags.h"
#include "stereoloop/actuator_space.h"
#include "stereoloop/error.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/experiments/evaluation_journal.h"
#include "stereoloop/experiments/json_output.h"
#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/experiments/plot.h"
#include "stereoloop/experiments/progress.h"
#include "stereoloop/experiments/run_fingerprint.h"
#include "stereoloop/experiments/scene_options.h"
#include "stereoloop/experiments/sweep_results.h"
#include "stereoloop/io.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/metric_selection.h"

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
      if (why.empty()) ActuatorSpace::CheckSyntax(a, ActuatorForm::kGrid, &why);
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

// What the plant measured at a point, as the sweep reports it.
PointResult ToPointResult(const PlantMeasurement& m, const std::vector<SelectedMetric>& metrics) {
  PointResult result;
  if (!m.failure.empty()) {
    // A failing point (a broken rule, an OpenCV error) is a result, not a crash.
    result.status = "error: " + m.failure;
    return result;
  }
  std::string undefined;
  for (const auto& metric : metrics) {
    result.values.push_back(m.metrics.at(metric.name));
    const std::string reason = NonNumberReason(result.values.back());
    if (!reason.empty()) {
      undefined += (undefined.empty() ? "" : "; ") + metric.name + " (" + reason + ")";
    }
  }
  result.status = undefined.empty() ? "ok" : "undefined: " + undefined;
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
  return {{"index", index}, {"point", coordinates}, {"status", r.status}, {"values", values}};
}

// A journal record of `grid` with `metric_count` metrics back as a result; false (and nothing
// set) when it is not one: another index range, point or metric count.
bool ReadPointRecord(const EvaluationJournal::Json& record, const ActuatorSpace& grid,
                     std::size_t metric_count, long* index, PointResult* result) {
  const long i = record.at("index").get<long>();
  if (i < 0 || i >= grid.GridSize()) return false;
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

// Where the plant's measurements go: each point's numbers into SweepResults (which sweep.csv is
// written from) and its record into the journal, as soon as it is measured, from the worker that
// measured it; nothing else of a point is kept. The sweep gives the plant only the points its
// journal lacks, so Find has nothing to serve.
class SweepStore : public MeasurementStore {
 public:
  SweepStore(const ActuatorSpace& grid, const std::vector<SelectedMetric>& metrics,
             EvaluationJournal* journal, SweepResults* results, Progress* progress)
      : grid_(grid), metrics_(metrics), journal_(journal), results_(results), progress_(progress) {}

  bool Find(int /*frame*/, const std::vector<double>& /*snapped*/, PlantMeasurement* /*m*/,
            double* /*seconds*/) override {
    return false;
  }

  void Record(int /*frame*/, const std::vector<double>& snapped, const PlantMeasurement& m,
              double /*seconds*/) override {
    const std::vector<double> point = grid_.Values(snapped);
    const long index = grid_.IndexOf(point);
    if (index < 0) throw Error("sweep: the plant measured a point off the grid");
    const PointResult r = ToPointResult(m, metrics_);
    journal_->Append(PointRecord(index, point, r));  // Serialised inside.
    results_->Set(index, r.values, r.status);
    progress_->Advance();
  }

 private:
  const ActuatorSpace& grid_;
  const std::vector<SelectedMetric>& metrics_;
  EvaluationJournal* journal_;
  SweepResults* results_;
  Progress* progress_;
};

// Points handed to the plant per EvaluateBatch: enough to keep every thread busy, few enough that
// the batch's results (one Evaluation each) stay small.
constexpr std::size_t kBatchPoints = 1024;

bool Better(Direction direction, double a, double b) {
  return direction == Direction::kMaximize ? a > b : a < b;
}

}  // namespace

int RunSweep(int argc, char** argv) {
  SweepOptions options;
  CLI::App app{
      "Evaluate metrics over the grid of all --actuator values (cartesian product), in "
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
  std::vector<Actuator> axes;
  for (const auto& a : options.actuators) {
    axes.push_back(ActuatorSpace::Parse(a, spec, ActuatorForm::kGrid));
  }
  std::set<std::string> named;
  for (const auto& a : axes) {
    if (!named.insert(a.name).second) {
      throw InvalidArgument("--actuator " + a.name + " is given twice; name each parameter once");
    }
  }
  const ActuatorSpace grid(spec, std::move(axes));
  const long points = grid.CheckGridSize();
  // The fixed parameters must be legal on their own; rules between parameters are checked per
  // point, since a rule may hold for some grid points and not for others.
  ParameterSet fixed = configured.parameters;
  for (const auto& axis : grid.actuators()) fixed.erase(axis.name);
  CheckDomains(spec, fixed);
  // Warn only if even the widest search range of the grid misses the scene's disparities.
  ParameterSet widest = configured.parameters;
  for (int i = 0; i < grid.dimension(); ++i) {
    widest[grid.actuator(i).name] = grid.AxisValues(i).back();
  }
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
  for (int i = 0; i < grid.dimension(); ++i) {
    std::cout << grid.actuator(i).name << " (" << grid.AxisSize(i) << " values) ";
  }
  std::cout << "= " << points << " points on " << threads << " thread(s)\n" << std::flush;

  // ---- the journal: points finished by an earlier run of the same sweep -------------------
  // Everything that determines the results (not --threads, --out or --no-plot).
  Json metric_names = Json::array();
  for (const auto& m : metrics) metric_names.push_back(m.name);
  Json grid_json = Json::array();
  for (int i = 0; i < grid.dimension(); ++i) {
    Json values = Json::array();
    for (double v : grid.AxisValues(i)) values.push_back(EvaluationJournal::Number(v));
    grid_json.push_back({{"name", grid.actuator(i).name}, {"values", values}});
  }
  const Json run = {{"scene", SceneFingerprintJson(options.scene, scene)},
                    {"matcher", configured.name},
                    {"parameters", ParametersJson(spec, configured.parameters)},
                    {"grid", grid_json},
                    {"metrics", metric_names}};
  // Per point only numbers and a status index are kept (the disparity and the observation die
  // with the evaluation), so memory grows by about 8 bytes per metric and point.
  SweepResults results(points, metrics.size());
  std::vector<char> done(static_cast<std::size_t>(points), 0);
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
  for (long i = 0; i < points; ++i) {
    if (!done[static_cast<std::size_t>(i)]) todo.push_back(i);
  }
  if (resumed > 0) {
    std::cout << "resumed:  " << resumed << " of " << points << " points from "
              << journal.path().string() << "; evaluating the other " << todo.size() << "\n"
              << std::flush;
  }

  // ---- evaluation -------------------------------------------------------------------------
  const auto start = std::chrono::steady_clock::now();
  if (!todo.empty()) {
    // Only the metrics are recorded (an objective without terms costs 0 everywhere), and the
    // plant keeps no trace: each measurement goes to the store, so memory does not grow with
    // the grid beyond SweepResults.
    MatcherPlant::Options plant_options;
    plant_options.budget.max_evaluations = static_cast<int>(todo.size());
    plant_options.budget.threads = threads;
    for (const auto& m : metrics) plant_options.extra_metrics.push_back(m.name);
    plant_options.horopter = scene.horopter;
    plant_options.roi = scene.roi;
    plant_options.record_failures = true;
    MatcherPlant plant(pair, configured.matcher->Clone(), fixed, grid.actuators(), Objective(),
                       plant_options);
    plant.set_keep_trace(false);
    Progress progress("sweep", static_cast<long>(todo.size()));
    SweepStore store(grid, metrics, &journal, &results, &progress);
    plant.set_measurement_store(&store);
    std::vector<std::vector<double>> batch;
    for (std::size_t t = 0; t < todo.size(); t += kBatchPoints) {
      batch.clear();
      for (std::size_t k = t; k < std::min(todo.size(), t + kBatchPoints); ++k) {
        batch.push_back(grid.ToNormalized(grid.Point(todo[k])));
      }
      plant.EvaluateBatch(batch);
    }
    progress.Finish();
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // ---- sweep.csv --------------------------------------------------------------------------
  std::vector<std::string> header;
  for (const auto& axis : grid.actuators()) header.push_back(axis.name);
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
    for (long i = 0; i < points; ++i) {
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
  for (int i = 0; i < grid.dimension(); ++i) {
    const Actuator& axis = grid.actuator(i);
    const Parameter& p = spec.Get(axis.name);
    Json values = Json::array();
    for (double v : grid.AxisValues(i)) values.push_back(ParameterValueJson(p, v));
    actuators.push_back({{"name", axis.name},
                         {"lo", ParameterValueJson(p, axis.lo)},
                         {"hi", ParameterValueJson(p, axis.hi)},
                         {"step", grid.GridStep(i)},
                         {"values", values}});
  }
  Json best = Json::object();
  std::cout << "done:     " << points << " points"
            << (resumed > 0 ? " (" + std::to_string(todo.size()) + " evaluated by this run)"
                            : std::string())
            << " in " << FormatDuration(wall) << " (" << failed << " failed)\nbest:\n";
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    long best_index = -1;
    for (long i = 0; i < points; ++i) {
      if (!results.has_value(i, k)) continue;
      if (best_index < 0 ||
          Better(metrics[k].info.direction, results.value(i, k), results.value(best_index, k))) {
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
      const Parameter& p = spec.Get(grid.actuator(static_cast<int>(a)).name);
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
    metric_info.push_back(
        {{"name", m.name}, {"unit", m.info.unit}, {"direction", DirectionName(m.info.direction)}});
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
      {"points", points},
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
    plot.actuator_count = grid.dimension();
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
