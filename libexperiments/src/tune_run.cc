#include "stereoloop/experiments/tune_run.h"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>

#include "stereoloop/config.h"
#include "stereoloop/error.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/experiments/match_output.h"
#include "stereoloop/experiments/output_lock.h"
#include "stereoloop/experiments/plant_journal.h"
#include "stereoloop/experiments/stop_request.h"
#include "stereoloop/experiments/warm_start.h"
#include "stereoloop/experiments/plot.h"
#include "stereoloop/experiments/progress.h"
#include "stereoloop/experiments/ros2_yaml.h"
#include "stereoloop/experiments/run_fingerprint.h"
#include "stereoloop/io.h"
#include "stereoloop/metric_selection.h"
#include "stereoloop/text.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

// The journal of measurements: tune.journal.jsonl in the output folder.
constexpr const char* kTuneJournalFile = "tune.journal.jsonl";

// Everything the run is made of once its names, scene and matcher are resolved.
struct TunePlan {
  Preset preset;
  bool recommended = false;  // The matcher's recommended preset, chosen for want of loop flags.
  Scene scene;
  ConfiguredMatcher configured;
  PlantBudget budget;
  Loop loop;
  std::optional<WarmStart> warm;
};

// Names first (controller, options, metrics), then the scene and what depends on it; all of it
// before the output folder is made or a matcher runs.
// `plan` is filled in place: its plant refers to its scene's pair.
void Plan(TuneOptions* options, TunePlan* out) {
  TunePlan& plan = *out;
  if (options->loop.matcher.empty()) options->loop.matcher = options->matcher.matcher;
  if (ResolvePreset(&options->loop, LoopMode::kOffline, &plan.preset, &plan.recommended)) {
    options->matcher.preset_set = plan.preset.set;
  }
  LoopRequest request = PrepareLoop(options->loop, LoopMode::kOffline);
  plan.scene = options->pair ? MakeScene(options->scene, *options->pair)
                             : LoadSceneFromOptions(options->scene);
  plan.configured = ConfigureMatcher(options->matcher);
  const ParameterSpec& spec = plan.configured.matcher->Spec();
  CheckDomains(spec, plan.configured.parameters);
  WarnIfSearchRangeTooSmall(plan.scene.pair, spec, plan.configured.parameters);
  plan.budget = options->loop.budget;
  plan.loop = BuildLoop(std::move(request), plan.scene.pair, plan.scene.horopter,
                        *plan.configured.matcher, plan.configured.parameters, plan.budget,
                        /*ground_truth_metrics=*/true);
  if (!options->warm_start.empty()) {
    const int n = static_cast<int>(plan.loop.actuators.size());
    plan.warm = ReadWarmStart(options->warm_start, plan.configured.name, plan.loop.actuators,
                              options->warm_start_points > 0 ? options->warm_start_points
                                                             : DefaultWarmStartPoints(n));
  }
}

std::string BoxText(const ParameterSpec& spec, const std::vector<Actuator>& actuators) {
  std::string out;
  for (const auto& a : actuators) {
    const Parameter& p = spec.Get(a.name);
    out += (out.empty() ? "" : ", ") + a.name + " " + p.Format(a.lo) + ".." + p.Format(a.hi);
  }
  return out;
}

