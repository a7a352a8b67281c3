// Plotting CSV results with matplotlib: a sweep (the paper's Fig. 7: each metric against an
// actuator), a tuning run's convergence, a tracking run's frames and the plots of a compare
// report.
//
// Each plot is a Python script in the plots folder (PlotsFolder(): plots/ of the source tree,
// share/stereoloop/plots once installed), run as `PYTHON -B SCRIPT.py [options] -- INPUT PNG`
// with the interpreter in $STEREOLOOP_PYTHON, else /usr/bin/python3 when it exists (Debian's
// python3-matplotlib lives there), else python3 from PATH, and MPLBACKEND=Agg, so no display is
// needed. The same scripts run by hand: `python3 plots/sweep.py --help`.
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

// Draws the plot (plots/sweep.py). Returns an empty string on success, otherwise why there is
// no plot (Python, matplotlib or the script missing, script failure with its output); never
// throws for those.
std::string PlotSweep(const SweepPlotRequest& request);

// `tune`'s convergence.png (plots/convergence.py): cost and best cost so far against the
// evaluation index, from trace.csv (columns index, cost, cached, ...).
struct ConvergencePlotRequest {
  std::filesystem::path csv;  // trace.csv.
  std::filesystem::path png;  // Written atomically.
  std::string title;
  // Costs >= half this are degenerate (Objective::kDegenerateCost) and drawn on a band at the top.
  double degenerate_cost = 1e3;
};
// Returns like PlotSweep.
std::string PlotConvergence(const ConvergencePlotRequest& request);

// `track`'s track.png (plots/track.py): per frame, each actuator, the cost and (when given) a
// ground-truth metric, closed loop (columns as named) against open loop (the same names prefixed
// "fixed_"), from track.csv (columns frame, ...).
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

// Runs the script `name`.py of PlotsFolder() the way the plots above are drawn: `args` are its
// options (e.g. "--title=T"), then "--", `input` (any data file) and a temporary PNG, moved onto
// `png` on success. Returns like PlotSweep; a script that does not exist is such a reason.
std::string RunPlot(const std::string& name, const std::filesystem::path& input,
                    const std::filesystem::path& png, const std::vector<std::string>& args = {});

// The folder of the plotting scripts: $STEREOLOOP_PLOTS when set; else, when libstereoloop.so is
// the build tree's, the source tree's plots/ (when it exists); else share/stereoloop/plots of the
// installation, found relative to libstereoloop.so (<libdir>/../share/stereoloop/plots), as
// DefaultPluginFolder() finds the plugins. The folder may not exist; RunPlot then says so.
std::filesystem::path PlotsFolder();

// The plots PlotsFolder() holds: the names of its NAME.py scripts, sorted, without the shared
// modules (names starting with '_').
std::vector<std::string> PlotNames();

// The interpreter the plots run with.
std::string PythonInterpreter();

}  // namespace stereoloop::experiments
