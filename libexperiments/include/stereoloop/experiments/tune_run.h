// One offline tune on one scene, as `stereoloop tune` and the Python module's tune() run it: the
// loop built by libcore (PrepareLoop/BuildLoop, with the matcher's recommended preset when no
// loop part is chosen), minimised within its budget with a resume journal, and its files.
//
// The faces only fill TuneOptions: the CLI binds its flags onto them and passes std::cout as the
// log; the Python module gives a pair loaded in Python, no output folder and no log.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "stereoloop/experiments/json_output.h"
#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/experiments/scene_options.h"
#include "stereoloop/loop.h"
#include "stereoloop/summary.h"

namespace stereoloop::experiments {

struct TuneOptions {
  SceneOptions scene;      // Where the pair comes from (unless `pair` is given).
  MatcherOptions matcher;  // The matcher and its parameters (the loop's start point).
  LoopSpec loop;           // The loop; loop.matcher is set from `matcher` when empty.
  // Output folder, created if missing; nothing is written outside it. Empty = write nothing
  // (no journal either): the result is only returned.
  std::filesystem::path out;
  bool plot = true;      // Draw convergence.png (needs python3 with matplotlib).
  bool fresh = false;    // Ignore (and replace) the journal of an earlier run in `out`.
  bool progress = true;  // Draw the progress line (terminals only).
  // A pair loaded elsewhere (the Python module); it must outlive the call. Null = load
  // `scene`; its horopter and ROI flags still apply.
  const StereoPair* pair = nullptr;
  // Keep the plant's trace in the outcome (for callers that return it; the CLI writes trace.csv).
  bool keep_trace = false;
  // Start from an earlier run (warm_start.h: a trace.csv, result.json, best_config.yaml or a
  // list of points); empty = none. Its points are measured first, with the start, within the
  // budget; the controller starts from the best of them.
  std::filesystem::path warm_start;
  // Points a warm start keeps (a trace's lowest-cost ones); 0 = 2n + 1 for n actuators. >= 0.
  int warm_start_points = 0;

  // Flag combinations and syntax (no file, no registry); false with the rule broken otherwise.
  bool IsValid(std::string* error) const;
};

struct TuneOutcome {
  Json result;                       // result.json's content, whether or not it was written.
  std::vector<std::string> written;  // Files written into `out`, in order.
  std::vector<Evaluation> trace;     // With TuneOptions::keep_trace.
  Summary summary;                   // The controller's.
  // No evaluated point had a lower cost than the start point (the matcher's parameters before
  // tuning): the start is kept as the best, and the report says so, instead of a point that is
  // only as good by the objective.
  bool kept_start = false;
};

// Runs the tune. Throws UsageError for invalid options, NotFound / InvalidArgument / IoError for
// names, values and files (all before the output folder is made or a matcher runs), Error when
// the controller ends without a usable point. `log` receives the report `stereoloop tune`
// prints (null = none); notes and warnings go to stderr.
TuneOutcome RunTune(TuneOptions options, std::ostream* log);

}  // namespace stereoloop::experiments