void PrintPlan(const TunePlan& plan, std::uint64_t seed, std::ostream& log) {
  const StereoPair& pair = plan.scene.pair;
  const ParameterSpec& spec = plan.configured.matcher->Spec();
  const Loop& loop = plan.loop;
  ParameterSet fixed = plan.configured.parameters;
  for (const auto& a : loop.actuators) fixed.erase(a.name);
  log << "scene:      " << pair.name << " (" << pair.size().width << "x" << pair.size().height
      << (pair.ground_truth ? ", ground truth" : "") << (pair.camera ? ", camera" : "") << ")\n"
      << "horopter:   " << plan.scene.DescribeHoropter() << "\n";
  if (plan.recommended) {
    log << "preset:     " << plan.preset.name << " (recommended for " << plan.configured.name
        << " by its study, docs/results.md; --preset, --objective, --controller or --actuator "
           "choose otherwise)\n";
  }
  log << "matcher:    " << plan.configured.name << " " << FormatParameters(spec, fixed) << "\n"
      << "actuators:  " << BoxText(spec, loop.actuators) << "\n"
      << "objective:  " << DescribeObjective(loop.objective) << " (" << loop.objective_source
      << ")\n"
      << "controller: " << loop.controller_name;
  for (const auto& [k, v] : loop.controller_options) log << " " << k << "=" << v;
  if (plan.warm) {
    log << "\nwarm start: " << plan.warm->points.size() << " point"
        << (plan.warm->points.size() == 1 ? "" : "s") << " of " << plan.warm->file.string() << " ("
        << plan.warm->kind << "), measured first with the start";
  }
  log << "\nbudget:     " << plan.budget.max_evaluations << " evaluations"
      << (plan.budget.time_limit_seconds > 0
              ? ", " + FormatShort(plan.budget.time_limit_seconds) + " s"
              : std::string())
      << ", seed " << seed << "\n"
      << std::flush;
}

// The warm start as the journal's fingerprint and result.json record it.
Json WarmStartJson(const WarmStart& warm, const ParameterSpec& spec) {
  Json points = Json::array();
  for (const ParameterSet& p : warm.points) points.push_back(ParametersJson(spec, p));
  return {{"file", warm.file.string()}, {"kind", warm.kind}, {"points", points}};
}

// The journal: measurements of an earlier, killed run of the same settings. Its fingerprint is
// everything that determines the results (not the threads: EvaluateBatch gives the same trace on
// any number; not the folder or the plot).
std::unique_ptr<PlantJournal> OpenJournal(const TuneOptions& options, const TunePlan& plan,
                                          std::ostream* log) {
  const ParameterSpec& spec = plan.configured.matcher->Spec();
  Json run = {{"scene", SceneFingerprintJson(options.scene, plan.scene)},
                    {"matcher", plan.configured.name},
                    {"parameters", ParametersJson(spec, plan.configured.parameters)},
                    {"loop", LoopJson(plan.loop, spec)},
                    {"max_evaluations", plan.budget.max_evaluations},
                    {"time_limit_seconds", plan.budget.time_limit_seconds},
                    {"seed", options.loop.seed}};
  if (plan.warm) run["warm_start"] = WarmStartJson(*plan.warm, spec);
  const fs::path journal_path = options.out / kTuneJournalFile;
  if (options.fresh) {
    std::error_code ignored;
    fs::remove(journal_path, ignored);
  }
  auto journal = std::make_unique<PlantJournal>(journal_path, "tune", run);
  if (!journal->journal().note().empty()) {
    std::cerr << "note: " << journal->journal().note() << "\n";
  }
  if (journal->journal().start() != EvaluationJournal::Start::kResumed) {
    // A new journal: a result.json left in the folder is another run's (or predates journals).
    std::error_code ignored;
    fs::remove(options.out / "result.json", ignored);
  }
  if (journal->recorded() > 0) {
    if (log) {
      *log << "resume:     " << journal->recorded() << " measurements recorded by an earlier run ("
           << journal_path.string() << ") are replayed, not measured again\n";
    }
    if (plan.budget.time_limit_seconds > 0) {
      std::cerr << "note: --time-limit " << FormatShort(plan.budget.time_limit_seconds)
                << " s: replayed measurements take no time, so the resumed run may evaluate "
                   "more points than the killed one would have; it is not an exact replay\n";
    }
  }
  return journal;
}

// When no evaluated point costs less than the start (the parameters before tuning), the start is
// the result: a GT-free objective that cannot tell two points apart is no reason to move. True
// when the start was kept; false when a point beat it or the controller never evaluated it.
bool KeepStartUnlessBeaten(const MatcherPlant& plant, Summary* summary) {
  const std::vector<double> start = plant.DefaultPoint();
  for (const Evaluation& e : plant.trace()) {
    if (e.x != start) continue;
    if (summary->best_cost < e.cost.value) return false;
    summary->best_x = e.x;
    summary->best_cost = e.cost.value;
    summary->best_metrics = e.metrics;
    summary->best_parameters = plant.ToParameters(e.x);
    return true;
  }
  return false;
}

