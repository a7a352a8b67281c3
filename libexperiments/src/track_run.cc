#include "stereoloop/experiments/track_run.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <system_error>

#include "stereoloop/error.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/experiments/output_lock.h"
#include "stereoloop/experiments/plant_journal.h"
#include "stereoloop/experiments/plot.h"
#include "stereoloop/experiments/progress.h"
#include "stereoloop/experiments/run_fingerprint.h"
#include "stereoloop/experiments/stop_request.h"
#include "stereoloop/io.h"
#include "stereoloop/metric_selection.h"
#include "stereoloop/sequence.h"
#include "stereoloop/text.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

// The checkpoint journals in the output folder: the closed loop's and the open loop's.
constexpr const char* kClosedJournal = "track.journal.jsonl";
constexpr const char* kOpenJournal = "track.open-loop.journal.jsonl";

struct FrameResult {
  Evaluation closed;  // At the controller's point.
  Evaluation fixed;   // At the start point.
  // Wall time of the frame [ms]: the closed loop's (adaptation and its measurements included)
  // and the open loop's measurement of the start point, metrics included in both.
  double closed_ms = 0.0;
  double fixed_ms = 0.0;
};

double MeanMs(const std::vector<FrameResult>& frames, bool fixed) {
  double sum = 0.0;
  for (const auto& f : frames) sum += fixed ? f.fixed_ms : f.closed_ms;
  return frames.empty() ? 0.0 : sum / static_cast<double>(frames.size());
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

// The frames, the scene of the first, the matcher and the loop, and the open-loop plant.
struct TrackPlan {
  std::vector<StereoPair> frames;
  std::vector<SkippedFrame> skipped;  // Frames of the folder left out (--skip-bad-frames).
  std::string scene_name;  // The base scene, or the sequence folder.
  Json source;
  bool every_frame_has_gt = true;
  Scene first;
  ConfiguredMatcher configured;
  Loop loop;
  std::unique_ptr<MatcherPlant> fixed_plant;
  std::vector<int> resets;  // Frames at which the size changed and the adaptation restarted.
};

void LoadFrames(const TrackOptions& options, TrackPlan* plan) {
  if (!options.sequence.empty()) {
    SceneRequest scene_request;
    scene_request.gt_scale = options.scene.gt_scale;
    plan->frames = LoadSequenceFolder(options.sequence, scene_request,
                                      options.skip_bad_frames ? &plan->skipped : nullptr);
    for (const SkippedFrame& f : plan->skipped) {
      std::cerr << "note: --skip-bad-frames: frame '" << f.frame << "' left out: " << f.reason
                << "\n";
    }
    for (const auto& note : plan->frames.front().notes) {
      std::cerr << "note: frame 0: " << note << "\n";
    }
    plan->scene_name = options.sequence;
    plan->source = {{"sequence", options.sequence}, {"schedule", nullptr}};
  } else {
    const Scene base = LoadSceneFromOptions(options.scene);
    const PhotometricSchedule schedule = options.schedule.empty()
                                             ? PhotometricSchedule{}
                                             : PhotometricSchedule::Parse(options.schedule);
    for (int t = 0; t < schedule.frames; ++t) {
      plan->frames.push_back(ApplySchedule(base.pair, schedule, t));
    }
    plan->scene_name = base.pair.name;
    plan->source = {{"sequence", nullptr}, {"schedule", schedule.ToString()}};
  }
  if (plan->frames.empty()) throw InvalidArgument("the sequence has no frame");
  for (const auto& f : plan->frames) {
    plan->every_frame_has_gt = plan->every_frame_has_gt && f.ground_truth;
  }
}

// `plan` is filled in place: its plants refer to its first frame's pair.
void Plan(TrackOptions* options, TrackPlan* plan) {
  Preset preset;
  // With no loop part chosen, the matcher's online preset (bm-online for fast-bm).
  if (options->loop.matcher.empty()) options->loop.matcher = options->matcher.matcher;
  if (ResolvePreset(&options->loop, LoopMode::kOnline, &preset)) {
    options->matcher.preset_set = preset.set;
  }
  LoopRequest request = PrepareLoop(options->loop, LoopMode::kOnline);
  LoadFrames(*options, plan);
  plan->first = MakeScene(options->scene, plan->frames.front());
  plan->configured = ConfigureMatcher(options->matcher);
  const ParameterSpec& spec = plan->configured.matcher->Spec();
  CheckDomains(spec, plan->configured.parameters);
  WarnIfSearchRangeTooSmall(plan->first.pair, spec, plan->configured.parameters);
  PlantBudget budget;
  // One evaluation per frame; a controller that searches each frame bounds its own.
  budget.max_evaluations = request.controller->SearchesEachFrame()
                               ? std::numeric_limits<int>::max() / 2
                               : static_cast<int>(plan->frames.size());
  budget.threads = 1;
  plan->loop = BuildLoop(std::move(request), plan->first.pair, plan->first.horopter,
                         *plan->configured.matcher, plan->configured.parameters, budget,
                         plan->every_frame_has_gt);
  MatcherPlant::Options fixed_options;
  fixed_options.budget = budget;
  fixed_options.extra_metrics = plan->loop.extra_metrics;
  fixed_options.horopter = plan->first.horopter;
  plan->fixed_plant = std::make_unique<MatcherPlant>(
      plan->first.pair, plan->configured.matcher->Clone(), plan->configured.parameters,
      plan->loop.actuators, plan->loop.objective, fixed_options);
}

void PrintPlan(const TrackOptions& options, const TrackPlan& plan, std::ostream& log) {
  const Loop& loop = plan.loop;
  log << "frames:     " << plan.frames.size() << " of " << plan.first.pair.size().width << "x"
      << plan.first.pair.size().height << " from "
      << (options.sequence.empty()
              ? plan.source["schedule"].get<std::string>() + " over " + plan.scene_name
              : options.sequence)
      << (plan.every_frame_has_gt ? " (ground truth)" : "") << "\n"
      << "horopter:   " << plan.first.DescribeHoropter() << "\n"
      << "matcher:    " << plan.configured.name << "\n"
      << "objective:  " << DescribeObjective(loop.objective) << " (" << loop.objective_source
      << ")\n"
      << "controller: " << loop.controller_name;
  for (const auto& [k, v] : loop.controller_options) log << " " << k << "=" << v;
  log << "\n" << std::flush;
}

// The journals: the measurements of an earlier, killed run of the same settings, one for the
// closed loop and one for the open loop. The fingerprint is everything that determines them:
// every frame's content, the matcher, its parameters, the loop and the seed.
struct TrackJournals {
  std::unique_ptr<PlantJournal> closed;
  std::unique_ptr<PlantJournal> open;
};

TrackJournals OpenJournals(const TrackOptions& options, const TrackPlan& plan, std::ostream* log) {
  const ParameterSpec& spec = plan.configured.matcher->Spec();
  const Json run = {{"first", SceneFingerprintJson(options.scene, plan.first)},
                    {"frames", FramesFingerprintJson(plan.frames)},
                    {"source", plan.source},
                    {"matcher", plan.configured.name},
                    {"parameters", ParametersJson(spec, plan.configured.parameters)},
                    {"loop", LoopJson(plan.loop, spec)},
                    {"seed", options.loop.seed}};
  const fs::path out_dir(options.out);
  TrackJournals journals;
  journals.closed = std::make_unique<PlantJournal>(out_dir / kClosedJournal, "track", run);
  journals.open = std::make_unique<PlantJournal>(out_dir / kOpenJournal, "track", run);
  for (const PlantJournal* j : {journals.closed.get(), journals.open.get()}) {
    if (!j->journal().note().empty()) std::cerr << "note: " << j->journal().note() << "\n";
  }
  if (journals.closed->journal().start() != EvaluationJournal::Start::kResumed) {
    // A new journal: a result.json left in the folder is another run's (or predates journals).
    std::error_code ignored;
    fs::remove(out_dir / "result.json", ignored);
  }
  const int recorded = journals.closed->recorded() + journals.open->recorded();
  if (recorded > 0 && log) {
    *log << "resume:     " << recorded << " measurements recorded by an earlier run are replayed, "
         << "not measured again\n";
  }
  return journals;
}

// Online adaptation, and the open loop on the same frames.
std::vector<FrameResult> RunFrames(const TrackOptions& options, TrackPlan& plan,
                                   const TrackJournals& journals) {
  MatcherPlant& plant = *plan.loop.plant;
  MatcherPlant& fixed_plant = *plan.fixed_plant;
  plant.set_measurement_store(journals.closed.get());
  fixed_plant.set_measurement_store(journals.open.get());
  // SIGINT / SIGTERM: the frame being measured finishes and is journaled, no other starts.
  plant.set_stop_flag(&StopFlag());
  fixed_plant.set_stop_flag(&StopFlag());
  const int frame_count = static_cast<int>(plan.frames.size());
  const std::vector<double> x0 = plant.DefaultPoint();
  std::vector<FrameResult> results;
  std::optional<Progress> progress;
  if (options.progress) progress.emplace("track", frame_count, "frames");
  Controller& controller = *plan.loop.controller;
  // A controller that searches each frame measures many points per frame; one that steps
  // measures one.
  const bool searches = controller.SearchesEachFrame();
  const auto start = [&] {
    if (!searches) return controller.Start(plant, x0);
    controller.StartFrames(plant);
    return x0;
  };
  using Clock = std::chrono::steady_clock;
  const auto ms = [](Clock::time_point a) {
    return std::chrono::duration<double, std::milli>(Clock::now() - a).count();
  };
  try {
    std::vector<double> x = start();
    for (int t = 0; t < frame_count; ++t) {
      const StereoPair& frame = plan.frames[static_cast<std::size_t>(t)];
      if (t > 0 && frame.size() != plan.frames[static_cast<std::size_t>(t - 1)].size()) {
        // What the controller learnt was on images of another size (another camera or crop):
        // it starts over from the start point.
        const cv::Size was = plan.frames[static_cast<std::size_t>(t - 1)].size();
        std::cerr << "note: frame " << t << " ('" << frame.name << "') is " << frame.size().width
                  << "x" << frame.size().height << ", the frame before it " << was.width << "x"
                  << was.height << ": the adaptation restarts from the start point\n";
        plan.resets.push_back(t);
        x = start();
      }
      plant.SetFrame(frame, t);
      fixed_plant.SetFrame(frame, t);
      FrameResult r;
      // The open loop first: a controller that searches each frame has its bounds relative to
      // the start ("search-predicted-err-2<=start") set from the start point on this very frame,
      // so that "no more predicted outliers than the fixed parameters" holds frame by frame as
      // the light changes.
      Clock::time_point t0 = Clock::now();
      r.fixed = fixed_plant.Evaluate(x0);
      r.fixed_ms = ms(t0);
      if (searches && plan.loop.relative_objective.HasRelativeConstraints()) {
        Objective resolved = plan.loop.relative_objective;
        resolved.ResolveRelativeConstraints(r.fixed.metrics, nullptr);
        plant.SetObjective(std::move(resolved));
      }
      t0 = Clock::now();
      std::optional<Evaluation> adapted;
      if (searches) adapted = controller.AdaptFrame(plant, x);
      r.closed = adapted ? std::move(*adapted) : plant.Evaluate(x);  // Kept: measured here.
      x = r.closed.x;
      r.closed_ms = ms(t0);
      if (!searches && t + 1 < frame_count) x = controller.Step(r.closed.cost.value);
      results.push_back(std::move(r));
      if (progress) progress->Advance();
    }
  } catch (const Cancelled&) {
    if (progress) progress->Finish();
    ThrowIfStopRequested("track", std::to_string(results.size()) + " of " +
                                      std::to_string(frame_count) + " frames are in " +
                                      (fs::path(options.out) / kClosedJournal).string() +
                                      "; run the same command again to resume (they are "
                                      "replayed, not measured again)");
    throw;
  }
  plant.set_measurement_store(nullptr);
  fixed_plant.set_measurement_store(nullptr);
  if (progress) progress->Finish();
  return results;
}

void WriteTrackCsv(const fs::path& path, const Loop& loop,
                   const std::vector<FrameResult>& results) {
  const std::vector<std::string>& metric_names = loop.plant->metric_names();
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
  WriteTextAtomically(path, csv);
}

// The ground-truth metric the plot and the report show: gt-bad-2 when recorded, else the first.
std::string GtMetric(const Loop& loop) {
  std::string gt_metric;
  for (const auto& m : loop.extra_metrics) {
    if (gt_metric.empty() || m == "gt-bad-2") gt_metric = m;
  }
  return gt_metric;
}

void WritePlot(const TrackPlan& plan, const fs::path& out_dir, std::vector<std::string>* written) {
  TrackPlotRequest plot;
  plot.csv = out_dir / "track.csv";
  plot.png = out_dir / "track.png";
  for (const auto& a : plan.loop.actuators) plot.actuators.push_back(a.name);
  plot.gt_metric = GtMetric(plan.loop);
  plot.title = plan.scene_name + ", " + plan.configured.name + ", " + plan.loop.controller_name +
               ": " + DescribeObjective(plan.loop.objective);
  plot.degenerate_cost = Objective::kDegenerateCost;
  const std::string why = PlotTrack(plot);
  if (why.empty()) {
    written->push_back("track.png");
  } else {
    std::cerr << "warning: no track.png: " << why << "; track.csv holds the run\n";
  }
}

Json ResultJson(const TrackPlan& plan, const std::vector<FrameResult>& results,
                const std::vector<std::string>& written) {
  const Loop& loop = plan.loop;
  const ParameterSpec& spec = plan.configured.matcher->Spec();
  const std::vector<std::string>& metric_names = loop.plant->metric_names();
  const auto actuator_json = [&](const ParameterSet& values) {
    Json out = Json::object();
    for (const auto& a : loop.actuators) {
      out[a.name] = ParameterValueJson(spec.Get(a.name), values.at(a.name));
    }
    return out;
  };
  const Evaluation& last = results.back().closed;
  Json result = LoopJson(loop, spec);
  result["frames"] = static_cast<int>(plan.frames.size());
  Json skipped = Json::array();
  for (const SkippedFrame& f : plan.skipped) skipped.push_back({{"frame", f.frame}, {"reason", f.reason}});
  result["skipped_frames"] = skipped;
  result["restarts"] = plan.resets;
  result["source"] = plan.source;
  result["scene"] = plan.scene_name;
  result["image_size"] = {plan.first.pair.size().width, plan.first.pair.size().height};
  result["horopter"] = HoropterJson(plan.first);
  result["matcher"] = plan.configured.name;
  result["mean_cost"] = MeanCost(results, false);
  result["fixed_mean_cost"] = MeanCost(results, true);
  result["degenerate_frames"] = DegenerateFrames(results, false);
  result["fixed_degenerate_frames"] = DegenerateFrames(results, true);
  result["mean_metrics"] = MeanMetrics(metric_names, results, false);
  result["fixed_mean_metrics"] = MeanMetrics(metric_names, results, true);
  result["start_actuators"] = actuator_json(results.front().fixed.actuators);
  result["final_actuators"] = actuator_json(last.actuators);
  result["final_parameters"] = ParametersJson(spec, loop.plant->ToParameters(last.x));
  result["wall_seconds"] = loop.plant->elapsed_seconds();
  // Mean wall time per frame [ms], metrics (ground truth included) measured in both.
  result["ms_per_frame"] = {{"closed_loop", MeanMs(results, false)},
                            {"open_loop", MeanMs(results, true)}};
  result["files"] = written;
  return result;
}

void PrintOutcome(const TrackPlan& plan, const std::vector<FrameResult>& results,
                  const TrackOutcome& outcome, const fs::path& out_dir, std::ostream& log) {
  const ParameterSpec& spec = plan.configured.matcher->Spec();
  const std::string gt_metric = GtMetric(plan.loop);
  log << "mean cost:  " << FormatShort(MeanCost(results, false)) << " closed loop, "
      << FormatShort(MeanCost(results, true)) << " open loop (start parameters fixed)\n";
  if (!gt_metric.empty()) {
    const Json closed = outcome.result["mean_metrics"][gt_metric];
    const Json open = outcome.result["fixed_mean_metrics"][gt_metric];
    log << "mean " << gt_metric << ": "
        << (closed.is_null() ? "undefined" : FormatShort(closed.get<double>())) << " closed, "
        << (open.is_null() ? "undefined" : FormatShort(open.get<double>())) << " open\n";
  }
  const Evaluation& last = results.back().closed;
  std::string final_text;
  for (const auto& a : plan.loop.actuators) {
    const Parameter& p = spec.Get(a.name);
    final_text += (final_text.empty() ? "" : " ") + a.name + "=" +
                  p.Format(last.actuators.at(a.name)) + " (start " +
                  p.Format(results.front().fixed.actuators.at(a.name)) + ")";
  }
  log << "final:      " << final_text << "\n";
  if (!plan.loop.objective_note.empty()) {
    log << "note:       " << plan.loop.objective_note << "\n";
  }
  log << "wrote:      " << out_dir.string() << "/{" << Join(outcome.written, ",") << "}\n";
}

}  // namespace

