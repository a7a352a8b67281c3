// A sweep: metrics over the grid of an ActuatorSpace (the cartesian product of the actuators'
// values), measured by a MatcherPlant in parallel batches (EvaluateBatch on TBB, one matcher clone
// per worker). Each finished point is appended to sweep.journal.jsonl in the output folder, so a
// rerun of the same sweep after a kill evaluates only the points missing there. A finished run
// writes sweep.csv (one row per point, in grid order), sweep.json (the inputs and the best point
// per metric) and, when asked, sweep.png (each metric against the first actuator).
#pragma once

#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/experiments/scene_options.h"
#include "stereoloop/metric.h"

namespace stereoloop::experiments {

struct SweepOptions {
  SceneOptions scene;
  MatcherOptions matcher;
  // NAME=LO:HI[:STEP] each (`stereoloop sweep --actuator`): the parameters to move; the grid is
  // their cartesian product. STEP defaults to the parameter's lattice step.
  std::vector<std::string> actuators;
  // Metrics to record (registered names); empty = every applicable metric.
  std::vector<std::string> metrics;
  // Output folder, created if missing.
  std::string out;
  // Worker threads, >= 1; 0 = one per hardware thread.
  int threads = 0;
  // Skip sweep.png.
  bool no_plot = false;
  // Ignore (and replace) the journal an earlier run left in `out`.
  bool fresh = false;

  // Checks what needs no file: the scene and matcher options, at least one actuator of the grid
  // form, an output folder, threads >= 0. False with a message naming the flag otherwise.
  bool IsValid(std::string* error) const;
};

// The sweep as resolved before anything is evaluated.
struct SweepPlan {
  struct Axis {
    std::string name;  // Parameter name.
    long values = 0;   // Number of values on the axis.
  };
  std::string scene;             // The pair's name.
  cv::Size image_size;           // [px]
  std::string horopter;          // Scene::DescribeHoropter().
  std::string matcher;           // Registered matcher name.
  std::string fixed_parameters;  // FormatParameters of the parameters not swept.
  std::vector<Axis> axes;        // In the order the actuators were given.
  long points = 0;               // Grid size: the product of the axes' value counts.
  int threads = 0;               // Worker threads (the options' 0 resolved to the cores).
};

// What the journal held of an earlier run of the same sweep.
struct SweepResume {
  std::string note;               // EvaluationJournal::note(): empty unless worth saying.
  std::filesystem::path journal;  // sweep.journal.jsonl in the output folder.
  long resumed = 0;               // Points taken from the journal.
  long to_evaluate = 0;           // Points this run evaluates.
};

// The best grid point of one metric.
struct SweepBest {
  std::string metric;
  std::string unit;
  Direction direction = Direction::kMinimize;
  bool found = false;         // False when no point has a value (the fields below are unset).
  double value = 0.0;         // The metric's value there.
  long row = 0;               // Its row in sweep.csv, 1-based (the header is row 0).
  std::vector<double> point;  // The actuators' values, in axis order.
  std::string parameters;     // "NAME=VALUE ..." of the actuators, formatted per parameter.
};

struct SweepSummary {
  SweepPlan plan;
  SweepResume resume;
  long points = 0;              // Grid size.
  long evaluated = 0;           // Points evaluated by this run (the others came from the journal).
  long resumed = 0;             // Points taken from the journal.
  long failed = 0;              // Points whose status is "error: ...".
  std::vector<SweepBest> best;  // One per recorded metric, in their order.
  std::filesystem::path out;    // The output folder.
  std::vector<std::string> written;  // File names written into `out`, in order.
  // Why something asked for was not written ("no sweep.png: ...; sweep.csv holds the results").
  std::vector<std::string> warnings;
  double seconds = 0.0;  // Wall time of this run's evaluations [s].
};

// Called at the two points a run has something to say before it ends: `on_plan` once the scene,
// matcher, grid and metrics are resolved (before the journal is opened), `on_resume` once the
// journal is read (before any evaluation). Either may be empty.
struct SweepCallbacks {
  std::function<void(const SweepPlan&)> on_plan;
  std::function<void(const SweepResume&)> on_resume;
};

// Runs the sweep `options` describes (valid: IsValid) and writes its files into options.out.
// Throws stereoloop errors naming the problem: a scene, matcher or parameter that does not resolve,
// an actuator given twice, fixed parameters outside their domains, a grid too large, no metric
// that applies, files that cannot be written. A failing point is a result, not an error. Loader
// notes and a too-small search range are reported on stderr, progress too when it is a terminal.
SweepSummary RunAndWriteSweep(const SweepOptions& options, const SweepCallbacks& callbacks = {});

}  // namespace stereoloop::experiments
