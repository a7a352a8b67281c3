#include "stereoloop/experiments/experiment_runner.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <mutex>
#include <set>
#include <thread>

#include "stereoloop/error.h"
#include "stereoloop/experiments/experiment_baselines.h"
#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/experiments/progress.h"
#include "stereoloop/experiments/stop_request.h"
#include "stereoloop/io.h"
#include "stereoloop/loop.h"
#include "stereoloop/metric_selection.h"
#include "stereoloop/observation.h"
#include "stereoloop/registry.h"
#include "stereoloop/text.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

ConfiguredMatcher Configure(const Json& matcher) {
  MatcherOptions options;
  options.matcher = matcher.at("name").get<std::string>();
  if (!matcher.at("config").is_null()) options.config = matcher.at("config").get<std::string>();
  options.set = matcher.at("set").get<std::vector<std::string>>();
  return ConfigureMatcher(options);
}

// A metric's value, NaN when it has none (written as null).
double ValueOrNaN(const MetricValue& v) {
  return NonNumberReason(v).empty() ? v.value : std::numeric_limits<double>::quiet_NaN();
}

// Every applicable registered metric at `params`, or the reason the matcher refuses them.
EvaluationRecord EvaluateAll(const Scene& scene, Matcher& matcher, const ParameterSet& params) {
  const ParameterSpec& spec = matcher.Spec();
  EvaluationRecord out;
  out.parameters = ParametersJson(spec, params);
  std::string why;
  if (!spec.Validate(params, scene.pair.size(), &why)) {
    out.invalid = why;
    return out;
  }
  matcher.SetCostRightView(true);  // Every metric, the confidence's included.
  const auto start = std::chrono::steady_clock::now();
  Disparity disparity = matcher.Compute(scene.pair, params);
  disparity.roi = scene.roi;
  const double match_seconds = Seconds(start);
  const Observation observation(scene.pair, std::move(disparity), scene.horopter,
                                MatchSource{&matcher, params});
  for (const auto& entry : MetricRegistry::Instance().Entries()) {
    const auto metric = entry.factory();
    if (!metric->Applicable(observation, nullptr)) continue;
    const MetricValue value = metric->Evaluate(observation);
    out.metrics.values.emplace_back(entry.name, ValueOrNaN(value));
    const std::string reason = NonNumberReason(value);
    if (!reason.empty()) out.undefined.emplace_back(entry.name, reason);
  }
  out.seconds = match_seconds;
  return out;
}

// The measured (not memo-served) evaluations of a plant: actuator values, recorded metrics, cost.
EvaluationTable TraceTable(const MatcherPlant& plant) {
  EvaluationTable table;
  for (const auto& a : plant.actuators()) table.columns.push_back(a.name);
  for (const auto& m : plant.metric_names()) table.columns.push_back(m);
  table.columns.push_back("cost");
  for (const Evaluation& e : plant.trace()) {
    if (e.cached) continue;
    std::vector<double> row;
    for (const auto& a : plant.actuators()) row.push_back(e.actuators.at(a.name));
    for (const auto& m : plant.metric_names()) {
      const auto it = e.metrics.find(m);
      row.push_back(it == e.metrics.end() ? std::numeric_limits<double>::quiet_NaN()
                                          : ValueOrNaN(it->second));
    }
    row.push_back(e.cost.value);  // A non-finite cost is written as null.
    table.rows.push_back(std::move(row));
  }
  return table;
}

std::vector<Actuator> ParseActuators(const Json& list, const ParameterSpec& spec) {
  std::vector<Actuator> out;
  for (const auto& text : list) out.push_back(Actuator::Parse(text.get<std::string>(), spec));
  return out;
}

void RunBaseline(const JobSpec& job, const Scene& scene, JobRecord* record) {
  ConfiguredMatcher configured = Configure(job.inputs.at("matcher"));
  const ParameterSpec& spec = configured.matcher->Spec();
  const bool keep_fixed = job.inputs.at("keep_fixed").get<bool>();
  const ParameterSet fixed = FixedValues(spec, configured.parameters);
  std::vector<std::pair<std::string, EvaluationRecord>> baselines;
  const ParameterSet opencv = keep_fixed ? configured.parameters : spec.Defaults();
  baselines.emplace_back("opencv-default", EvaluateAll(scene, *configured.matcher, opencv));
  if (job.inputs.at("ros").get<bool>()) {
    if (auto ros = RosDefaults(*configured.matcher)) {
      if (keep_fixed) {
        for (const auto& [name, value] : fixed) (*ros)[name] = value;
      }
      baselines.emplace_back("ros-default", EvaluateAll(scene, *configured.matcher, *ros));
    }
  }
  record->fixed = ParametersJson(spec, fixed);
  record->baselines = std::move(baselines);
}

// The oracle's grid: m evenly spaced normalised values per axis, snapped, without repeats
// (ActuatorSpace::Thin).
std::vector<std::vector<double>> OracleGrid(const MatcherPlant& plant, int max_points) {
  return plant.space().Thin(max_points);
}

