// stereoloop tune: a controller minimises the objective over the actuators on one scene; writes
// the result, the trace, a convergence plot, the exports and the match outputs at the best.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "cli_common.h"
#include "run_flags.h"
#include "commands.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/experiments/json_output.h"
#include "loop_options.h"
#include "stereoloop/experiments/match_output.h"
#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/metric_selection.h"
#include "stereoloop/experiments/parameter_config.h"
#include "stereoloop/experiments/plant_journal.h"
#include "stereoloop/experiments/plot.h"
#include "stereoloop/experiments/progress.h"
#include "stereoloop/experiments/ros2_yaml.h"
#include "stereoloop/experiments/run_fingerprint.h"
#include "stereoloop/experiments/scene_options.h"
#include "stereoloop/config.h"
#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/summary.h"

namespace fs = std::filesystem;

namespace stereoloop::cli {

namespace {

struct TuneOptions {
  SceneOptions scene;
  MatcherOptions matcher;
  LoopSpec loop;
  // --out DIR: output folder, created if missing; nothing is written outside it.
  std::string out;
  // --no-plot: skip convergence.png.
  bool no_plot = false;
  // --fresh: ignore (and replace) the journal of an earlier run in --out.
  bool fresh = false;

  bool IsValid(std::string* error) const {
    if (!scene.IsValid(error) || !matcher.IsValid(error) || !loop.IsValid(error)) return false;
    std::string why;
    if (out.empty()) {
      why = "--out DIR is required (the folder the results go to)";
    } else if (!scene.roi.empty()) {
      // The plant measures over the whole image; a ROI would make tune's metrics disagree with
      // what the same parameters give in `match --roi`.
      why = "--roi is not supported by tune: the loop evaluates the whole image";
    }
    if (why.empty()) return true;
    if (error) *error = why;
    return false;
  }
};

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

// The journal of measurements: tune.journal.jsonl in the output folder.
constexpr const char* kJournalFile = "tune.journal.jsonl";

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string BoxText(const ParameterSpec& spec, const std::vector<Actuator>& actuators) {
  std::string out;
  for (const auto& a : actuators) {
    const Parameter& p = spec.Get(a.name);
    out += (out.empty() ? "" : ", ") + a.name + " " + p.Format(a.lo) + ".." + p.Format(a.hi);
  }
  return out;
}

// best_config.yaml: the run as it went (the resolved objective with its constraints, the controller
// and its options, budget, seed, horopter, camera, scene) with every parameter at the best.
RunConfig BestConfig(const TuneOptions& options, const std::string& matcher,
                     const ParameterSet& best, const Loop& loop, const Scene& scene,
                     const PlantBudget& budget) {
  RunConfig c;
  c.matcher = matcher;
  c.parameters = best;
  for (const auto& a : loop.actuators) c.actuators.push_back({a.name, a.lo, a.hi});
  c.objective = loop.objective.ToString();
  for (const auto& k : loop.objective.constraints()) c.constraints.push_back(k.ToString());
  if (loop.objective.penalty_weight() != Objective::kDefaultPenaltyWeight) {
    c.penalty_weight = loop.objective.penalty_weight();
  }
  c.controller = loop.controller_name;
  c.controller_options = loop.controller_options;
  c.max_evaluations = budget.max_evaluations;
  c.time_limit_seconds = budget.time_limit_seconds;
  c.threads = budget.threads;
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

}  // namespace

int RunTune(int argc, char** argv) {
  TuneOptions options;
  CLI::App app{
      "Tune matcher parameters in closed loop: the controller moves the --actuator "
      "parameters to minimise the objective on one scene. Writes into --out: "
      "result.json, trace.csv, convergence.png, best_config.yaml (the whole run at the best "
      "parameters; read it back with --config), best_opencv.yaml, best_ros2.yaml and the "
      "files of 'stereoloop match' at the best parameters. Every measurement is appended to "
      "tune.journal.jsonl as it finishes: a rerun of the same command after a kill replays "
      "those and measures only the rest.",
      "stereoloop tune"};
  AddSceneFlags(&app, &options.scene);
  AddMatcherFlags(&app, &options.matcher);
  AddLoopFlags(&app, &options.loop, LoopMode::kOffline);
  app.add_option("--out", options.out, "Output folder (created)");
  app.add_flag("--no-plot", options.no_plot, "Do not draw convergence.png");
  app.add_flag("--fresh", options.fresh,
               "Start over: ignore the tune.journal.jsonl an earlier run left in --out");
  ParseArguments(app, argc, argv);
  std::string matcher_name = options.matcher.matcher;
  if (!options.matcher.config.empty()) {
    // A stereoloop config (e.g. an earlier run's best_config.yaml) fills in the flags not given:
    // flags > config file > --preset (or the matcher's recommended one) > built-in defaults.
    const ParameterConfig config =
        ReadParameterConfig(options.matcher.config, options.matcher.matcher);
    if (matcher_name.empty()) matcher_name = config.matcher;
    if (config.run) {
      ApplyRunConfigToScene(*config.run, app, &options.scene);
      RunConfig run = *config.run;
      if (!options.matcher.matcher.empty()) run.matcher = options.matcher.matcher;
      ApplyRunConfigToLoop(run, options.matcher.config, app, &options.loop);
    }
  }
  std::string error;
  RequireValid(options.IsValid(&error), error);
  // No loop chosen at all: the objective study's recommendation for this matcher, if any.
  options.loop.matcher = matcher_name;
  Preset preset;
  bool recommended = false;
  if (ResolvePreset(&options.loop, LoopMode::kOffline, &preset, &recommended)) {
    options.matcher.preset_set = preset.set;
  }

  // Names first (controller, options, metrics), then the scene and what depends on it; all of it
  // before the output folder is made or a matcher runs.
  LoopRequest request = PrepareLoop(options.loop, LoopMode::kOffline);
  const Scene scene = LoadSceneFromOptions(options.scene);
  const StereoPair& pair = scene.pair;
  ConfiguredMatcher configured = ConfigureMatcher(options.matcher);
  const ParameterSpec& spec = configured.matcher->Spec();
  CheckDomains(spec, configured.parameters);
  WarnIfSearchRangeTooSmall(pair, spec, configured.parameters);
  const PlantBudget budget = options.loop.budget;
  Loop loop = BuildLoop(std::move(request), pair, scene.horopter, *configured.matcher,
                        configured.parameters, budget, /*ground_truth_metrics=*/true);
  MatcherPlant& plant = *loop.plant;
  const fs::path out_dir(options.out);
  EnsureOutputDirectory(out_dir);

  ParameterSet fixed = configured.parameters;
  for (const auto& a : loop.actuators) fixed.erase(a.name);
  std::cout << "scene:      " << pair.name << " (" << pair.size().width << "x" << pair.size().height
            << (pair.ground_truth ? ", ground truth" : "") << (pair.camera ? ", camera" : "")
            << ")\n"
            << "horopter:   " << scene.DescribeHoropter() << "\n";
  if (recommended) {
    std::cout << "preset:     " << preset.name << " (recommended for " << configured.name
              << " by the objective study; --preset, --objective, --controller or --actuator "
                 "choose otherwise)\n";
  }
  std::cout << "matcher:    " << configured.name << " " << FormatParameters(spec, fixed) << "\n"
            << "actuators:  " << BoxText(spec, loop.actuators) << "\n"
            << "objective:  " << DescribeObjective(loop.objective) << " (" << loop.objective_source
            << ")\n"
            << "controller: " << loop.controller_name;
  for (const auto& [k, v] : loop.controller_options) std::cout << " " << k << "=" << v;
  std::cout << "\nbudget:     " << budget.max_evaluations << " evaluations"
            << (budget.time_limit_seconds > 0 ? ", " + Number(budget.time_limit_seconds) + " s"
                                              : std::string())
            << ", seed " << options.loop.seed << "\n"
            << std::flush;

  // ---- the journal: measurements of an earlier, killed run of the same settings ---------------
  // Everything that determines the results (not --threads: EvaluateBatch gives the same trace on
  // any number; not --out or --no-plot).
  const Json run = {{"scene", SceneFingerprintJson(options.scene, scene)},
                    {"matcher", configured.name},
                    {"parameters", ParametersJson(spec, configured.parameters)},
                    {"loop", LoopJson(loop, spec)},
                    {"max_evaluations", budget.max_evaluations},
                    {"time_limit_seconds", budget.time_limit_seconds},
                    {"seed", options.loop.seed}};
  const fs::path journal_path = out_dir / kJournalFile;
  if (options.fresh) {
    std::error_code ignored;
    fs::remove(journal_path, ignored);
  }
  PlantJournal journal(journal_path, "tune", run);
  if (!journal.journal().note().empty()) std::cerr << "note: " << journal.journal().note() << "\n";
  if (journal.journal().start() != EvaluationJournal::Start::kResumed) {
    // A new journal: a result.json left in the folder is another run's (or predates journals).
    std::error_code ignored;
    fs::remove(out_dir / "result.json", ignored);
  }
  if (journal.recorded() > 0) {
    std::cout << "resume:     " << journal.recorded() << " measurements recorded by an earlier run ("
              << journal_path.string() << ") are replayed, not measured again\n";
    if (budget.time_limit_seconds > 0) {
      std::cerr << "note: --time-limit " << Number(budget.time_limit_seconds)
                << " s: replayed measurements take no time, so the resumed run may evaluate "
                   "more points than the killed one would have; it is not an exact replay\n";
    }
  }
  plant.set_measurement_store(&journal);

  // ---- the loop -----------------------------------------------------------------------------
  MinimizeOptions minimize;
  minimize.seed = options.loop.seed;
  Progress progress("tune", budget.max_evaluations, "evaluations");
  long shown = 0;
  minimize.callback = [&](const IterationRecord&) {
    progress.Advance(plant.evaluations() - shown);
    shown = plant.evaluations();
    return CallbackReturn::kContinue;
  };
  Summary summary = loop.controller->Minimize(plant, minimize);
  progress.Advance(plant.evaluations() - shown);
  progress.Finish();
  plant.set_measurement_store(nullptr);
  if (journal.replayed() > 0) {
    std::cout << "resumed:    " << journal.replayed() << " of " << plant.evaluations()
              << " measurements replayed from the journal, " << journal.measured()
              << " measured now\n";
  }
  if (!summary.IsSolutionUsable() || summary.best_x.empty()) {
    throw Error("controller '" + loop.controller_name + "' ended with " +
                ToString(summary.termination) + ": " +
                (summary.message.empty() ? "no usable point" : summary.message) +
                "; nothing written but the folder");
  }

  // Every point degenerate (no valid disparity, or an objective metric undefined, at each): the
  // run is complete and its files are written, but its "best" is no better than any other point.
  if (summary.best_cost >= Objective::kDegenerateCost) {
    std::cerr << "warning: every point the controller evaluated is degenerate (cost "
              << Number(Objective::kDegenerateCost)
              << "): no point gave the objective a value (no valid disparity, none in the "
                 "horopter, or an undefined metric); the images may give the matcher nothing to "
                 "match (textureless, black or saturated?) or the horopter may miss the scene; "
                 "trace.csv's note column says why for each point\n";
  }

  // ---- results --------------------------------------------------------------------------------
  const ParameterSet best = plant.ToParameters(summary.best_x);
  std::map<std::string, MetricValue> best_metrics = summary.best_metrics;
  if (best_metrics.empty() && plant.best()) best_metrics = plant.best()->metrics;
  std::vector<std::string> written;
  WriteTraceCsv(out_dir / "trace.csv", plant);
  written.push_back("trace.csv");
  if (!options.no_plot) {
    ConvergencePlotRequest plot;
    plot.csv = out_dir / "trace.csv";
    plot.png = out_dir / "convergence.png";
    plot.title = pair.name + ", " + configured.name + ", " + loop.controller_name + ": " +
                 DescribeObjective(loop.objective);
    plot.degenerate_cost = Objective::kDegenerateCost;
    const std::string why = PlotConvergence(plot);
    if (why.empty()) {
      written.push_back("convergence.png");
    } else {
      std::cerr << "warning: no convergence.png: " << why << "; trace.csv holds the run\n";
    }
  }

  // Exports and match outputs need parameters the matcher accepts on this image; a run whose
  // every point broke a rule has none (its best cost is the degenerate one).
  std::string invalid;
  const bool best_valid = spec.Validate(best, pair.size(), &invalid);
  if (!best_valid) {
    std::cerr << "warning: the best point breaks a rule (" << invalid
              << "): no exports and no match outputs\n";
  } else {
    if (configured.matcher->WriteOpenCvYaml(best, out_dir / "best_opencv.yaml")) {
      written.push_back("best_opencv.yaml");
    } else {
      std::cerr << "note: no best_opencv.yaml: " << configured.name
                << " has no OpenCV counterpart\n";
    }
    const std::vector<RosParameter> ros = configured.matcher->Ros2Parameters(best);
    if (!ros.empty()) {
      WriteRos2ParameterFile(
          out_dir / "best_ros2.yaml", "disparity_node", ros,
          {"ROS 2 stereo_image_proc disparity_node parameters (" + configured.name + ")",
           "best of 'stereoloop tune' on " + pair.name + ": " + DescribeObjective(loop.objective) +
               ", cost " + Number(summary.best_cost)});
      written.push_back("best_ros2.yaml");
    } else {
      std::cerr << "note: no best_ros2.yaml: " << configured.name
                << " has no ROS 2 stereo_image_proc mapping\n";
    }
    WriteConfig(BestConfig(options, configured.name, best, loop, scene, budget),
                out_dir / "best_config.yaml");
    written.push_back("best_config.yaml");
    const std::vector<SelectedMetric> metrics =
        SelectMetrics({}, pair, scene.roi, scene.horopter, configured.matcher.get());
    const MatchOutput match =
        RunAndWriteMatch(scene, *configured.matcher, configured.name, best, metrics, out_dir);
    written.insert(written.end(), match.written.begin(), match.written.end());
  }

  Json metric_json = Json::object();
  Json undefined_json = Json::object();
  for (const auto& name : plant.metric_names()) {
    const auto it = best_metrics.find(name);
    AddMetricJson(name,
                  it == best_metrics.end() ? MetricValue::Undefined("not measured") : it->second,
                  &metric_json, &undefined_json);
  }
  Json actuator_values = Json::object();
  for (const auto& a : loop.actuators) {
    actuator_values[a.name] = ParameterValueJson(spec.Get(a.name), best.at(a.name));
  }
  Json start_values = Json::object();
  const ParameterSet start = plant.ToParameters(plant.DefaultPoint());
  for (const auto& a : loop.actuators) {
    start_values[a.name] = ParameterValueJson(spec.Get(a.name), start.at(a.name));
  }
  Json result = {
      {"controller", loop.controller_name},
      {"termination", ToString(summary.termination)},
      {"message", summary.message},
      {"best", ParametersJson(spec, best)},
      {"best_actuators", actuator_values},
      {"cost", summary.best_cost},
      {"metrics", metric_json},
      {"undefined", undefined_json},
      {"evaluations", summary.evaluations},
      {"calls", summary.calls},
      {"wall_seconds", summary.wall_seconds},
      {"iterations", summary.iterations.size()},
  };
  const Json setup = LoopJson(loop, spec);
  for (const auto& [key, value] : setup.items()) {
    if (key != "controller") result[key] = value;
  }
  result["start_actuators"] = start_values;
  result["scene"] = pair.name;
  result["image_size"] = {pair.size().width, pair.size().height};
  result["horopter"] = HoropterJson(scene);
  result["matcher"] = configured.name;
  result["seed"] = options.loop.seed;
  result["budget"] = {{"max_evaluations", budget.max_evaluations},
                      {"time_limit_seconds", budget.time_limit_seconds},
                      {"threads", budget.threads}};
  result["files"] = written;
  // Last, so that a folder with result.json holds a finished run.
  WriteTextAtomically(out_dir / "result.json", DumpJson(result));
  written.push_back("result.json");

  std::cout << summary.BriefReport() << "\n";
  std::string moved;
  for (const auto& a : loop.actuators) {
    const Parameter& p = spec.Get(a.name);
    moved += (moved.empty() ? "" : " ") + a.name + "=" + p.Format(best.at(a.name)) + " (start " +
             p.Format(start.at(a.name)) + ")";
  }
  std::cout << "best:       " << moved << "\n"
            << "parameters: " << FormatParameters(spec, best) << "\n"
            << "metrics:   ";
  for (const auto& name : plant.metric_names()) {
    const auto it = best_metrics.find(name);
    const bool have = it != best_metrics.end() && NonNumberReason(it->second).empty();
    std::cout << " " << name << "=" << (have ? Number(it->second.value) : "undefined");
  }
  std::cout << "\n";
  if (!loop.objective_note.empty()) std::cout << "note:       " << loop.objective_note << "\n";
  std::cout << "wrote:      " << out_dir.string() << "/{" << Join(written, ",") << "}\n";
  return kExitOk;
}

}  // namespace stereoloop::cli
