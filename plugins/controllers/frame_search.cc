#include "controllers/frame_search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "stereoloop/controller_options.h"
#include "stereoloop/registry.h"
#include "stereoloop/summary_builder.h"

namespace stereoloop::controllers {
namespace {

constexpr const char* kFrameSearchName = "frame-search";

void DeclareFrameSearch(OptionBinder& b, FrameSearchOptions& o) {
  b.Add("values", &o.values,
        "grid values per decision axis (e.g. uniquenessRatio), >= 2, spread evenly over its "
        "lattice; the grid is their product")
      .AtLeast(2);
  b.Add("period", &o.period, "frames between decision searches, >= 1 (1 = every frame)")
      .AtLeast(1);
  b.Add("structure_period", &o.structure_period,
        "searches between probes of a structural neighbour (one lattice step of e.g. "
        "blockSize), >= 0 (0 = never)")
      .AtLeast(0);
  b.Add("hysteresis", &o.hysteresis,
        "how much lower a structural neighbour's best cost must be to move there [cost units], "
        ">= 0")
      .AtLeast(0.0);
  b.Add("refine", &o.refine,
        "whether each decision grid is followed by a finer one around its best point (values "
        "points per decision axis over one coarse spacing either side)");
}

// The best evaluation (lowest cost; the first on ties), or nullptr for none.
const Evaluation* Best(const std::vector<Evaluation>& evaluations) {
  const Evaluation* best = nullptr;
  for (const Evaluation& e : evaluations) {
    if (best == nullptr || e.cost.value < best->cost.value) best = &e;
  }
  return best;
}

// Axis i's values: its lattice, or `points` evenly spaced ones over [0, 1] for a real axis.
std::vector<double> AxisValues(const Plant& plant, int i, int points) {
  std::vector<double> v = plant.LatticeValues(i);
  if (!v.empty()) return v;
  for (int k = 0; k < points; ++k) v.push_back(static_cast<double>(k) / (points - 1));
  return v;
}

// The structural axes of the plant, in order.
std::vector<int> StructuralAxes(const Plant& plant) {
  std::vector<int> axes;
  for (int i = 0; i < plant.dimension(); ++i) {
    if (!plant.IsDecisionAxis(i)) axes.push_back(i);
  }
  return axes;
}

// The index of the lattice value nearest `v` (the first on ties); `lattice` is not empty.
long NearestIndex(const std::vector<double>& lattice, double v) {
  return std::min_element(lattice.begin(), lattice.end(),
                          [&](double p, double q) { return std::abs(p - v) < std::abs(q - v); }) -
         lattice.begin();
}

// `x` moved along `axis` in `direction` (+1 / -1) by `fraction` of the axis: on a lattice axis
// by max(1, round(fraction * (values - 1))) lattice values, on a real axis by `fraction` of the
// box; false past the end of the axis.
bool Neighbour(const Plant& plant, const std::vector<double>& x, int axis, int direction,
               double fraction, std::vector<double>* out) {
  const std::size_t a = static_cast<std::size_t>(axis);
  const std::vector<double> lattice = plant.LatticeValues(axis);
  *out = x;
  if (lattice.empty()) {
    const double v = x[a] + direction * fraction;
    if (v < 0.0 || v > 1.0) return false;
    (*out)[a] = v;
  } else {
    const long steps = std::max(
        1L, std::lround(fraction * static_cast<double>(lattice.size() - 1)));
    const long k = NearestIndex(lattice, x[a]) + static_cast<long>(direction) * steps;
    if (k < 0 || k >= static_cast<long>(lattice.size())) return false;
    (*out)[a] = lattice[static_cast<std::size_t>(k)];
  }
  *out = plant.Snap(*out);
  return true;
}

// The product of values[a] on axes[a] (the other coordinates those of grid->front()), in raster
// order (the last axis fastest), each point snapped and appended to `grid` unless in `seen`.
void AppendProduct(const Plant& plant, const std::vector<int>& axes,
                   const std::vector<std::vector<double>>& values,
                   std::vector<std::vector<double>>* grid, std::set<std::vector<double>>* seen) {
  if (axes.empty()) return;
  const std::vector<double> centre = grid->front();
  std::vector<std::size_t> pos(axes.size(), 0);
  for (;;) {
    std::vector<double> p = centre;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      p[static_cast<std::size_t>(axes[a])] = values[a][pos[a]];
    }
    p = plant.Snap(p);
    if (seen->insert(p).second) grid->push_back(std::move(p));
    std::size_t a = axes.size();
    while (a > 0 && ++pos[a - 1] == values[a - 1].size()) pos[--a] = 0;
    if (a == 0) return;
  }
}

// The smallest move of Minimize's pattern search on a real axis [fraction of the box].
constexpr double kSmallestRealStep = 1e-4;

// Whether a move of `fraction` is still larger than the finest move on some structural axis: a
// lattice axis's finest is one value (fraction * (values - 1) >= 1 moves more), a real axis's
// kSmallestRealStep.
bool CanRefine(const Plant& plant, const std::vector<int>& axes, double fraction) {
  for (int axis : axes) {
    const std::size_t n = plant.LatticeValues(axis).size();
    if (n == 0 ? fraction > kSmallestRealStep : fraction * static_cast<double>(n - 1) > 1.0) {
      return true;
    }
  }
  return false;
}

}  // namespace

