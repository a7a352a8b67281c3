// The frame-search controller: online adaptation that searches on every frame. On a frame it
// measures a grid over the decision axes (Plant::IsDecisionAxis: with fast-bm, uniquenessRatio
// and textureThreshold, decided on the frame's one search in one batch) at the current
// structural point and runs the frame with the grid's best point; with `period` > 1 only every
// period-th frame searches, and the frames between keep the point and measure nothing. Every
// `structure_period`-th search also measures the same grid one lattice step away on one
// structural axis (blockSize,
// preFilterCap: a search of its own), cycling through the axes and both directions, and moves
// there when that is better by more than `hysteresis`: structural parameters move at most one
// step per probe and do not chatter between two values of nearly the same cost.
//
// Offline (Minimize) it is a coordinate search of the same kind: the decision grid at the current
// structure, then every structural neighbour, moving while one is better, until none is or the
// budget is spent.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "stereoloop/controller.h"

namespace stereoloop::controllers {

struct FrameSearchOptions {
  // Grid values per decision axis, >= 2, evenly spread over the axis's lattice (both ends
  // included; every value when the axis has fewer). The grid is their product.
  int values = 9;
  // Frames between two decision searches, >= 1 (1 = every frame); the frames between run with
  // the last point found, at the matcher's own cost.
  int period = 1;
  // Searches between two structural probes, >= 0 (0 = the structure stays at the start): the
  // probe is made on a frame that searches, whose search it shares. The default 1 (a probe on
  // every search) was chosen on Study 7's tuning scenes (docs/results.md) with the confidence of
  // feature version 5, whose error estimate follows blockSize: 15 of 16 sequences with a lower
  // gt-bad-2 and no more outliers, against 13 with a probe every tenth search. Under version 4
  // probing on every search raised the outliers on a quarter of the sequences, and the default
  // was 10.
  int structure_period = 1;
  // How much lower [cost units] a structural neighbour's best cost must be to move there, >= 0.
  // The presets' costs are fractions: 0.001 is a tenth of a point of a percentage metric. On
  // Study 7's tuning scenes 0.001 did as well as 0 and better than 0.005 (docs/results.md,
  // with probes on every search).
  double hysteresis = 0.001;
  // Whether each grid is followed by a finer one around its best point: `values` points per
  // decision axis spanning one coarse spacing either side (lattice values, without repeats).
  // The coarse grid of uniquenessRatio 0..50 steps by about 6; the fine one by 1 or 2, which is
  // where the outliers a speckle filter removes can be traded for density. On Study 7's tuning
  // scenes it lowered gt-bad-2 on one sequence more (15 of 16) at twice the points.
  bool refine = true;

  bool IsValid(std::string* error) const;
};

class FrameSearchController : public ControllerWithOptions<FrameSearchOptions> {
 public:
  std::vector<OptionInfo> OptionList() const override;
  void SetOptions(const std::map<std::string, std::string>& options) override;
  bool IsValid(const Plant& plant, std::string* error) const override;
  Summary Minimize(Plant& plant, const MinimizeOptions& options) override;

  bool SearchesEachFrame() const override { return true; }
  void StartFrames(const Plant& plant) override;
  std::optional<Evaluation> AdaptFrame(Plant& plant, const std::vector<double>& x) override;
  bool SearchesNextFrame() const override;
  int FrameEvaluations(const Plant& plant) const override;

  // The decision grid at `x` (snapped): `x` first, then the start's (DefaultPoint's) decisions
  // at x's structure, then the grid in raster order (last decision axis fastest), structural
  // coordinates those of `x`, without repeats.
  std::vector<std::vector<double>> DecisionGrid(const Plant& plant,
                                                const std::vector<double>& x) const;
  // The fine grid around `x` (snapped), as `refine` describes: `x` first, then the rest in
  // raster order, without repeats.
  std::vector<std::vector<double>> RefinedGrid(const Plant& plant,
                                               const std::vector<double>& x) const;

 private:
  int frames_ = 0;    // Frames adapted since StartFrames.
  int searches_ = 0;  // Of those, the frames searched.
  int probes_ = 0;  // Structural probes made: which axis and direction is next.

  // The best of the (coarse, then with `refine` the fine) grid at `x`, or nullopt when the
  // budget is spent before any point.
  std::optional<Evaluation> SearchAt(Plant& plant, const std::vector<double>& x) const;
};

}  // namespace stereoloop::controllers