Summary Minimize(TunePlan& plan, const TuneOptions& options, PlantJournal* journal,
                 std::ostream* log) {
  MatcherPlant& plant = *plan.loop.plant;
  plant.set_measurement_store(journal);
  MinimizeOptions minimize;
  minimize.seed = options.loop.seed;
  std::optional<Progress> progress;
  if (options.progress) progress.emplace("tune", plan.budget.max_evaluations, "evaluations");
  long shown = 0;
  minimize.callback = [&](const IterationRecord&) {
    if (progress) progress->Advance(plant.evaluations() - shown);
    shown = plant.evaluations();
    return CallbackReturn::kContinue;
  };
  // SIGINT / SIGTERM: the measurement in flight finishes and is journaled, then the controller
  // ends with Cancelled; the rerun replays the journal along the controller's own path.
  plant.set_stop_flag(&StopFlag());
  Summary summary;
  try {
    if (plan.warm) ApplyWarmStart(*plan.warm, plant, &minimize);
    summary = RunController(*plan.loop.controller, plant, minimize);
  } catch (const Cancelled&) {
    if (progress) progress->Finish();
    ThrowIfStopRequested(
        "tune", journal == nullptr
                    ? "nothing is kept without --out"
                    : std::to_string(journal->recorded() + journal->measured()) +
                          " measurements are in " + journal->journal().path().string() +
                          "; run the same command again to resume (they are replayed, not "
                          "measured again)");
    throw;
  }
  if (progress) {
    progress->Advance(plant.evaluations() - shown);
    progress->Finish();
  }
  plant.set_measurement_store(nullptr);
  if (journal && journal->replayed() > 0 && log) {
    *log << "resumed:    " << journal->replayed() << " of " << plant.evaluations()
         << " measurements replayed from the journal, " << journal->measured() << " measured now\n";
  }
  if (!summary.IsSolutionUsable() || summary.best_x.empty()) {
    throw Error("controller '" + plan.loop.controller_name + "' ended with " +
                ToString(summary.termination) + ": " +
                (summary.message.empty() ? "no usable point" : summary.message) +
                (options.out.empty() ? "" : "; nothing written but the folder"));
  }
  // Every point degenerate (no valid disparity, or an objective metric undefined, at each): the
  // run is complete and its files are written, but its "best" is no better than any other point.
  if (summary.best_cost >= Objective::kDegenerateCost) {
    std::cerr << "warning: every point the controller evaluated is degenerate (cost "
              << FormatShort(Objective::kDegenerateCost)
              << "): no point gave the objective a value (no valid disparity, none in the "
                 "horopter, or an undefined metric); the images may give the matcher nothing to "
                 "match (textureless, black or saturated?) or the horopter may miss the scene; "
                 "trace.csv's note column says why for each point\n";
  }
  return summary;
}

// trace.csv: one row per plant call, memo hits included (cached = 1). Streamed row by row into
// the temporary file of the atomic write: a long run's table is never held as one string.
void WriteTraceCsv(const fs::path& path, const MatcherPlant& plant) {
  WriteAtomically(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw IoError("cannot write '" + path.string() + "': cannot open a file there");
    std::vector<std::string> row = {"index", "frame"};
    for (const auto& a : plant.actuators()) row.push_back(a.name);
    for (const auto& m : plant.metric_names()) row.push_back(m);
    for (const char* c : {"cost", "feasible", "cached", "seconds", "note"}) row.push_back(c);
    out << CsvRow(row);
    for (const Evaluation& e : plant.trace()) {
      row = {std::to_string(e.index), std::to_string(e.frame)};
      for (const auto& a : plant.actuators()) row.push_back(FormatNumber(e.actuators.at(a.name)));
      for (const auto& m : plant.metric_names()) {
        const auto it = e.metrics.find(m);
        row.push_back(it == e.metrics.end() ? "" : MetricCell(it->second));
      }
      row.push_back(FormatNumber(e.cost.value));
      row.push_back(e.cost.feasible ? "1" : "0");
      row.push_back(e.cached ? "1" : "0");
      row.push_back(FormatNumber(e.seconds));
      row.push_back(e.cost.note);
      out << CsvRow(row);
    }
    out.flush();
    if (!out) throw IoError("cannot write '" + path.string() + "' (disk full?)");
  });
}