bool FrameSearchOptions::IsValid(std::string* error) const {
  FrameSearchOptions copy = *this;
  OptionBinder binder;
  DeclareFrameSearch(binder, copy);
  return binder.Validate(error);
}

std::vector<OptionInfo> FrameSearchController::OptionList() const {
  return DeclaredOptionList<Options>(kFrameSearchName, DeclareFrameSearch);
}

void FrameSearchController::SetOptions(const std::map<std::string, std::string>& options) {
  options_ = DeclaredOptionsSet(kFrameSearchName, DeclareFrameSearch, options_, options,
                                std::string(kFrameSearchName) + " option ");
}

bool FrameSearchController::IsValid(const Plant& /*plant*/, std::string* error) const {
  std::string why;
  if (!options_.IsValid(&why)) {
    if (error) *error = std::string(kFrameSearchName) + " option " + why;
    return false;
  }
  return true;
}

std::vector<std::vector<double>> FrameSearchController::DecisionGrid(
    const Plant& plant, const std::vector<double>& x) const {
  std::vector<int> axes;
  std::vector<std::vector<double>> values;
  for (int i = 0; i < plant.dimension(); ++i) {
    if (!plant.IsDecisionAxis(i)) continue;
    const std::vector<double> lattice = AxisValues(plant, i, options_.values);
    std::vector<double> v;
    const int n = static_cast<int>(lattice.size());
    const int count = std::min(n, options_.values);
    for (int k = 0; k < count; ++k) {
      const long index = std::lround(static_cast<double>(k) * (n - 1) / std::max(1, count - 1));
      if (v.empty() || v.back() != lattice[static_cast<std::size_t>(index)]) {
        v.push_back(lattice[static_cast<std::size_t>(index)]);
      }
    }
    axes.push_back(i);
    values.push_back(std::move(v));
  }
  std::vector<std::vector<double>> grid = {plant.Snap(x)};
  std::set<std::vector<double>> seen = {grid.front()};
  // The start's decisions at x's structure: off the grid (OpenCV's uniquenessRatio 15 is), but
  // the point a frame falls back to when no grid point is better, so that the search never
  // chooses a point it predicts worse than the open loop's where the structure is the start's.
  std::vector<double> fallback = grid.front();
  const std::vector<double> start = plant.DefaultPoint();
  for (int i : axes) fallback[static_cast<std::size_t>(i)] = start[static_cast<std::size_t>(i)];
  fallback = plant.Snap(fallback);
  if (seen.insert(fallback).second) grid.push_back(std::move(fallback));
  AppendProduct(plant, axes, values, &grid, &seen);
  return grid;
}

std::vector<std::vector<double>> FrameSearchController::RefinedGrid(
    const Plant& plant, const std::vector<double>& x) const {
  const std::vector<double> centre = plant.Snap(x);
  std::vector<int> axes;
  std::vector<std::vector<double>> values;
  for (int i = 0; i < plant.dimension(); ++i) {
    if (!plant.IsDecisionAxis(i)) continue;
    const std::vector<double> lattice = AxisValues(plant, i, options_.values);
    const int n = static_cast<int>(lattice.size());
    const int count = std::min(n, options_.values);
    // The coarse spacing in lattice indices, and the centre's index.
    const double spacing = static_cast<double>(n - 1) / std::max(1, count - 1);
    const long at = NearestIndex(lattice, centre[static_cast<std::size_t>(i)]);
    std::vector<double> v;
    for (int k = 0; k < options_.values; ++k) {
      const double offset = -spacing + 2.0 * spacing * k / (options_.values - 1);
      const long index = std::clamp(at + std::lround(offset), 0L, static_cast<long>(n - 1));
      if (v.empty() || v.back() != lattice[static_cast<std::size_t>(index)]) {
        v.push_back(lattice[static_cast<std::size_t>(index)]);
      }
    }
    axes.push_back(i);
    values.push_back(std::move(v));
  }
  std::vector<std::vector<double>> grid = {centre};
  std::set<std::vector<double>> seen = {centre};
  AppendProduct(plant, axes, values, &grid, &seen);
  return grid;
}

std::optional<Evaluation> FrameSearchController::SearchAt(Plant& plant,
                                                          const std::vector<double>& x) const {
  const std::vector<Evaluation> coarse = plant.EvaluateBatch(DecisionGrid(plant, x));
  const Evaluation* best = Best(coarse);
  if (best == nullptr) return std::nullopt;
  Evaluation chosen = *best;
  if (options_.refine) {
    const std::vector<Evaluation> fine = plant.EvaluateBatch(RefinedGrid(plant, chosen.x));
    const Evaluation* better = Best(fine);
    if (better != nullptr && better->cost.value < chosen.cost.value) chosen = *better;
  }
  return chosen;
}

