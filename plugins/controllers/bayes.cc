#include "controllers/bayes.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <utility>

#include "controllers/gaussian_process.h"
#include "controllers/split_mix.h"
#include "stereoloop/controller_options.h"
#include "stereoloop/registry.h"
#include "stereoloop/summary_builder.h"

namespace stereoloop::controllers {

// Its own namespace: unity builds put this file beside other controllers' helpers.
namespace bayes_detail {
namespace {

// Refit the hyperparameters while the model is small on every iteration, later each time it has
// grown by an eighth: a fit is the controller's largest cost, and the likelihood's optimum moves
// little once the model has a few dozen points.
constexpr int kRefitAlwaysBelow = 24;
constexpr double kRefitGrowth = 1.0 / 8.0;
// Outlying costs (a broken constraint's penalty, a failed point) would stretch the model's
// scale and flatten its picture of the good region: costs above median + kCapSpreads robust
// spreads are capped there.
constexpr double kCapSpreads = 5.0;
constexpr double kSpreadPerMad = 1.4826;
// The pattern search: a random pool, perturbations of the best points, a few starts.
constexpr int kPoolPoints = 256;
constexpr int kPerturbedBest = 5;
constexpr int kPerturbationsEach = 12;
constexpr int kSearchStarts = 3;
// Step sizes of the pattern search on continuous axes [normalised], largest first.
constexpr double kContinuousSteps[] = {0.25, 0.1, 0.03, 0.01, 3e-3, 1e-3, 3e-4, 1e-4};
// Maximin Latin hypercube: the best of this many draws by the least pairwise distance.
constexpr int kDesignDraws = 20;
// The star design's move from the start along each axis [box].
constexpr double kStarStep = 0.25;

void DeclareBayes(OptionBinder& b, BayesOptions& o) {
  b.Add("initial_points", &o.initial_points,
        "points of the initial design, the start included; 0 = max(3, 2n - 1) (n actuators); "
        "points the plant measured before count towards it")
      .AtLeast(0)
      .Word("auto", 0);
  b.AddChoice("design", &o.design,
              {{"lhs", BayesOptions::Design::kLatinHypercube}, {"star", BayesOptions::Design::kStar}},
              "initial design: lhs = the start and a maximin Latin hypercube; star = the start "
              "and each actuator moved alone a quarter of the box each way (topped up by lhs)");
  b.Add("batch", &o.batch,
        "proposals per iteration, evaluated in parallel; k > 1 by the kriging believer, 1..64")
      .AtLeast(1)
      .AtMost(64);
  b.Add("max_model_points", &o.max_model_points,
        "measured points the Gaussian process sees, the lowest costs, 10..1000")
      .AtLeast(10)
      .AtMost(1000);
  b.Add("enumerate_limit", &o.enumerate_limit,
        "lattices with at most this many points are searched whole for the acquisition's "
        "maximum, larger ones by pattern search, 0..1000000")
      .AtLeast(0)
      .AtMost(1000000);
  b.Add("xi", &o.xi,
        "exploration margin of the expected improvement [standard deviations of the costs], >= 0")
      .AtLeast(0);
  b.Add("fit_restarts", &o.fit_restarts,
        "random restarts of the marginal-likelihood fit of the hyperparameters, 0..20")
      .AtLeast(0)
      .AtMost(20);
  b.Add("length_prior", &o.length_prior,
        "spread [ln units] of the log-normal prior on each length scale (median half the box); "
        "0 = none, 0..10")
      .AtLeast(0)
      .AtMost(10);
  b.Add("max_iterations", &o.max_iterations, "iterations before NO_CONVERGENCE, >= 1").AtLeast(1);
}

// One measured point as the models see it.
struct Observation {
  double cost = 0.0;
  bool usable = false;    // A finite, non-degenerate cost: data for the cost model.
  bool feasible = false;  // Usable and every constraint held.
};

double SquaredDistance(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return s;
}

double MedianOf(std::vector<double> v) {
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  return v[mid];
}

// The search state of one Minimize: what was measured, the two models and the proposals.
class Search {
 public:
  Search(Plant& plant, const BayesOptions& options, std::uint64_t seed)
      : plant_(plant), options_(options), rng_(seed), n_(plant.dimension()) {
    for (int i = 0; i < n_; ++i) {
      lattice_.push_back(plant.LatticeValues(i));
      step_.push_back(plant.LatticeStep(i));
    }
    double grid = 1.0;
    for (const auto& axis : lattice_) grid *= axis.empty() ? 1e300 : static_cast<double>(axis.size());
    if (grid <= options_.enumerate_limit) Enumerate(0, std::vector<double>(n_), &grid_points_);
  }