// best_config.yaml: the run as it went (the resolved objective with its constraints, the
// controller and its options, budget, seed, horopter, camera, scene) with every parameter at the
// best.
RunConfig BestConfig(const TuneOptions& options, const TunePlan& plan, const ParameterSet& best) {
  const Loop& loop = plan.loop;
  const Scene& scene = plan.scene;
  RunConfig c;
  c.matcher = plan.configured.name;
  c.parameters = best;
  for (const auto& a : loop.actuators) c.actuators.push_back({a.name, a.lo, a.hi});
  c.objective = loop.objective.ToString();
  for (const auto& k : loop.objective.constraints()) c.constraints.push_back(k.ToString());
  if (loop.objective.penalty_weight() != Objective::kDefaultPenaltyWeight) {
    c.penalty_weight = loop.objective.penalty_weight();
  }
  c.controller = loop.controller_name;
  c.controller_options = loop.controller_options;
  c.max_evaluations = plan.budget.max_evaluations;
  c.time_limit_seconds = plan.budget.time_limit_seconds;
  c.threads = plan.budget.threads;
  c.seed = options.loop.seed;
  if (scene.horopter) {
    if (scene.horopter->zmin_m && scene.horopter->zmax_m) {
      c.horopter_m = std::make_pair(*scene.horopter->zmin_m, *scene.horopter->zmax_m);
    } else {
      c.horopter_px = std::make_pair(scene.horopter->dmin_px, scene.horopter->dmax_px);
    }
  }
  c.camera = scene.pair.camera;
  c.scene = options.scene.scene;
  return c;
}

void WritePlot(const TunePlan& plan, const fs::path& out_dir, std::vector<std::string>* written) {
  ConvergencePlotRequest plot;
  plot.csv = out_dir / "trace.csv";
  plot.png = out_dir / "convergence.png";
  plot.title = plan.scene.pair.name + ", " + plan.configured.name + ", " +
               plan.loop.controller_name + ": " + DescribeObjective(plan.loop.objective);
  plot.degenerate_cost = Objective::kDegenerateCost;
  const std::string why = PlotConvergence(plot);
  if (why.empty()) {
    written->push_back("convergence.png");
  } else {
    std::cerr << "warning: no convergence.png: " << why << "; trace.csv holds the run\n";
  }
}

// The exports and the match outputs at the best point. They need parameters the matcher accepts
// on this image; a run whose every point broke a rule has none (its best cost is the degenerate
// one).
void WriteExports(const TuneOptions& options, const TunePlan& plan, const ParameterSet& best,
                  double best_cost, std::vector<std::string>* written) {
  const StereoPair& pair = plan.scene.pair;
  const ConfiguredMatcher& configured = plan.configured;
  const fs::path& out_dir = options.out;
  std::string invalid;
  if (!configured.matcher->Spec().Validate(best, pair.size(), &invalid)) {
    std::cerr << "warning: the best point breaks a rule (" << invalid
              << "): no exports and no match outputs\n";
    return;
  }
  if (configured.matcher->WriteOpenCvYaml(best, out_dir / "best_opencv.yaml")) {
    written->push_back("best_opencv.yaml");
  } else {
    std::cerr << "note: no best_opencv.yaml: " << configured.name << " has no OpenCV counterpart\n";
  }
  const std::vector<RosParameter> ros = configured.matcher->Ros2Parameters(best);
  if (!ros.empty()) {
    WriteRos2ParameterFile(
        out_dir / "best_ros2.yaml", "disparity_node", ros,
        {"ROS 2 stereo_image_proc disparity_node parameters (" + configured.name + ")",
         "best of 'stereoloop tune' on " + pair.name + ": " +
             DescribeObjective(plan.loop.objective) + ", cost " + FormatShort(best_cost)});
    written->push_back("best_ros2.yaml");
  } else {
    std::cerr << "note: no best_ros2.yaml: " << configured.name
              << " has no ROS 2 stereo_image_proc mapping\n";
  }
  WriteConfig(BestConfig(options, plan, best), out_dir / "best_config.yaml");
  written->push_back("best_config.yaml");
  const std::vector<SelectedMetric> metrics =
      SelectMetrics({}, pair, plan.scene.roi, plan.scene.horopter, configured.matcher.get());
  const MatchOutput match =
      RunAndWriteMatch(plan.scene, *configured.matcher, configured.name, best, metrics, out_dir);
  written->insert(written->end(), match.written.begin(), match.written.end());
}

