// stereoloop track: online adaptation over a sequence of pairs, one matcher run per frame, beside
// the open-loop baseline (the start parameters kept fixed) on the same frames.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli_common.h"
#include "commands.h"
#include "loop_options.h"
#include "run_flags.h"
#include "stereoloop/error.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/experiments/json_output.h"
#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/experiments/plot.h"
#include "stereoloop/experiments/progress.h"
#include "stereoloop/experiments/scene_options.h"
#include "stereoloop/io.h"
#include "stereoloop/metric_selection.h"
#include "stereoloop/sequence.h"

namespace fs = std::filesystem;

namespace stereoloop::cli {

namespace {

struct TrackOptions {
  SceneOptions scene;
  MatcherOptions matcher;
  LoopSpec loop;
  // --schedule TEXT: the photometric schedule that makes a sequence of the --scene pair
  // ("frames=30,exposure=1:0.4,..."); empty = PhotometricSchedule's defaults (30 unchanged frames).
  std::string schedule;
  // --sequence DIR: a folder of pairs, one subfolder per frame (instead of --scene).
  std::string sequence;
  // --out DIR: output folder, created if missing; nothing is written outside it.
  std::string out;
  // --no-plot: skip track.png.
  bool no_plot = false;

  bool IsValid(std::string* error) const {
    std::string why;
    if (!sequence.empty() && scene.HasSource()) {
      why = "give either --sequence DIR or --scene SPEC (with an optional --schedule), not both";
    } else if (!sequence.empty() && !schedule.empty()) {
      why = "--schedule goes with --scene; a --sequence folder brings its own frames";
    } else if (scene.IsValid(&why, /*source_required=*/sequence.empty()) && matcher.IsValid(&why) &&
               loop.IsValid(&why)) {
      if (!schedule.empty()) {
        try {
          PhotometricSchedule::Parse(schedule);
        } catch (const InvalidArgument& e) {
          why = std::string("--schedule: ") + e.what();
        }
      }
      if (why.empty() && out.empty()) why = "--out DIR is required (the folder the results go to)";
      if (why.empty() && !scene.roi.empty()) {
        why = "--roi is not supported by track: the loop evaluates the whole image";
      }
    }
    if (why.empty()) return true;
    if (error) *error = why;
    return false;
  }
};

struct FrameResult {
  Evaluation closed;  // At the controller's point.
  Evaluation fixed;   // At the start point.
};

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Mean over the frames where the metric has a finite value; null when none has.
Json MeanMetrics(const std::vector<std::string>& names, const std::vector<FrameResult>& frames,
                 bool fixed) {
  Json out = Json::object();
  for (const auto& name : names) {
    double sum = 0.0;
    int n = 0;
    for (const auto& f : frames) {
      const Evaluation& e = fixed ? f.fixed : f.closed;
      const auto it = e.metrics.find(name);
      if (it != e.metrics.end() && NonNumberReason(it->second).empty()) {
        sum += it->second.value;
        ++n;
      }
    }
    out[name] = n > 0 ? Json(sum / n) : Json(nullptr);
  }
  return out;
}

double MeanCost(const std::vector<FrameResult>& frames, bool fixed) {
  double sum = 0.0;
  for (const auto& f : frames) sum += (fixed ? f.fixed : f.closed).cost.value;
  return frames.empty() ? 0.0 : sum / static_cast<double>(frames.size());
}

int DegenerateFrames(const std::vector<FrameResult>& frames, bool fixed) {
  int n = 0;
  for (const auto& f : frames) n += (fixed ? f.fixed : f.closed).cost.degenerate ? 1 : 0;
  return n;
}

}  // namespace

int RunTrack(int argc, char** argv) {
  TrackOptions options;
  CLI::App app{
      "Adapt matcher parameters online: on each frame of a sequence the controller's "
      "point is evaluated once and its cost fed back (Start/Step). The same frames are "
      "also run with the start parameters fixed (open loop). Writes into --out: "
      "track.csv, track.png and result.json.",
      "stereoloop track"};
  AddSceneFlags(&app, &options.scene);
  AddMatcherFlags(&app, &options.matcher);
  AddLoopFlags(&app, &options.loop, LoopMode::kOnline);
  app.add_option("--schedule", options.schedule,
                 "Photometric schedule over the --scene pair, e.g. "
                 "frames=30,exposure=1:0.4,mismatch=1:1.3,step=20:1.5,noise=2 (default: 30 "
                 "unchanged frames)");
  app.add_option("--sequence", options.sequence,
                 "Folder of pairs, one subfolder per frame (instead of --scene)");
  app.add_option("--out", options.out, "Output folder (created)");
  app.add_flag("--no-plot", options.no_plot, "Do not draw track.png");
  ParseArguments(app, argc, argv);
  std::string error;
  RequireValid(options.IsValid(&error), error);
  Preset preset;
  if (ResolvePreset(&options.loop, LoopMode::kOnline, &preset)) {
    options.matcher.preset_set = preset.set;
  }
  LoopRequest request = PrepareLoop(options.loop, LoopMode::kOnline);

  // ---- the frames -----------------------------------------------------------------------------
  std::vector<StereoPair> frames;
  std::string scene_name;  // The base scene, or the sequence folder.
  Json source;
  if (!options.sequence.empty()) {
    SceneRequest scene_request;
    scene_request.gt_scale = options.scene.gt_scale;
    frames = LoadSequenceFolder(options.sequence, scene_request);
    for (const auto& note : frames.front().notes) std::cerr << "note: frame 0: " << note << "\n";
    scene_name = options.sequence;
    source = {{"sequence", options.sequence}, {"schedule", nullptr}};
  } else {
    const Scene base = LoadSceneFromOptions(options.scene);
    const PhotometricSchedule schedule = options.schedule.empty()
                                             ? PhotometricSchedule{}
                                             : PhotometricSchedule::Parse(options.schedule);
    for (int t = 0; t < schedule.frames; ++t)
      frames.push_back(ApplySchedule(base.pair, schedule, t));
    scene_name = base.pair.name;
    source = {{"sequence", nullptr}, {"schedule", schedule.ToString()}};
  }
  if (frames.empty()) throw InvalidArgument("the sequence has no frame");
  const int frame_count = static_cast<int>(frames.size());
  bool every_frame_has_gt = true;
  for (const auto& f : frames) every_frame_has_gt = every_frame_has_gt && f.ground_truth;
  const Scene first = MakeScene(options.scene, frames.front());

  ConfiguredMatcher configured = ConfigureMatcher(options.matcher);
  const ParameterSpec& spec = configured.matcher->Spec();
  CheckDomains(spec, configured.parameters);
  WarnIfSearchRangeTooSmall(first.pair, spec, configured.parameters);
  PlantBudget budget;
  budget.max_evaluations = frame_count;  // One evaluation per frame.
  budget.threads = 1;
  Loop loop = BuildLoop(std::move(request), first.pair, first.horopter, *configured.matcher,
                        configured.parameters, budget, every_frame_has_gt);
  MatcherPlant& plant = *loop.plant;
  MatcherPlant::Options fixed_options;
  fixed_options.budget = budget;
  fixed_options.extra_metrics = loop.extra_metrics;
  fixed_options.horopter = first.horopter;
  MatcherPlant fixed_plant(first.pair, configured.matcher->Clone(), configured.parameters,
                           loop.actuators, loop.objective, fixed_options);
  const fs::path out_dir(options.out);
  EnsureOutputDirectory(out_dir);

  std::cout << "frames:     " << frame_count << " of " << first.pair.size().width << "x"
            << first.pair.size().height << " from "
            << (options.sequence.empty()
                    ? source["schedule"].get<std::string>() + " over " + scene_name
                    : options.sequence)
            << (every_frame_has_gt ? " (ground truth)" : "") << "\n"
            << "horopter:   " << first.DescribeHoropter() << "\n"
            << "matcher:    " << configured.name << "\n"
            << "objective:  " << DescribeObjective(loop.objective) << " (" << loop.objective_source
            << ")\n"
            << "controller: " << loop.controller_name;
  for (const auto& [k, v] : loop.controller_options) std::cout << " " << k << "=" << v;
  std::cout << "\n" << std::flush;

  // ---- online adaptation, and the open loop on the same frames --------------------------------
  const std::vector<double> x0 = plant.DefaultPoint();
  std::vector<FrameResult> results;
  Progress progress("track", frame_count, "frames");
  std::vector<double> x = loop.controller->Start(plant, x0);
  for (int t = 0; t < frame_count; ++t) {
    plant.SetFrame(frames[static_cast<std::size_t>(t)], t);
    fixed_plant.SetFrame(frames[static_cast<std::size_t>(t)], t);
    FrameResult r{plant.Evaluate(x), fixed_plant.Evaluate(x0)};
    if (t + 1 < frame_count) x = loop.controller->Step(r.closed.cost.value);
    results.push_back(std::move(r));
    progress.Advance();
  }
  progress.Finish();
  const double wall = plant.elapsed_seconds();

  // ---- track.csv ------------------------------------------------------------------------------
  const std::vector<std::string>& metric_names = plant.metric_names();
  std::vector<std::string> header = {"frame"};
  for (const char* prefix : {"", "fixed_"}) {
    for (const auto& a : loop.actuators) header.push_back(prefix + a.name);
    for (const auto& m : metric_names) header.push_back(prefix + m);
    header.push_back(std::string(prefix) + "cost");
  }
  std::string csv = CsvRow(header);
  for (const auto& r : results) {
    std::vector<std::string> row = {std::to_string(r.closed.frame)};
    for (const Evaluation* e : {&r.closed, &r.fixed}) {
      for (const auto& a : loop.actuators) row.push_back(FormatNumber(e->actuators.at(a.name)));
      for (const auto& m : metric_names) {
        const auto it = e->metrics.find(m);
        row.push_back(it == e->metrics.end() ? "" : MetricCell(it->second));
      }
      row.push_back(FormatNumber(e->cost.value));
    }
    csv += CsvRow(row);
  }
  std::vector<std::string> written;
  WriteTextAtomically(out_dir / "track.csv", csv);
  written.push_back("track.csv");

  // ---- track.png ------------------------------------------------------------------------------
  std::string gt_metric;
  for (const auto& m : loop.extra_metrics) {
    if (gt_metric.empty() || m == "gt-bad-2") gt_metric = m;
  }
  if (!options.no_plot) {
    TrackPlotRequest plot;
    plot.csv = out_dir / "track.csv";
    plot.png = out_dir / "track.png";
    for (const auto& a : loop.actuators) plot.actuators.push_back(a.name);
    plot.gt_metric = gt_metric;
    plot.title = scene_name + ", " + configured.name + ", " + loop.controller_name + ": " +
                 DescribeObjective(loop.objective);
    plot.degenerate_cost = Objective::kDegenerateCost;
    const std::string why = PlotTrack(plot);
    if (why.empty()) {
      written.push_back("track.png");
    } else {
      std::cerr << "warning: no track.png: " << why << "; track.csv holds the run\n";
    }
  }

  // ---- result.json ----------------------------------------------------------------------------
  const auto actuator_json = [&](const ParameterSet& values) {
    Json out = Json::object();
    for (const auto& a : loop.actuators) {
      out[a.name] = ParameterValueJson(spec.Get(a.name), values.at(a.name));
    }
    return out;
  };
  const Evaluation& last = results.back().closed;
  Json result = LoopJson(loop, spec);
  result["frames"] = frame_count;
  result["source"] = source;
  result["scene"] = scene_name;
  result["image_size"] = {first.pair.size().width, first.pair.size().height};
  result["horopter"] = HoropterJson(first);
  result["matcher"] = configured.name;
  result["mean_cost"] = MeanCost(results, false);
  result["fixed_mean_cost"] = MeanCost(results, true);
  result["degenerate_frames"] = DegenerateFrames(results, false);
  result["fixed_degenerate_frames"] = DegenerateFrames(results, true);
  result["mean_metrics"] = MeanMetrics(metric_names, results, false);
  result["fixed_mean_metrics"] = MeanMetrics(metric_names, results, true);
  result["start_actuators"] = actuator_json(results.front().fixed.actuators);
  result["final_actuators"] = actuator_json(last.actuators);
  result["final_parameters"] = ParametersJson(spec, plant.ToParameters(last.x));
  result["wall_seconds"] = wall;
  result["files"] = written;
  WriteTextAtomically(out_dir / "result.json", DumpJson(result));
  written.push_back("result.json");

  std::cout << "mean cost:  " << Number(MeanCost(results, false)) << " closed loop, "
            << Number(MeanCost(results, true)) << " open loop (start parameters fixed)\n";
  if (!gt_metric.empty()) {
    const Json closed = result["mean_metrics"][gt_metric];
    const Json open = result["fixed_mean_metrics"][gt_metric];
    std::cout << "mean " << gt_metric << ": "
              << (closed.is_null() ? "undefined" : Number(closed.get<double>())) << " closed, "
              << (open.is_null() ? "undefined" : Number(open.get<double>())) << " open\n";
  }
  std::string final_text;
  for (const auto& a : loop.actuators) {
    const Parameter& p = spec.Get(a.name);
    final_text += (final_text.empty() ? "" : " ") + a.name + "=" +
                  p.Format(last.actuators.at(a.name)) + " (start " +
                  p.Format(results.front().fixed.actuators.at(a.name)) + ")";
  }
  std::cout << "final:      " << final_text << "\n";
  if (!loop.objective_note.empty()) std::cout << "note:       " << loop.objective_note << "\n";
  std::cout << "wrote:      " << out_dir.string() << "/{" << Join(written, ",") << "}\n";
  return kExitOk;
}

}  // namespace stereoloop::cli