  // The plant's earlier measurements of this frame (a warm start's, a resumed run's) as data.
  void ImportTrace() {
    for (const Evaluation& e : plant_.trace()) {
      if (e.frame == plant_.frame()) Record(e);
    }
  }

  void Record(const Evaluation& e) {
    Observation o;
    o.cost = e.cost.value;
    o.usable = !e.cost.degenerate && e.failure.empty() && std::isfinite(e.cost.value);
    o.feasible = o.usable && e.cost.feasible;
    observations_[e.x] = o;
  }

  int known() const { return static_cast<int>(observations_.size()); }

  // The start and a maximin Latin hypercube, snapped, without points already known.
  std::vector<std::vector<double>> Design(const std::vector<double>& start, int size) {
    std::vector<std::vector<double>> out;
    auto add = [&](std::vector<double> x) {
      x = plant_.Snap(x);
      if (observations_.count(x) || std::find(out.begin(), out.end(), x) != out.end()) return;
      out.push_back(std::move(x));
    };
    add(start);
    if (options_.design == BayesOptions::Design::kStar) {
      // One actuator at a time from the start, a quarter of the box each way (half a box inward
      // where the start is too near an end): the costs along each axis fix its length scale.
      for (int i = 0; i < n_ && known() + static_cast<int>(out.size()) < size; ++i) {
        for (double sign : {-1.0, 1.0}) {
          if (known() + static_cast<int>(out.size()) >= size) break;
          std::vector<double> x = start;
          double v = start[i] + sign * kStarStep;
          if (v < 0.0 || v > 1.0) v = start[i] - sign * 2.0 * kStarStep;
          x[i] = std::clamp(v, 0.0, 1.0);
          add(std::move(x));
        }
      }
    }
    const int need = size - known() - static_cast<int>(out.size());
    if (need <= 0) return out;
    std::vector<std::vector<double>> best;
    double best_spread = -1.0;
    for (int draw = 0; draw < kDesignDraws; ++draw) {
      std::vector<std::vector<double>> pts(need, std::vector<double>(n_));
      for (int i = 0; i < n_; ++i) {
        std::vector<int> strata(need);
        std::iota(strata.begin(), strata.end(), 0);
        for (int k = need - 1; k > 0; --k) std::swap(strata[k], strata[rng_.Below(k + 1)]);
        for (int k = 0; k < need; ++k) pts[k][i] = (strata[k] + rng_.Uniform()) / need;
      }
      double spread = std::numeric_limits<double>::infinity();
      for (int a = 0; a < need; ++a) {
        spread = std::min(spread, SquaredDistance(pts[a], start));
        for (int b = 0; b < a; ++b) spread = std::min(spread, SquaredDistance(pts[a], pts[b]));
      }
      if (spread > best_spread) {
        best_spread = spread;
        best = std::move(pts);
      }
    }
    for (auto& x : best) add(std::move(x));
    return out;
  }

  // The next `count` points to measure: the acquisition's maxima, each later one with the
  // earlier ones' predicted costs taken as measured. Fewer (none) when the lattice has no point
  // left that is not known.
  std::vector<std::vector<double>> Propose(int count, int iteration) {
    std::vector<std::vector<double>> xs;
    std::vector<double> ys;
    best_ = std::numeric_limits<double>::infinity();
    // The cost model sees the feasible points (the cost without a penalty's kink; the
    // feasibility model marks where the constraints break), or every usable one while fewer than
    // two are feasible.
    int feasible = 0;
    for (const auto& [x, o] : observations_) feasible += o.feasible ? 1 : 0;
    for (const auto& [x, o] : observations_) {
      if (feasible >= 2 ? o.feasible : o.usable) {
        xs.push_back(x);
        ys.push_back(o.cost);
      }
      if (o.feasible) best_ = std::min(best_, o.cost);
    }
    if (xs.size() < 2) {
      // Nothing to model yet (every point failed): space-filling points until two succeed.
      std::vector<std::vector<double>> out;
      for (int tries = 0; tries < 1000 && static_cast<int>(out.size()) < count; ++tries) {
        std::vector<double> x(n_);
        for (double& v : x) v = rng_.Uniform();
        x = plant_.Snap(x);
        if (!observations_.count(x) && std::find(out.begin(), out.end(), x) == out.end()) {
          out.push_back(std::move(x));
        }
      }
      return out;
    }
    SelectModelPoints(&xs, &ys);
    CapOutliers(&ys);
    cost_.SetData(xs, ys);
    if (static_cast<int>(xs.size()) < kRefitAlwaysBelow ||
        xs.size() >= (1.0 + kRefitGrowth) * fitted_size_) {
      gp::FitBounds bounds;
      bounds.length_prior_sd = options_.length_prior;
      cost_.Fit(bounds,
                fitted_size_ == 0 ? options_.fit_restarts : std::min(1, options_.fit_restarts),
                0x5eedULL + static_cast<std::uint64_t>(iteration));
      fitted_size_ = static_cast<double>(xs.size());
    }
    UpdateFeasibilityModel();
    any_feasible_ = std::isfinite(best_);
    if (!any_feasible_) best_ = *std::min_element(ys.begin(), ys.end());

    std::vector<std::vector<double>> out;
    std::set<std::vector<double>> taken;
    for (int k = 0; k < count; ++k) {
      std::vector<double> x = Maximize(taken);
      if (x.empty()) break;
      taken.insert(x);
      out.push_back(x);
      if (k + 1 < count) {
        // Kriging believer: the proposal's predicted cost as a measurement, same hyperparameters.
        double mean = 0.0, var = 0.0;
        cost_.Predict(x, &mean, &var);
        xs.push_back(x);
        ys.push_back(mean);
        const gp::Hyperparameters h = cost_.hyperparameters();
        cost_.SetData(xs, ys);
        cost_.SetHyperparameters(h);
      }
    }
    return out;
  }