std::map<std::string, MetricValue> BestMetrics(const TunePlan& plan, const Summary& summary) {
  std::map<std::string, MetricValue> best_metrics = summary.best_metrics;
  if (best_metrics.empty() && plan.loop.plant->best()) {
    best_metrics = plan.loop.plant->best()->metrics;
  }
  return best_metrics;
}

Json ActuatorValuesJson(const TunePlan& plan, const ParameterSet& values) {
  const ParameterSpec& spec = plan.configured.matcher->Spec();
  Json out = Json::object();
  for (const auto& a : plan.loop.actuators) {
    out[a.name] = ParameterValueJson(spec.Get(a.name), values.at(a.name));
  }
  return out;
}

Json ResultJson(const TuneOptions& options, const TunePlan& plan, const Summary& summary,
                const std::vector<std::string>& written) {
  const ParameterSpec& spec = plan.configured.matcher->Spec();
  const MatcherPlant& plant = *plan.loop.plant;
  const ParameterSet best = plant.ToParameters(summary.best_x);
  const std::map<std::string, MetricValue> best_metrics = BestMetrics(plan, summary);
  Json metric_json = Json::object();
  Json undefined_json = Json::object();
  for (const auto& name : plant.metric_names()) {
    const auto it = best_metrics.find(name);
    AddMetricJson(name,
                  it == best_metrics.end() ? MetricValue::Undefined("not measured") : it->second,
                  &metric_json, &undefined_json);
  }
  Json result = {
      {"controller", plan.loop.controller_name},
      {"termination", ToString(summary.termination)},
      {"message", summary.message},
      {"best", ParametersJson(spec, best)},
      {"best_actuators", ActuatorValuesJson(plan, best)},
      {"cost", summary.best_cost},
      {"metrics", metric_json},
      {"undefined", undefined_json},
      {"evaluations", summary.evaluations},
      {"calls", summary.calls},
      {"wall_seconds", summary.wall_seconds},
      {"measuring_seconds", summary.measuring_seconds},
      {"controller_seconds", summary.controller_seconds},
      {"iterations", summary.iterations.size()},
  };
  const Json setup = LoopJson(plan.loop, spec);
  for (const auto& [key, value] : setup.items()) {
    if (key != "controller") result[key] = value;
  }
  const StereoPair& pair = plan.scene.pair;
  result["start_actuators"] = ActuatorValuesJson(plan, plant.ToParameters(plant.DefaultPoint()));
  result["scene"] = pair.name;
  result["image_size"] = {pair.size().width, pair.size().height};
  result["horopter"] = HoropterJson(plan.scene);
  result["matcher"] = plan.configured.name;
  result["seed"] = options.loop.seed;
  result["budget"] = {{"max_evaluations", plan.budget.max_evaluations},
                      {"time_limit_seconds", plan.budget.time_limit_seconds},
                      {"threads", plan.budget.threads}};
  if (plan.warm) result["warm_start"] = WarmStartJson(*plan.warm, spec);
  result["files"] = written;
  return result;
}

