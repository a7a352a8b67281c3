// `bayes`: Bayesian optimisation on the actuator lattice.
//
// A space-filling design of 2n - 1 points (the start and a maximin Latin hypercube, snapped), then
// one proposal per iteration (or `batch` of them, by the kriging believer): the lattice point of
// greatest expected improvement under a Gaussian process of the cost (Matérn 5/2, one length
// scale per axis, fitted by maximum marginal likelihood; gaussian_process.h), times the
// probability of feasibility under a second process of the constraints (+1 feasible, -1 not)
// once a point has broken one. The acquisition is maximised over the whole lattice when it has at
// most `enumerate_limit` points, otherwise by a pattern search on the lattice from the best of a
// random pool and of perturbations of the best points. Points the plant already measured (an
// earlier run's, or a warm start's) are data from the first iteration on. See
// docs/controllers.md for the algorithm, its options and its cost.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "stereoloop/controller.h"

namespace stereoloop::controllers {

struct BayesOptions {
  // Points of the initial design, the start included; 0 = max(3, 2n - 1) (7 for opencv-bm's
  // four actuators: Study 8's tuning scenes found 2n + 1 leaves too few model-led evaluations in
  // the first ten). Points the plant measured before count towards it. >= 0.
  int initial_points = 0;
  // The initial design besides the start: a maximin Latin hypercube over the box, or a star, each
  // actuator moved alone from the start a quarter of the box each way.
  enum class Design { kLatinHypercube, kStar };
  Design design = Design::kLatinHypercube;
  // Proposals per iteration, evaluated together (EvaluateBatch, on TBB): 1 is the most
  // sample-efficient; k > 1 proposes k points by the kriging believer (each proposal's predicted
  // cost taken as measured for the next), for k-fold parallel matcher runs. 1..64.
  int batch = 1;
  // The process sees at most this many measured points, the lowest costs (its cost grows with
  // the cube of their number; the best points matter most for where to look next). 10..1000.
  int max_model_points = 100;
  // Lattices with at most this many points have their acquisition maximised over every point;
  // larger ones (or continuous axes) by the pattern search. 0..1000000.
  int enumerate_limit = 4096;
  // Exploration margin of the expected improvement, in standard deviations of the measured
  // costs: larger values explore more. >= 0.
  double xi = 0.01;
  // Random restarts of the marginal-likelihood fit, besides the last fit's hyperparameters. 0..20.
  int fit_restarts = 2;
  // Spread of the log-normal prior on each length scale (median half the box), in ln units; 0 =
  // none (maximum likelihood). A prior keeps the first fits, on a handful of points, from
  // extreme length scales (on Study 8's tuning scenes it made the first proposals much better:
  // docs/controllers.md). 0..10.
  double length_prior = 1.5;
  // Iterations (model fit + proposals) before NO_CONVERGENCE. >= 1.
  int max_iterations = 100000;

  bool IsValid(std::string* error) const;
};

class Bayes : public ControllerWithOptions<BayesOptions> {
 public:
  static constexpr const char* kName = "bayes";

  std::vector<OptionInfo> OptionList() const override;
  void SetOptions(const std::map<std::string, std::string>& options) override;
  bool IsValid(const Plant& plant, std::string* error) const override;
  Summary Minimize(Plant& plant, const MinimizeOptions& options) override;

  // The initial design's size for a plant of dimension n (resolves initial_points = 0):
  // max(3, 2n - 1).
  int InitialPoints(int n) const;
};

}  // namespace stereoloop::controllers