 private:
  // The lowest costs, max_model_points of them (all when fewer).
  void SelectModelPoints(std::vector<std::vector<double>>* xs, std::vector<double>* ys) const {
    const std::size_t cap = static_cast<std::size_t>(options_.max_model_points);
    if (xs->size() <= cap) return;
    std::vector<std::size_t> order(xs->size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return (*ys)[a] < (*ys)[b]; });
    std::vector<std::vector<double>> x2;
    std::vector<double> y2;
    for (std::size_t k = 0; k < cap; ++k) {
      x2.push_back((*xs)[order[k]]);
      y2.push_back((*ys)[order[k]]);
    }
    *xs = std::move(x2);
    *ys = std::move(y2);
  }

  static void CapOutliers(std::vector<double>* ys) {
    const double median = MedianOf(*ys);
    std::vector<double> dev;
    for (double y : *ys) dev.push_back(std::abs(y - median));
    const double spread = kSpreadPerMad * MedianOf(dev);
    if (!(spread > 0.0)) return;
    const double cap = median + kCapSpreads * spread;
    for (double& y : *ys) y = std::min(y, cap);
  }

  // +1 / -1 per measured point under the cost model's length scales; off until a point broke a
  // constraint (or failed).
  void UpdateFeasibilityModel() {
    std::vector<std::vector<double>> xs;
    std::vector<double> ys;
    bool any_infeasible = false;
    for (const auto& [x, o] : observations_) {
      xs.push_back(x);
      ys.push_back(o.feasible ? 1.0 : -1.0);
      any_infeasible = any_infeasible || !o.feasible;
    }
    use_feasibility_ = any_infeasible;
    if (!use_feasibility_) return;
    if (xs.size() > static_cast<std::size_t>(options_.max_model_points)) {
      // Capped at max_model_points in the map's order (by coordinates, so the points with the
      // largest first coordinates), not by recency or by nearness to the best region: a
      // known weakness past 100 measured points, kept because Study 6's and 8's figures were
      // measured with it.
      xs.erase(xs.begin(), xs.end() - options_.max_model_points);
      ys.erase(ys.begin(), ys.end() - options_.max_model_points);
    }
    feasibility_.SetData(xs, ys);
    gp::Hyperparameters h = cost_.hyperparameters();
    h.log_signal = 0.0;
    h.log_noise = std::log(1e-2);
    feasibility_.SetHyperparameters(h);
  }

  // Expected improvement below the best feasible cost, times the probability of feasibility.
  double Acquisition(const std::vector<double>& x) const {
    double mean = 0.0, var = 0.0;
    cost_.Predict(x, &mean, &var);
    const double sd = std::sqrt(var);
    double value = gp::ExpectedImprovement(mean, sd, best_ - options_.xi * cost_.y_scale());
    if (use_feasibility_) {
      double fm = 0.0, fv = 0.0;
      feasibility_.Predict(x, &fm, &fv);
      const double pof = gp::NormalCdf(fm / std::sqrt(fv + 1e-2));
      // With no feasible point yet, seek feasibility itself.
      value = any_feasible_ ? value * pof : pof;
    }
    return value;
  }

  bool Free(const std::vector<double>& x, const std::set<std::vector<double>>& taken) const {
    return !observations_.count(x) && !taken.count(x);
  }

