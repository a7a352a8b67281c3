// The sweep controller: an exhaustive grid over the actuators' legal lattice, evaluated in
// parallel (Plant::EvaluateBatch on TBB, identical to serial), with optional coarse-to-fine
// refinement.
//
// Every grid point is a plant evaluation, so the plant's trace is the whole table (actuator values,
// every metric, cost); the Summary records one iteration per refinement level.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "stereoloop/controller.h"

namespace stereoloop::controllers {

struct SweepOptions {
  // Lattice steps between neighbouring grid points on lattice axes, each >= 1 (1 = every legal
  // value): one value for every axis, or one per actuator in the plant's order (option text
  // "step=1,20"). The upper end of the box is always a grid point. Real axes use `points`.
  std::vector<int> step = {1};
  // Grid points on each continuous (real) axis, evenly spaced over the box ends, >= 2.
  int points = 11;
  // Levels of coarse-to-fine refinement, >= 1. 1 = the plain grid. With L > 1 the first level
  // is the grid thinned 2^(L-1) times; each later level halves the spacing inside one coarse
  // cell around the best point so far, down to the grid of `step`/`points`.
  int refine = 1;
  // When the plain grid needs more evaluations than the budget has left: false = FAILURE with
  // a message (suggesting refine or a budget); true = evaluate what fits, coarse points first.
  bool allow_partial = false;

  bool IsValid(std::string* error) const;
};

class SweepController : public ControllerWithOptions<SweepOptions> {
 public:
  // Grids larger than this are refused (use step or refine): the sweep holds one index per point.
  static constexpr double kMaxGridPoints = 4.0 * 1024 * 1024;

  std::vector<OptionInfo> OptionList() const override;
  void SetOptions(const std::map<std::string, std::string>& options) override;
  bool IsValid(const Plant& plant, std::string* error) const override;
  Summary Minimize(Plant& plant, const MinimizeOptions& options) override;

  // The step of axis i under the current options (the single value, or the i-th of a list).
  int AxisStep(int i) const;

  // The grid coordinates of axis i (normalised, snapped, increasing) under the current options.
  std::vector<double> AxisValues(const Plant& plant, int i) const;
};

}  // namespace stereoloop::controllers