void PrintOutcome(const TunePlan& plan, const TuneOutcome& outcome, const fs::path& out_dir,
                  std::ostream& log) {
  const ParameterSpec& spec = plan.configured.matcher->Spec();
  const MatcherPlant& plant = *plan.loop.plant;
  const ParameterSet best = plant.ToParameters(outcome.summary.best_x);
  const ParameterSet start = plant.ToParameters(plant.DefaultPoint());
  const std::map<std::string, MetricValue> best_metrics = BestMetrics(plan, outcome.summary);
  log << outcome.summary.BriefReport() << "\n";
  std::string moved;
  for (const auto& a : plan.loop.actuators) {
    const Parameter& p = spec.Get(a.name);
    moved += (moved.empty() ? "" : " ") + a.name + "=" + p.Format(best.at(a.name)) + " (start " +
             p.Format(start.at(a.name)) + ")";
  }
  log << "best:       " << moved << "\n"
      << "parameters: " << FormatParameters(spec, best) << "\n"
      << "metrics:   ";
  for (const auto& name : plant.metric_names()) {
    const auto it = best_metrics.find(name);
    const bool have = it != best_metrics.end() && NonNumberReason(it->second).empty();
    log << " " << name << "=" << (have ? FormatShort(it->second.value) : "undefined");
  }
  log << "\n";
  if (!plan.loop.objective_note.empty()) {
    log << "note:       " << plan.loop.objective_note << "\n";
  }
  if (!out_dir.empty()) {
    log << "wrote:      " << out_dir.string() << "/{" << Join(outcome.written, ",") << "}\n";
  }
}

}  // namespace

bool TuneOptions::IsValid(std::string* error) const {
  if (!scene.IsValid(error, /*source_required=*/pair == nullptr) || !matcher.IsValid(error) ||
      !loop.IsValid(error)) {
    return false;
  }
  if (warm_start_points < 0) {
    if (error) *error = "--warm-start-points " + std::to_string(warm_start_points) + ": must be >= 0 (0 = 2n + 1)";
    return false;
  }
  if (warm_start_points > 0 && warm_start.empty()) {
    if (error) *error = "--warm-start-points needs --warm-start FILE";
    return false;
  }
  if (scene.roi.empty()) return true;
  // The plant measures over the whole image; a ROI would make tune's metrics disagree with what
  // the same parameters give in `match --roi`.
  if (error) *error = "--roi is not supported by tune: the loop evaluates the whole image";
  return false;
}

TuneOutcome RunTune(TuneOptions options, std::ostream* log) {
  std::string why;
  if (!options.IsValid(&why)) throw UsageError(why);
  TunePlan plan;
  Plan(&options, &plan);
  // Held until result.json is written: a second run into the folder fails at once.
  const std::unique_ptr<OutputLock> lock =
      options.out.empty() ? nullptr : LockOutputFolder(options.out, "tune");
  if (log) PrintPlan(plan, options.loop.seed, *log);
  std::unique_ptr<PlantJournal> journal;
  if (!options.out.empty()) journal = OpenJournal(options, plan, log);

  TuneOutcome outcome;
  outcome.summary = Minimize(plan, options, journal.get(), log);
  const MatcherPlant& plant = *plan.loop.plant;
  outcome.kept_start = KeepStartUnlessBeaten(plant, &outcome.summary);
  if (options.keep_trace) outcome.trace = plant.trace();
  if (!options.out.empty()) {
    const ParameterSet best = plant.ToParameters(outcome.summary.best_x);
    WriteTraceCsv(options.out / "trace.csv", plant);
    outcome.written.push_back("trace.csv");
    if (options.plot) WritePlot(plan, options.out, &outcome.written);
    WriteExports(options, plan, best, outcome.summary.best_cost, &outcome.written);
  }
  outcome.result = ResultJson(options, plan, outcome.summary, outcome.written);
  outcome.result["kept_start"] = outcome.kept_start;
  if (!options.out.empty()) {
    // Last, so that a folder with result.json holds a finished run.
    WriteTextAtomically(options.out / "result.json", DumpJson(outcome.result));
    outcome.written.push_back("result.json");
  }
  if (log) PrintOutcome(plan, outcome, options.out, *log);
  if (log && outcome.kept_start) {
    *log << "kept:       the start parameters: no evaluated point has a lower cost than the start "
            "(" << FormatShort(outcome.summary.best_cost) << ")\n";
  }
  return outcome;
}

}  // namespace stereoloop::experiments
