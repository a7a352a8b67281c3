// Plotting CSV results with matplotlib: a sweep (the paper's Fig. 7: each metric against an
// actuator), a tuning run's convergence and a tracking run's frames.
//
// Each plotting script is embedded in the binary and run with a Python interpreter: the one in
// $STEREOLOOP_PYTHON, else /usr/bin/python3 when it exists (Debian's python3-matplotlib lives
// there), else python3 from PATH. MPLBACKEND=Agg, so no display is needed.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "stereoloop/metric.h"

namespace stereoloop::experiments {

struct SweepPlotRequest {
  std::filesystem::path csv;  // sweep.csv: actuator columns, metric columns, then others.
  std::filesystem::path png;  // Written atomically.
  int actuator_count = 1;     // Leading CSV columns that are actuators (>= 1).
  struct MetricColumn {
    std::string name;
    std::string unit;
    Direction direction = Direction::kMinimize;
  };
  std::vector<MetricColumn> metrics;  // Columns to plot, one panel each.
  std::string title;
};

// Draws the plot. Returns an empty string on success, otherwise why there is no plot (Python or
// matplotlib missing, script failure with its output); never throws for those.
std::string PlotSweep(const SweepPlotRequest& request);

// `tune`'s convergence.png: cost and best cost so far against the evaluation index, from
// trace.csv (columns index, cost, cached, ...).
struct ConvergencePlotRequest {
  std::filesystem::path csv;  // trace.csv.
  std::filesystem::path png;  // Written atomically.
  std::string title;
  // Costs >= half this are degenerate (Objective::kDegenerateCost) and drawn on a band at the top.
  double degenerate_cost = 1e3;
};
// Returns like PlotSweep.
std::string PlotConvergence(const ConvergencePlotRequest& request);

// `track`'s track.png: per frame, each actuator, the cost and (when given) a ground-truth
// metric, closed loop (columns as named) against open loop (the same names prefixed "fixed_"),
// from track.csv (columns frame, ...).
struct TrackPlotRequest {
  std::filesystem::path csv;  // track.csv.
  std::filesystem::path png;  // Written atomically.
  std::vector<std::string> actuators;
  std::string gt_metric;  // Empty: no ground-truth panel.
  std::string title;
  double degenerate_cost = 1e3;  // As in ConvergencePlotRequest.
};
// Returns like PlotSweep.
std::string PlotTrack(const TrackPlotRequest& request);

// Runs a plotting script of another command the way the plots above are drawn: `script` is the
// body that follows the shared preamble (imports, exit 3 without matplotlib, number()), and sees
// csv_path = `input` (any data file), png_path (a temporary, moved onto `png` on success) and
// spec = the parsed `spec_json` (keep it small: it travels on the command line). Returns like
// PlotSweep.
std::string RunPlot(const std::string& script, const std::filesystem::path& input,
                    const std::filesystem::path& png, const std::string& spec_json);

// The interpreter PlotSweep runs.
std::string PythonInterpreter();

}  // namespace stereoloop::experiments