int FrameSearchController::FrameEvaluations(const Plant& plant) const {
  // At the start the grid holds the start itself; elsewhere also the start's decisions (+1).
  const int grid = static_cast<int>(DecisionGrid(plant, plant.DefaultPoint()).size()) + 1;
  const int search = options_.refine ? 2 * grid : grid;
  return options_.structure_period > 0 ? 2 * search : search;
}

void FrameSearchController::StartFrames(const Plant& plant) {
  (void)plant;
  frames_ = 0;
  searches_ = 0;
  probes_ = 0;
}

bool FrameSearchController::SearchesNextFrame() const { return frames_ % options_.period == 0; }

std::optional<Evaluation> FrameSearchController::AdaptFrame(Plant& plant,
                                                           const std::vector<double>& x) {
  const bool search = SearchesNextFrame();
  ++frames_;
  if (!search) return std::nullopt;
  // Every structure_period-th search also probes a structural neighbour.
  const bool probe = options_.structure_period > 0 &&
                     searches_++ % options_.structure_period == options_.structure_period - 1;
  const std::vector<double> here = plant.Snap(x);
  const std::optional<Evaluation> best = SearchAt(plant, here);
  if (!best) return plant.Evaluate(here);  // Budget spent: throws BudgetExhausted.
  Evaluation chosen = *best;
  const std::vector<int> structural = StructuralAxes(plant);
  if (probe && !structural.empty()) {
    // The next (axis, direction) with a neighbour, cycling: axis 0 up, axis 0 down, axis 1 up...
    const int pairs = 2 * static_cast<int>(structural.size());
    for (int tried = 0; tried < pairs; ++tried) {
      const int k = probes_++ % pairs;
      std::vector<double> there;
      if (!Neighbour(plant, chosen.x, structural[static_cast<std::size_t>(k / 2)],
                     k % 2 == 0 ? 1 : -1, 0.0, &there)) {
        continue;
      }
      const std::optional<Evaluation> other = SearchAt(plant, there);
      if (other && other->cost.value < chosen.cost.value - options_.hysteresis) {
        chosen = *other;
      }
      break;
    }
  }
  return chosen;
}

Summary FrameSearchController::Minimize(Plant& plant, const MinimizeOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  std::vector<IterationRecord> iterations;
  auto finish = [&](TerminationType type, std::string message) {
    if (plant.best() == nullptr && type != TerminationType::kFailure) {
      type = TerminationType::kFailure;
      message = "no point was evaluated: " + message;
    }
    return MakeSummary(plant, kFrameSearchName, type, std::move(message), std::move(iterations),
                       seconds());
  };
  std::string why;
  if (!IsValid(plant, &why)) return finish(TerminationType::kFailure, why);
  std::vector<double> x;
  if (!ResolveStart(plant, options, &x, &why)) return finish(TerminationType::kFailure, why);
  const std::vector<int> structural = StructuralAxes(plant);
  // A pattern search over the structural axes, each point with its decision grid: the grids at
  // the centre and at its neighbours a quarter of each axis away; the best of all becomes the
  // centre, and when the centre stays the move halves, down to one lattice value (or
  // kSmallestRealStep of a real axis).
  double fraction = 0.25;  // Of each structural axis.
  for (int iteration = 0;; ++iteration) {
    std::vector<std::vector<double>> points = DecisionGrid(plant, x);
    for (int axis : structural) {
      for (int direction : {1, -1}) {
        std::vector<double> there;
        if (!Neighbour(plant, x, axis, direction, fraction, &there)) continue;
        const auto grid = DecisionGrid(plant, there);
        points.insert(points.end(), grid.begin(), grid.end());
      }
    }
    const std::vector<Evaluation> got = plant.EvaluateBatch(points);
    const Evaluation* best = plant.best();
    if (best == nullptr) return finish(TerminationType::kNoConvergence, "budget spent");
    IterationRecord record;
    record.iteration = iteration;
    record.evaluations = plant.evaluations();
    record.cost = best->cost.value;
    record.best_cost = best->cost.value;
    record.x = best->x;
    record.wall_seconds = seconds();
    iterations.push_back(record);
    if (options.callback) {
      const CallbackReturn r = options.callback(record);
      if (r == CallbackReturn::kStopSuccess) {
        return finish(TerminationType::kUserSuccess, "stopped by the callback");
      }
      if (r == CallbackReturn::kAbort) {
        return finish(TerminationType::kUserFailure, "aborted by the callback");
      }
    }
    if (got.size() < points.size() || plant.Exhausted()) {
      return finish(TerminationType::kNoConvergence, "evaluation budget spent");
    }
    if (best->x != x) {
      x = best->x;
    } else if (CanRefine(plant, structural, fraction)) {
      fraction /= 2.0;
    } else {
      return finish(TerminationType::kConvergence,
                    "no structural neighbour and no decision point is better");
    }
  }
}

}  // namespace stereoloop::controllers

STEREOLOOP_REGISTER_CONTROLLER(stereoloop::controllers::FrameSearchController, "frame-search",
                               "Online search on every frame: a grid over the decision axes "
                               "(uniqueness, texture; one batch on the frame's search), and every "
                               "structure_period-th search one structural neighbour, taken when "
                               "better by the hysteresis (options values, period, "
                               "structure_period, hysteresis)")