void RunOracle(const JobSpec& job, const Scene& scene, JobRecord* record) {
  ConfiguredMatcher configured = Configure(job.inputs.at("matcher"));
  const ParameterSpec& spec = configured.matcher->Spec();
  const std::vector<Actuator> actuators =
      ParseActuators(job.inputs.at("actuators").at("list"), spec);
  const std::string metric = job.inputs.at("metric").get<std::string>();
  MatcherPlant::Options options;
  options.budget.threads = 1;
  options.extra_metrics = GroundTruthMetrics(scene.pair, scene.horopter);
  options.extra_metrics.push_back("density");
  for (const auto& m : job.inputs.value("record", Json::array())) {
    options.extra_metrics.push_back(m.get<std::string>());
  }
  options.horopter = scene.horopter;
  // The grid size is only known from the plant's lattice: build, size the budget, rebuild.
  auto make = [&](int budget) {
    options.budget.max_evaluations = budget;
    return std::make_unique<MatcherPlant>(scene.pair, configured.matcher->Clone(),
                                          configured.parameters, actuators,
                                          Objective::Parse(metric), options);
  };
  const auto points = OracleGrid(*make(1), job.inputs.at("max_points").get<int>());
  auto plant = make(static_cast<int>(points.size()));
  plant->set_stop_flag(&StopFlag());
  plant->EvaluateBatch(points);
  const Evaluation* best = plant->best();
  if (best == nullptr) throw Error("the oracle grid has no point");
  const ParameterSet params = plant->ToParameters(best->x);
  // In the order of the record's keys: a failure leaves the fields before it.
  record->grid_points = static_cast<long long>(points.size());
  record->best_cost = best->cost.value;
  record->best_actuators = ParametersJson(spec, best->actuators);
  record->best = EvaluateAll(scene, *configured.matcher, params);
  record->grid = TraceTable(*plant);
  record->evaluations = plant->evaluations();
}

void RunLoop(const JobSpec& job, const Scene& scene, JobRecord* record) {
  ConfiguredMatcher configured = Configure(job.inputs.at("matcher"));
  const ParameterSpec& spec = configured.matcher->Spec();
  const Json& objective = job.inputs.at("objective");
  const Json& controller = job.inputs.at("controller");
  LoopSpec loop_spec;
  loop_spec.actuators = job.inputs.at("actuators").at("list").get<std::vector<std::string>>();
  loop_spec.objective = objective.at("expression").get<std::string>();
  loop_spec.constraints = objective.at("constraints").get<std::vector<std::string>>();
  loop_spec.controller = controller.at("name").get<std::string>();
  loop_spec.controller_options = controller.at("options").get<std::vector<std::string>>();
  loop_spec.budget.max_evaluations = job.inputs.at("budget").get<int>();
  loop_spec.budget.time_limit_seconds = job.inputs.at("time_limit").get<double>();
  loop_spec.budget.threads = 1;
  loop_spec.seed = job.inputs.at("seed").get<std::uint64_t>();
  std::string why;
  if (!loop_spec.IsValid(&why)) throw InvalidArgument(why);
  LoopRequest request = PrepareLoop(loop_spec, LoopMode::kOffline);
  Loop loop = BuildLoop(std::move(request), scene.pair, scene.horopter, *configured.matcher,
                        configured.parameters, loop_spec.budget, /*ground_truth_metrics=*/true);
  MinimizeOptions minimize;
  minimize.seed = loop_spec.seed;
  loop.plant->set_stop_flag(&StopFlag());
  const Summary summary = RunController(*loop.controller, *loop.plant, minimize);
  // In the order of the record's keys: a failure leaves the fields before it.
  record->termination = ToString(summary.termination);
  record->message = summary.message;
  record->objective_resolved = DescribeObjective(loop.objective);
  if (!loop.objective_note.empty()) record->objective_note = loop.objective_note;
  record->evaluations = summary.evaluations;
  record->calls = summary.calls;
  record->iterations = static_cast<long long>(summary.iterations.size());
  record->trace = TraceTable(*loop.plant);
  if (!summary.IsSolutionUsable() || summary.best_x.empty()) {
    record->no_usable_point = true;
    return;
  }
  const ParameterSet best = loop.plant->ToParameters(summary.best_x);
  record->cost = summary.best_cost;
  Json actuators = Json::object();
  for (const auto& a : loop.actuators) {
    actuators[a.name] = ParameterValueJson(spec.Get(a.name), best.at(a.name));
  }
  record->best_actuators = actuators;
  record->best = EvaluateAll(scene, *configured.matcher, best);
}

}  // namespace

