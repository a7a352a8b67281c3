#include "stereoloop/experiments/sweep_run.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iostream>
#include <set>
#include <system_error>
#include <thread>
#include <utility>

#include "stereoloop/actuator_space.h"
#include "stereoloop/error.h"
#include "stereoloop/experiments/evaluation_journal.h"
#include "stereoloop/experiments/json_output.h"
#include "stereoloop/experiments/progress.h"
#include "stereoloop/experiments/run_fingerprint.h"
#include "stereoloop/experiments/stop_request.h"
#include "stereoloop/experiments/sweep_results.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/metric_selection.h"
#include "sweep_files.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

bool SweepOptions::IsValid(std::string* error) const {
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

namespace {

// The journal of finished points: sweep.journal.jsonl in the output folder.
constexpr const char* kSweepJournalFile = "sweep.journal.jsonl";

// Points handed to the plant per EvaluateBatch: enough to keep every thread busy, few enough that
// the batch's results (one Evaluation each) stay small.
constexpr std::size_t kBatchPoints = 1024;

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
    ++recorded_;
    progress_->Advance();
  }

  long recorded() const { return recorded_.load(); }  // Points journaled by this run.

 private:
  const ActuatorSpace& grid_;
  const std::vector<SelectedMetric>& metrics_;
  EvaluationJournal* journal_;
  SweepResults* results_;
  Progress* progress_;
  std::atomic<long> recorded_{0};
};

// ---- resolving ------------------------------------------------------------------------------

// The grid of the --actuator texts; each parameter may be named once.
ActuatorSpace ParseGrid(const ParameterSpec& spec, const std::vector<std::string>& texts) {
  std::vector<Actuator> axes;
  for (const auto& a : texts) axes.push_back(ActuatorSpace::Parse(a, spec, ActuatorForm::kGrid));
  std::set<std::string> named;
  for (const auto& a : axes) {
    if (!named.insert(a.name).second) {
      throw InvalidArgument("--actuator " + a.name + " is given twice; name each parameter once");
    }
  }
  return ActuatorSpace(spec, std::move(axes));
}

// Checks the parameters the grid leaves fixed and the search range; sets sweep->fixed.
void ResolveParameters(Sweep* sweep) {
  const ParameterSet& all = sweep->setup.configured.parameters;
  // The fixed parameters must be legal on their own; rules between parameters are checked per
  // point, since a rule may hold for some grid points and not for others.
  sweep->fixed = all;
  for (const auto& axis : sweep->grid.actuators()) sweep->fixed.erase(axis.name);
  CheckDomains(sweep->spec(), sweep->fixed);
  // Warn only if even the widest search range of the grid misses the scene's disparities.
  ParameterSet widest = all;
  for (int i = 0; i < sweep->grid.dimension(); ++i) {
    widest[sweep->grid.actuator(i).name] = sweep->grid.AxisValues(i).back();
  }
  WarnIfSearchRangeTooSmall(sweep->pair(), sweep->spec(), widest);
}

Sweep ResolveSweep(const SweepOptions& options) {
  Sweep sweep;
  sweep.out_dir = options.out;
  sweep.setup = SetUpRun(sweep.out_dir, "sweep", options.scene, options.matcher);
  sweep.grid = ParseGrid(sweep.spec(), options.actuators);
  sweep.points = sweep.grid.CheckGridSize();
  ResolveParameters(&sweep);
  const Scene& scene = sweep.setup.scene;
  sweep.metrics = SelectMetrics(options.metrics, scene.pair, scene.roi, scene.horopter,
                                sweep.setup.configured.matcher.get());
  if (sweep.metrics.empty()) {
    throw InvalidArgument("no metric applies to scene '" + scene.pair.name + "'");
  }
  sweep.threads = options.threads > 0
                      ? options.threads
                      : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return sweep;
}

SweepPlan MakePlan(const Sweep& sweep) {
  SweepPlan plan;
  plan.scene = sweep.pair().name;
  plan.image_size = sweep.pair().size();
  plan.horopter = sweep.setup.scene.DescribeHoropter();
  plan.matcher = sweep.setup.configured.name;
  plan.fixed_parameters = FormatParameters(sweep.spec(), sweep.fixed);
  for (int i = 0; i < sweep.grid.dimension(); ++i) {
    plan.axes.push_back({sweep.grid.actuator(i).name, sweep.grid.AxisSize(i)});
  }
  plan.points = sweep.points;
  plan.threads = sweep.threads;
  return plan;
}

// ---- the journal: points finished by an earlier run of the same sweep ----------------------

// Everything that determines the results (not the threads, the output folder or the plot).
Json RunFingerprint(const SweepOptions& options, const Sweep& sweep) {
  Json metric_names = Json::array();
  for (const auto& m : sweep.metrics) metric_names.push_back(m.name);
  Json grid_json = Json::array();
  for (int i = 0; i < sweep.grid.dimension(); ++i) {
    Json values = Json::array();
    for (double v : sweep.grid.AxisValues(i)) values.push_back(EvaluationJournal::Number(v));
    grid_json.push_back({{"name", sweep.grid.actuator(i).name}, {"values", values}});
  }
  return {{"scene", SceneFingerprintJson(options.scene, sweep.setup.scene)},
          {"matcher", sweep.setup.configured.name},
          {"parameters", ParametersJson(sweep.spec(), sweep.setup.configured.parameters)},
          {"grid", grid_json},
          {"metrics", metric_names}};
}