bool TrackOptions::IsValid(std::string* error) const {
  std::string why;
  if (!sequence.empty() && scene.HasSource()) {
    why = "give either --sequence DIR or --scene SPEC (with an optional --schedule), not both";
  } else if (skip_bad_frames && sequence.empty()) {
    why = "--skip-bad-frames goes with --sequence DIR (a --scene's frames are made, not read)";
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

TrackOutcome RunTrack(TrackOptions options, std::ostream* log) {
  std::string why;
  if (!options.IsValid(&why)) throw UsageError(why);
  TrackPlan plan;
  Plan(&options, &plan);
  const fs::path out_dir(options.out);
  // Held until result.json is written: a second run into the folder fails at once.
  const auto lock = LockOutputFolder(out_dir, "track");
  if (log) PrintPlan(options, plan, *log);
  const TrackJournals journals = OpenJournals(options, plan, log);
  const std::vector<FrameResult> results = RunFrames(options, plan, journals);
  TrackOutcome outcome;
  WriteTrackCsv(out_dir / "track.csv", plan.loop, results);
  outcome.written.push_back("track.csv");
  if (options.plot) WritePlot(plan, out_dir, &outcome.written);
  outcome.result = ResultJson(plan, results, outcome.written);
  WriteTextAtomically(out_dir / "result.json", DumpJson(outcome.result));
  outcome.written.push_back("result.json");
  if (log) PrintOutcome(plan, results, outcome, out_dir, *log);
  return outcome;
}

}  // namespace stereoloop::experiments