  std::vector<double> Maximize(const std::set<std::vector<double>>& taken) {
    std::vector<double> best;
    double best_value = -1.0;
    auto consider = [&](const std::vector<double>& x) {
      if (!Free(x, taken)) return;
      const double v = Acquisition(x);
      if (v > best_value) {
        best_value = v;
        best = x;
      }
    };
    if (!grid_points_.empty()) {
      for (const auto& x : grid_points_) consider(x);
      return best;
    }
    // A pool: random points, and perturbations of the best measured points.
    std::vector<std::pair<double, std::vector<double>>> pool;
    auto pooled = [&](std::vector<double> x) {
      x = plant_.Snap(x);
      if (Free(x, taken)) pool.emplace_back(Acquisition(x), std::move(x));
    };
    for (int k = 0; k < kPoolPoints; ++k) {
      std::vector<double> x(n_);
      for (double& v : x) v = rng_.Uniform();
      pooled(std::move(x));
    }
    std::vector<std::pair<double, std::vector<double>>> ranked;
    for (const auto& [x, o] : observations_) {
      if (o.usable) ranked.emplace_back(o.cost, x);
    }
    std::sort(ranked.begin(), ranked.end());
    for (int b = 0; b < std::min<int>(kPerturbedBest, static_cast<int>(ranked.size())); ++b) {
      for (int k = 0; k < kPerturbationsEach; ++k) {
        const double scale = k % 2 == 0 ? 0.02 : 0.1;
        std::vector<double> x = ranked[b].second;
        for (int i = 0; i < n_; ++i) {
          // Box-Muller normal deviate.
          const double u1 = std::max(rng_.Uniform(), 1e-300), u2 = rng_.Uniform();
          const double z = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979 * u2);
          x[i] = std::clamp(x[i] + scale * z, 0.0, 1.0);
        }
        pooled(std::move(x));
      }
    }
    std::stable_sort(pool.begin(), pool.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    for (int s = 0; s < std::min<int>(kSearchStarts, static_cast<int>(pool.size())); ++s) {
      auto [value, x] = pool[s];
      PatternSearch(&x, &value, taken);
      if (value > best_value) {
        best_value = value;
        best = x;
      }
    }
    if (best.empty() && !pool.empty()) best = pool.front().second;
    return best;
  }

  // Coordinate moves from x, each axis by ± its step size (lattice axes: 8, 4, 2, 1 lattice
  // steps; continuous ones kContinuousSteps), accepted when the acquisition rises; the steps
  // shrink when no move helps.
  void PatternSearch(std::vector<double>* x, double* value,
                     const std::set<std::vector<double>>& taken) {
    for (int level = 0; level < 8; ++level) {
      bool moved = true;
      for (int round = 0; moved && round < 20; ++round) {
        moved = false;
        for (int i = 0; i < n_; ++i) {
          const double h = step_[i] > 0.0 ? step_[i] * std::ldexp(1.0, 3 - std::min(level, 3))
                                           : kContinuousSteps[level];
          if (step_[i] > 0.0 && level > 3) continue;  // Lattice axes are done at one step.
          if (step_[i] >= 1.0) continue;              // A single-valued axis.
          for (double sign : {-1.0, 1.0}) {
            std::vector<double> y = *x;
            y[i] = std::clamp(y[i] + sign * h, 0.0, 1.0);
            y = plant_.Snap(y);
            if (y == *x || !Free(y, taken)) continue;
            const double v = Acquisition(y);
            if (v > *value) {
              *value = v;
              *x = std::move(y);
              moved = true;
            }
          }
        }
      }
    }
  }

  void Enumerate(int axis, std::vector<double> x, std::vector<std::vector<double>>* out) const {
    if (axis == n_) {
      out->push_back(std::move(x));
      return;
    }
    for (double v : lattice_[axis]) {
      x[axis] = v;
      Enumerate(axis + 1, x, out);
    }
  }

  Plant& plant_;
  const BayesOptions& options_;
  SplitMix64 rng_;
  const int n_;
  std::vector<std::vector<double>> lattice_;
  std::vector<double> step_;
  std::vector<std::vector<double>> grid_points_;  // The whole lattice when small enough.
  std::map<std::vector<double>, Observation> observations_;
  gp::GaussianProcess cost_, feasibility_;
  bool use_feasibility_ = false;
  bool any_feasible_ = false;  // A measured point kept every constraint.
  double fitted_size_ = 0.0;  // Model points at the last hyperparameter fit.
  double best_ = 0.0;         // Lowest feasible cost (or lowest cost) measured.
};

}  // namespace
}  // namespace bayes_detail