void RemoveIfPresent(const fs::path& path) {
  std::error_code ignored;
  fs::remove(path, ignored);
}

// Takes the journal's records into `results`; returns the indices still to evaluate, ascending.
std::vector<long> TakeJournal(const Sweep& sweep, EvaluationJournal* journal, SweepResults* results,
                              SweepResume* resume) {
  resume->note = journal->note();
  resume->journal = journal->path();
  if (journal->start() != EvaluationJournal::Start::kResumed) {
    // A new journal: a sweep.json left in the folder is another run's (or predates the journal).
    RemoveIfPresent(sweep.out_dir / "sweep.json");
  }
  std::vector<char> done(static_cast<std::size_t>(sweep.points), 0);
  for (const auto& record : journal->TakeRecords()) {
    long index = 0;
    PointResult r;
    ReadPointRecord(record, sweep.grid, sweep.metrics.size(), &index, &r);
    if (!done[static_cast<std::size_t>(index)]) ++resume->resumed;
    done[static_cast<std::size_t>(index)] = 1;
    results->Set(index, r.values, r.status);
  }
  std::vector<long> todo;
  for (long i = 0; i < sweep.points; ++i) {
    if (!done[static_cast<std::size_t>(i)]) todo.push_back(i);
  }
  resume->to_evaluate = static_cast<long>(todo.size());
  return todo;
}

// ---- evaluation -----------------------------------------------------------------------------

void Evaluate(const Sweep& sweep, const std::vector<long>& todo, EvaluationJournal* journal,
              SweepResults* results) {
  if (todo.empty()) return;
  // Only the metrics are recorded (an objective without terms costs 0 everywhere), and the plant
  // keeps no trace: each measurement goes to the store, so memory does not grow with the grid
  // beyond SweepResults.
  MatcherPlant::Options plant_options;
  plant_options.budget.max_evaluations = static_cast<int>(todo.size());
  plant_options.budget.threads = sweep.threads;
  for (const auto& m : sweep.metrics) plant_options.extra_metrics.push_back(m.name);
  plant_options.horopter = sweep.setup.scene.horopter;
  plant_options.roi = sweep.setup.scene.roi;
  plant_options.record_failures = true;
  MatcherPlant plant(sweep.pair(), sweep.setup.configured.matcher->Clone(), sweep.fixed,
                     sweep.grid.actuators(), Objective(), plant_options);
  plant.set_keep_trace(false);
  Progress progress("sweep", static_cast<long>(todo.size()));
  SweepStore store(sweep.grid, sweep.metrics, journal, results, &progress);
  plant.set_measurement_store(&store);
  // SIGINT / SIGTERM: the points being measured finish and are journaled, no other starts.
  plant.set_stop_flag(&StopFlag());
  std::vector<std::vector<double>> batch;
  try {
    for (std::size_t t = 0; t < todo.size(); t += kBatchPoints) {
      batch.clear();
      for (std::size_t k = t; k < std::min(todo.size(), t + kBatchPoints); ++k) {
        batch.push_back(sweep.grid.ToNormalized(sweep.grid.Point(todo[k])));
      }
      plant.EvaluateBatch(batch);
    }
  } catch (const Cancelled&) {
    progress.Finish();
    const long done = sweep.points - static_cast<long>(todo.size()) + store.recorded();
    ThrowIfStopRequested("sweep",
                         std::to_string(done) + " of " + std::to_string(sweep.points) +
                             " points are in " + journal->path().string() +
                             "; run the same command again to evaluate the other " +
                             std::to_string(sweep.points - done));
    throw;
  }
  progress.Finish();
}

}  // namespace

SweepSummary RunAndWriteSweep(const SweepOptions& options, const SweepCallbacks& callbacks) {
  const Sweep sweep = ResolveSweep(options);
  SweepSummary summary;
  summary.plan = MakePlan(sweep);
  summary.points = sweep.points;
  summary.out = sweep.out_dir;
  if (callbacks.on_plan) callbacks.on_plan(summary.plan);

  if (options.fresh) RemoveIfPresent(sweep.out_dir / kSweepJournalFile);
  EvaluationJournal journal(sweep.out_dir / kSweepJournalFile, "sweep", RunFingerprint(options, sweep),
                            [&](const EvaluationJournal::Json& record) {
                              long index = 0;
                              PointResult r;
                              return ReadPointRecord(record, sweep.grid, sweep.metrics.size(),
                                                     &index, &r);
                            });
  // Per point only numbers and a status index are kept (the disparity and the observation die
  // with the evaluation), so memory grows by about 8 bytes per metric and point.
  SweepResults results(sweep.points, sweep.metrics.size());
  const std::vector<long> todo = TakeJournal(sweep, &journal, &results, &summary.resume);
  summary.resumed = summary.resume.resumed;
  summary.evaluated = summary.resume.to_evaluate;
  if (callbacks.on_resume) callbacks.on_resume(summary.resume);

  const auto start = std::chrono::steady_clock::now();
  Evaluate(sweep, todo, &journal, &results);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  WriteSweepFiles(sweep, results, !options.no_plot, &summary);
  return summary;
}

}  // namespace stereoloop::experiments
