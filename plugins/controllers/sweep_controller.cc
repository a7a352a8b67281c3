#include "controllers/sweep_controller.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <utility>

#include "stereoloop/controller_options.h"
#include "stereoloop/text.h"
#include "stereoloop/error.h"
#include "stereoloop/registry.h"
#include "stereoloop/summary_builder.h"

namespace stereoloop::controllers {
namespace {

constexpr const char* kSweepName = "sweep";
// Points per EvaluateBatch call. Batches run in order, so the trace does not depend on it; the
// plant's time limit is checked between batches, so it bounds the overrun of a time-limited sweep.
constexpr std::size_t kBatchPoints = 64;
// Points per axis of a refinement level after the first: the best index and two finer steps
// either side, which covers one cell of the previous level on each side.
constexpr int kWindowPoints = 5;

std::string Shape(const std::vector<std::vector<double>>& axes) {
  std::string out;
  for (const auto& a : axes) out += (out.empty() ? "" : " x ") + std::to_string(a.size());
  return out;
}

double GridSize(const std::vector<std::vector<double>>& axes) {
  double g = 1.0;
  for (const auto& a : axes) g *= static_cast<double>(a.size());
  return g;
}

// Coarse-first rank of position p on an axis of positions 0..m: the ends are rank 0, then every
// halving of the spacing adds one. Evaluating in rank order means that a sweep cut short by its
// budget has covered the box evenly.
int Rank(int p, int m) {
  if (p == 0 || p == m) return 0;
  return std::bit_width(static_cast<unsigned>(m)) - std::countr_zero(static_cast<unsigned>(p));
}

// Levels actually used: no first-level spacing wider than the longest axis.
int EffectiveLevels(int refine, const std::vector<std::vector<double>>& axes) {
  int longest = 0;
  for (const auto& a : axes) longest = std::max(longest, static_cast<int>(a.size()) - 1);
  int levels = std::max(1, refine);
  while (levels > 1 && (1 << (levels - 1)) > longest) --levels;
  return levels;
}

// Grid indices of one axis for a level: the first level spans the axis at `stride` (upper end
// included); later levels take kWindowPoints around `center` at `stride`.
std::vector<int> LevelIndices(int m, int stride, bool first, int center) {
  std::vector<int> idx;
  if (first) {
    for (int k = 0; k < m; k += stride) idx.push_back(k);
    idx.push_back(m);
  } else {
    for (int j = -kWindowPoints / 2; j <= kWindowPoints / 2; ++j) {
      const int k = center + j * stride;
      if (k >= 0 && k <= m) idx.push_back(k);
    }
  }
  return idx;
}

// Upper bound of the evaluations of a sweep with `levels` levels (memo hits counted as new).
double RefinedCost(int levels, const std::vector<std::vector<double>>& axes) {
  double first = 1.0, later = 1.0;
  for (const auto& a : axes) {
    const int m = static_cast<int>(a.size()) - 1;
    first *= static_cast<double>(LevelIndices(m, 1 << (levels - 1), true, 0).size());
    later *= static_cast<double>(std::min(kWindowPoints, m + 1));
  }
  return first + (levels - 1) * later;
}

// The index of a normalised coordinate among an axis's grid values (nearest).
int NearestIndex(const std::vector<double>& values, double x) {
  const auto it = std::lower_bound(values.begin(), values.end(), x);
  if (it == values.begin()) return 0;
  if (it == values.end()) return static_cast<int>(values.size()) - 1;
  const auto below = it - 1;
  return static_cast<int>((x - *below <= *it - x ? below : it) - values.begin());
}

void DeclareSweep(OptionBinder& b, SweepController::Options& o) {
  b.Add("step", &o.step,
        "lattice steps between grid points on lattice axes, >= 1 (1 = every legal value); one "
        "value for all axes or a comma-separated list, one per actuator (e.g. 1,20)")
      .AtLeast(1)
      .Note("lattice step")
      .Require([](const std::vector<int>& step) { return !step.empty(); },
               "give one value for every axis or one per actuator (e.g. step=1,20)");
  b.Add("points", &o.points, "grid points per real (continuous) axis, >= 2")
      .AtLeast(2)
      .Note("per real axis");
  b.Add("refine", &o.refine,
        "coarse-to-fine levels, >= 1 (1 = the plain grid); each level halves the spacing "
        "around the best point")
      .AtLeast(1)
      .AtMost(30)
      .Note("levels (1 = plain grid)");
  b.Add("allow_partial", &o.allow_partial,
        "if the grid exceeds the budget: true = evaluate what fits, coarse points first; "
        "false = FAILURE");
}

}  // namespace

bool SweepOptions::IsValid(std::string* error) const {
  SweepOptions copy = *this;
  OptionBinder binder;
  DeclareSweep(binder, copy);
  return binder.Validate(error);
}

std::vector<OptionInfo> SweepController::OptionList() const {
  return DeclaredOptionList<Options>(kSweepName, DeclareSweep);
}

void SweepController::SetOptions(const std::map<std::string, std::string>& options) {
  options_ = DeclaredOptionsSet(kSweepName, DeclareSweep, options_, options, std::string(kSweepName) + " option ");
}

int SweepController::AxisStep(int i) const {
  return options_.step.size() == 1 ? options_.step.front()
                                   : options_.step.at(static_cast<std::size_t>(i));
}

std::vector<double> SweepController::AxisValues(const Plant& plant, int i) const {
  const double h = plant.LatticeStep(i);
  std::vector<double> probe = plant.DefaultPoint();
  std::vector<double> values;
  if (h > 0.0) {
    values = plant.LatticeValues(i);
    const auto step = static_cast<std::size_t>(AxisStep(i));
    if (step > 1) {
      std::vector<double> thinned;
      for (std::size_t k = 0; k < values.size(); k += step) thinned.push_back(values[k]);
      if (thinned.back() != values.back()) thinned.push_back(values.back());
      values = std::move(thinned);
    }
  } else {
    for (int k = 0; k < options_.points; ++k) {
      probe[i] = static_cast<double>(k) / (options_.points - 1);
      values.push_back(plant.Snap(probe)[i]);
    }
  }
  return values;
}

bool SweepController::IsValid(const Plant& plant, std::string* error) const {
  std::string why;
  if (!options_.IsValid(&why)) {
    if (error) *error = std::string(kSweepName) + " option " + why;
    return false;
  }
  if (options_.step.size() > 1 &&
      options_.step.size() != static_cast<std::size_t>(plant.dimension())) {
    if (error) {
      *error = std::string(kSweepName) + ": step has " + std::to_string(options_.step.size()) +
               " values but the plant has " + std::to_string(plant.dimension()) +
               " actuators; give one value for all axes or one per actuator";
    }
    return false;
  }
  std::vector<std::vector<double>> axes;
  for (int i = 0; i < plant.dimension(); ++i) axes.push_back(AxisValues(plant, i));
  const int levels = EffectiveLevels(options_.refine, axes);
  const double grid = GridSize(axes);
  const double left = std::max(0, plant.budget().max_evaluations - plant.evaluations());
  if (levels == 1 && grid > kMaxGridPoints) {
    why = "the grid has " + FormatBrief(grid) + " points (" + Shape(axes) + "), more than the " +
          FormatBrief(kMaxGridPoints) +
          " a sweep holds; use a coarser step=K, fewer points, or refine=L";
  } else if (levels > 1 && RefinedCost(levels, axes) > kMaxGridPoints) {
    why = "the first of " + std::to_string(levels) + " levels has more than " +
          FormatBrief(kMaxGridPoints) + " points; raise refine or step";
  } else if (levels == 1 && grid > left && !options_.allow_partial) {
    why = "the grid has " + FormatBrief(grid) + " points (" + Shape(axes) + "), more than the " +
          FormatBrief(left) + " evaluations left in the budget; use ";
    for (int l = 2; l <= 30 && (1 << (l - 1)) <= 2 * static_cast<int>(grid); ++l) {
      if (EffectiveLevels(l, axes) == l && RefinedCost(l, axes) <= left) {
        why += "refine=" + std::to_string(l) + " (at most " + FormatBrief(RefinedCost(l, axes)) +
               " evaluations), ";
        break;
      }
    }
    why += "a coarser step=K, a budget of at least " + FormatBrief(grid) +
           " evaluations, or allow_partial=true to evaluate an evenly spread subset";
  }
  if (why.empty()) return true;
  if (error) *error = std::string(kSweepName) + ": " + why;
  return false;
}

Summary SweepController::Minimize(Plant& plant, const MinimizeOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  std::vector<IterationRecord> iterations;
  auto finish = [&](TerminationType type, std::string message) {
    if (plant.best() == nullptr && type != TerminationType::kFailure &&
        type != TerminationType::kUserFailure) {
      type = TerminationType::kFailure;
      message = "no point was evaluated: " + message;
    }
    return MakeSummary(plant, kSweepName, type, std::move(message), std::move(iterations), seconds());
  };
  std::string why;
  if (!IsValid(plant, &why)) return finish(TerminationType::kFailure, why);
  const int n = plant.dimension();
  // The grid does not depend on a start point, but a wrong one is a caller's mistake.
  if (!options.x0.empty() && static_cast<int>(options.x0.size()) != n) {
    return finish(TerminationType::kFailure, "x0 has " + std::to_string(options.x0.size()) +
                                                 " coordinates; the plant has " +
                                                 std::to_string(n) + " actuators");
  }

  std::vector<std::vector<double>> axes;
  for (int i = 0; i < n; ++i) axes.push_back(AxisValues(plant, i));
  const int levels = EffectiveLevels(options_.refine, axes);
  const int measured_before = plant.evaluations();
  int visited = 0;
  std::vector<int> center(n, 0);  // Grid index of the best point so far, per axis.

  for (int level = 0; level < levels; ++level) {
    const int stride = 1 << (levels - 1 - level);
    std::vector<std::vector<int>> idx(n);
    std::size_t count = 1;
    for (int i = 0; i < n; ++i) {
      idx[i] = LevelIndices(static_cast<int>(axes[i].size()) - 1, stride, level == 0, center[i]);
      count *= idx[i].size();
    }
    // Positions in raster order (last axis fastest), then stably sorted coarse-first.
    auto decode = [&](std::size_t linear, std::vector<int>* pos) {
      for (int i = n - 1; i >= 0; --i) {
        (*pos)[i] = static_cast<int>(linear % idx[i].size());
        linear /= idx[i].size();
      }
    };
    std::vector<std::pair<int, std::uint32_t>> order(count);
    std::vector<int> pos(n);
    for (std::size_t k = 0; k < count; ++k) {
      decode(k, &pos);
      int rank = 0;
      for (int i = 0; i < n; ++i) {
        rank = std::max(rank, Rank(pos[i], static_cast<int>(idx[i].size()) - 1));
      }
      order[k] = {rank, static_cast<std::uint32_t>(k)};
    }
    std::stable_sort(order.begin(), order.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });

    double level_best = 0.0;
    std::vector<double> level_best_x;
    std::size_t done = 0;
    while (done < count) {
      const std::size_t end = std::min(count, done + kBatchPoints);
      std::vector<std::vector<double>> xs;
      for (std::size_t k = done; k < end; ++k) {
        decode(order[k].second, &pos);
        std::vector<double> x(n);
        for (int i = 0; i < n; ++i) x[i] = axes[i][idx[i][pos[i]]];
        xs.push_back(std::move(x));
      }
      const std::vector<Evaluation> results = plant.EvaluateBatch(xs);
      for (const Evaluation& e : results) {
        if (level_best_x.empty() || e.cost.value < level_best) {
          level_best = e.cost.value;
          level_best_x = e.x;
        }
      }
      done += results.size();
      visited += static_cast<int>(results.size());
      if (results.size() < xs.size()) break;  // The budget is spent.
    }

    if (!level_best_x.empty()) {
      for (int i = 0; i < n; ++i) center[i] = NearestIndex(axes[i], level_best_x[i]);
      IterationRecord record;
      record.iteration = level;
      record.evaluations = plant.evaluations();
      record.cost = level_best;
      record.best_cost = plant.best() ? plant.best()->cost.value : level_best;
      record.x = level_best_x;
      record.wall_seconds = seconds();
      iterations.push_back(record);
    }
    if (done < count) {
      const std::size_t skipped = count - done;
      std::string where =
          levels == 1 ? "the grid (" + Shape(axes) + ")"
                      : "level " + std::to_string(level + 1) + " of " + std::to_string(levels);
      return finish(TerminationType::kNoConvergence,
                    "budget spent after " + std::to_string(done) + " of " + std::to_string(count) +
                        " points of " + where + ": " + std::to_string(skipped) +
                        " grid points skipped (evaluated coarse points first); the best "
                        "point so far is kept");
    }
    if (options.callback && !iterations.empty()) {
      const CallbackReturn r = options.callback(iterations.back());
      if (r == CallbackReturn::kStopSuccess) {
        return finish(TerminationType::kUserSuccess, "the callback asked to stop after level " +
                                                         std::to_string(level + 1) + " of " +
                                                         std::to_string(levels));
      }
      if (r == CallbackReturn::kAbort) {
        return finish(TerminationType::kUserFailure, "the callback aborted the sweep after level " +
                                                         std::to_string(level + 1) + " of " +
                                                         std::to_string(levels));
      }
    }
  }

  const int measured = plant.evaluations() - measured_before;
  const std::string counts = std::to_string(visited) + " points visited, " +
                             std::to_string(measured) + " measured, " +
                             std::to_string(visited - measured) + " memo hits";
  if (levels == 1) {
    return finish(TerminationType::kConvergence, "exhaustive grid done (" + Shape(axes) + "; " +
                                                     counts + "): the best is the grid's minimum");
  }
  return finish(TerminationType::kConvergence,
                "coarse-to-fine grid done: " + std::to_string(levels) +
                    " levels down to the grid resolution (" + Shape(axes) + "; " + counts +
                    "): the best is a local minimum of the grid");
}

}  // namespace stereoloop::controllers

STEREOLOOP_REGISTER_CONTROLLER(stereoloop::controllers::SweepController, "sweep",
                               "Exhaustive grid over the actuators' legal lattice, evaluated in "
                               "parallel on TBB, with optional coarse-to-fine refinement "
                               "(options step, points, refine, allow_partial)")