using bayes_detail::DeclareBayes;
using bayes_detail::Search;

bool BayesOptions::IsValid(std::string* error) const {
  BayesOptions copy = *this;
  OptionBinder binder;
  DeclareBayes(binder, copy);
  return binder.Validate(error);
}

std::vector<OptionInfo> Bayes::OptionList() const {
  return DeclaredOptionList<Options>(kName, DeclareBayes);
}

void Bayes::SetOptions(const std::map<std::string, std::string>& options) {
  options_ = DeclaredOptionsSet(kName, DeclareBayes, options_, options, std::string(kName) + " option ");
}

int Bayes::InitialPoints(int n) const {
  return options_.initial_points > 0 ? options_.initial_points : std::max(3, 2 * n - 1);
}

bool Bayes::IsValid(const Plant& plant, std::string* error) const {
  std::string why;
  if (!options_.IsValid(&why)) {
    if (error) *error = std::string(kName) + " option " + why;
    return false;
  }
  if (plant.dimension() < 1) {
    if (error) *error = "bayes needs at least one actuator";
    return false;
  }
  return true;
}

Summary Bayes::Minimize(Plant& plant, const MinimizeOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::vector<IterationRecord> records;
  auto finish = [&](TerminationType type, std::string message) {
    return MakeSummary(plant, kName, type, std::move(message), std::move(records), seconds());
  };
  const int n = plant.dimension();
  std::string why;
  if (!IsValid(plant, &why)) return finish(TerminationType::kFailure, why);
  std::vector<double> x0;
  if (!ResolveStart(plant, options, &x0, &why)) return finish(TerminationType::kFailure, why);

  Search search(plant, options_, options.seed);
  search.ImportTrace();
  auto record_iteration = [&](int iteration, const std::vector<Evaluation>& got) {
    IterationRecord rec;
    rec.iteration = iteration;
    rec.evaluations = plant.evaluations();
    const Evaluation* best = plant.best();
    rec.best_cost = best ? best->cost.value : Objective::kDegenerateCost;
    if (!got.empty()) {
      rec.cost = got.back().cost.value;
      rec.x = got.back().x;
    } else if (best) {
      rec.cost = best->cost.value;
      rec.x = best->x;
    }
    rec.wall_seconds = seconds();
    records.push_back(std::move(rec));
  };
  auto out_of_budget = [&](int iteration) {
    if (records.empty() && plant.best()) record_iteration(iteration, {});
    return finish(TerminationType::kNoConvergence,
                  "budget spent (" + std::to_string(plant.evaluations()) + " of " +
                      std::to_string(plant.budget().max_evaluations) +
                      " evaluations, or the time limit)");
  };

  int iteration = 0;
  try {
    std::vector<std::vector<double>> points = search.Design(x0, InitialPoints(n));
    for (;; ++iteration) {
      if (iteration >= options_.max_iterations) {
        return finish(TerminationType::kNoConvergence,
                      "max_iterations = " + std::to_string(options_.max_iterations) + " reached");
      }
      if (plant.Exhausted()) return out_of_budget(iteration);
      // The design first (empty when the plant already knew enough points), then proposals.
      if (iteration > 0 || points.empty()) points = search.Propose(options_.batch, iteration);
      if (points.empty()) {
        if (records.empty() && plant.best()) record_iteration(iteration, {});
        return finish(TerminationType::kConvergence,
                      "every point of the lattice has been measured");
      }
      const std::vector<Evaluation> got = plant.EvaluateBatch(points);
      for (const Evaluation& e : got) search.Record(e);
      if (!got.empty()) record_iteration(iteration, got);
      if (got.size() < points.size()) return out_of_budget(iteration);
      if (options.callback) {
        const CallbackReturn answer = options.callback(records.back());
        if (answer == CallbackReturn::kStopSuccess) {
          return finish(TerminationType::kUserSuccess,
                        "stopped by the callback after iteration " + std::to_string(iteration));
        }
        if (answer == CallbackReturn::kAbort) {
          return finish(TerminationType::kUserFailure,
                        "aborted by the callback after iteration " + std::to_string(iteration));
        }
      }
    }
  } catch (const BudgetExhausted&) {
    return out_of_budget(iteration);
  }
}

}  // namespace stereoloop::controllers

STEREOLOOP_REGISTER_CONTROLLER(stereoloop::controllers::Bayes, "bayes",
                               "Bayesian optimisation: a Gaussian process (Matérn 5/2) of the "
                               "cost, expected improvement on the lattice, a feasibility model "
                               "for the constraints")
