// The files of a finished sweep (sweep_run.h): sweep.csv, sweep.json and sweep.png, written from
// the sweep as resolved and its results. Private to libexperiments.
#pragma once

#include <filesystem>
#include <vector>

#include "stereoloop/actuator_space.h"
#include "stereoloop/experiments/run_setup.h"
#include "stereoloop/experiments/sweep_results.h"
#include "stereoloop/experiments/sweep_run.h"
#include "stereoloop/metric_selection.h"

namespace stereoloop::experiments {

// The sweep resolved from its options: everything the evaluation and the files need.
struct Sweep {
  std::filesystem::path out_dir;
  RunSetup setup;
  ActuatorSpace grid;
  long points = 0;
  ParameterSet fixed;  // The matcher's parameters without the swept ones.
  std::vector<SelectedMetric> metrics;
  int threads = 0;

  const StereoPair& pair() const { return setup.scene.pair; }
  const ParameterSpec& spec() const { return setup.spec(); }
};

// Writes sweep.csv and sweep.json into sweep.out_dir, and sweep.png when `plot`; sets summary's
// failed, best, written and warnings (a plot that could not be drawn is a warning, not an error).
// Throws IoError when a file cannot be written.
void WriteSweepFiles(const Sweep& sweep, const SweepResults& results, bool plot,
                     SweepSummary* summary);

}  // namespace stereoloop::experiments