std::map<std::string, Scene> LoadExperimentScenes(const Experiment& e) {
  std::map<std::string, Scene> scenes;
  for (const auto& s : e.scenes) {
    SceneOptions options;
    options.scene = s.spec;
    options.frame = s.frame;
    options.gt_scale = s.gt_scale;
    options.horopter_px = s.horopter_px;
    options.horopter_m = s.horopter_m;
    std::string why;
    try {
      if (!options.IsValid(&why)) throw UsageError(why);
      scenes.emplace(s.label, LoadSceneFromOptions(options));
    } catch (const Error& error) {
      throw UsageError(e.file.string() + ": " + s.key + ": scene '" + s.label +
                       "' cannot be loaded: " + error.what());
    }
  }
  for (const auto& o : e.objectives) {
    const Objective objective = Objective::Parse(
        o.expression.empty() ? kDefaultObjectiveMetric : o.expression, o.constraints);
    for (const auto& name : objective.MetricNames()) {
      if (!MetricRegistry::Instance().Create(name)->Info().needs_ground_truth) continue;
      for (const auto& s : e.scenes) {
        if (!scenes.at(s.label).pair.ground_truth) {
          throw UsageError(e.file.string() + ": " + o.key + ": '" + name +
                           "' needs ground truth, and scene '" + s.label + "' (" + s.key +
                           ") has none");
        }
      }
    }
  }
  return scenes;
}

JobRecord RunJob(const JobSpec& job, const Scene& scene) {
  JobRecord record;
  record.id = job.id;
  record.kind = job.kind == "baseline" ? JobKind::kBaseline
                : job.kind == "oracle" ? JobKind::kOracle
                                       : JobKind::kLoop;
  record.inputs = job.inputs;
  const auto start = std::chrono::steady_clock::now();
  try {
    record.labels = JobLabels::FromInputs(record.kind, job.inputs);
    if (record.kind == JobKind::kBaseline) {
      RunBaseline(job, scene, &record);
    } else if (record.kind == JobKind::kOracle) {
      RunOracle(job, scene, &record);
    } else {
      RunLoop(job, scene, &record);
    }
    record.ok = true;
  } catch (const Cancelled&) {
    throw;  // Stopped on request: no record, the job runs again when the experiment resumes.
  } catch (const std::exception& error) {
    record.ok = false;
    record.error = error.what();
  }
  record.wall_seconds = Seconds(start);
  return record;
}

std::optional<JobRecord> ReadJobRecord(const fs::path& jobs_dir, const JobSpec& job) {
  const fs::path path = jobs_dir / (job.id + ".json");
  if (!fs::is_regular_file(path)) return std::nullopt;
  try {
    JobRecord record = ReadJobRecordFile(path);
    if (!record.ok || record.inputs != job.inputs) return std::nullopt;
    return record;
  } catch (const std::exception&) {
    return std::nullopt;  // A damaged or malformed file is run again.
  }
}

RunJobsStats RunJobs(const std::vector<JobSpec>& jobs, const std::map<std::string, Scene>& scenes,
                     const fs::path& jobs_dir, const RunJobsOptions& options) {
  EnsureOutputDirectory(jobs_dir);
  RunJobsStats stats;
  std::vector<const JobSpec*> pending;
  for (const auto& job : jobs) {
    if (ReadJobRecord(jobs_dir, job)) {
      ++stats.reused;
    } else {
      pending.push_back(&job);
    }
  }
  if (pending.empty()) return stats;
  std::optional<Progress> progress;
  if (options.progress) progress.emplace("compare", static_cast<long>(pending.size()), "jobs");
  std::atomic<std::size_t> next{0};
  std::atomic<int> failed{0};
  std::atomic<int> written{0};
  std::atomic<bool> write_failed{false};
  std::mutex error_mutex;
  std::string write_error;
  // A worker takes no new job once a record could not be written (the disk is full, say) or a
  // stop was requested; the jobs running then finish, or end with Cancelled.
  const auto work = [&] {
    for (std::size_t i = next++; i < pending.size() && !write_failed && !StopRequested();
         i = next++) {
      const JobSpec& job = *pending[i];
      JobRecord record;
      try {
        record = RunJob(job, scenes.at(job.inputs.at("scene").at("label")));
      } catch (const Cancelled&) {
        break;
      }
      if (!record.ok) ++failed;
      try {
        WriteTextAtomically(jobs_dir / (job.id + ".json"), DumpJson(record.ToJson()));
        ++written;
      } catch (const std::exception& error) {
        write_failed = true;
        std::lock_guard<std::mutex> lock(error_mutex);
        if (write_error.empty()) write_error = error.what();
      }
      if (progress) progress->Advance();
    }
  };
  const int workers = std::max(1, std::min<int>(options.workers, static_cast<int>(pending.size())));
  std::vector<std::thread> threads;
  for (int w = 1; w < workers; ++w) threads.emplace_back(work);
  work();
  for (auto& t : threads) t.join();
  if (progress) progress->Finish();
  if (!write_error.empty()) {
    throw IoError("cannot write a job record: " + write_error + "; the " +
                  std::to_string(stats.reused + written) + " records in '" + jobs_dir.string() +
                  "' are kept, and a rerun runs the other jobs");
  }
  ThrowIfStopRequested("compare", std::to_string(stats.reused + written) + " of " +
                                      std::to_string(jobs.size()) + " jobs have records in " +
                                      jobs_dir.string() +
                                      "; run the same command again to run the other " +
                                      std::to_string(jobs.size() - stats.reused - written));
  stats.run = static_cast<int>(pending.size());
  stats.failed = failed;
  return stats;
}

}  // namespace stereoloop::experiments
