// A Gaussian process over the normalised box [0, 1]^d with a Matérn 5/2 kernel and one length
// scale per axis (automatic relevance determination), its hyperparameters fitted by maximum
// marginal likelihood. The `bayes` controller models its cost (and its feasibility) with it.
//
//   k(a, b) = s2 (1 + sqrt(5) r + 5 r^2 / 3) exp(-sqrt(5) r),  r^2 = sum_i ((a_i - b_i) / l_i)^2
//   K = k(X, X) + n2 I
//
// on targets standardised to mean 0, variance 1 (Rasmussen & Williams, "Gaussian Processes for
// Machine Learning", 2006: eq. 4.17 for the kernel, algorithm 2.1 for the prediction, eq. 5.9 for
// the likelihood's gradient).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Dense>

namespace stereoloop::controllers::gp {

// In log space, so that every value is positive and the fit is unconstrained within its bounds.
struct Hyperparameters {
  std::vector<double> log_length;  // ln l_i, per axis [normalised units].
  double log_signal = 0.0;         // ln s2 [standardised target units^2].
  double log_noise = std::log(1e-4);  // ln n2: the nugget; deterministic costs still jitter.
};

// Bounds of the fit [natural units]. A length scale below a lattice step cannot be told from the
// data; above 20 box widths an axis has no effect.
struct FitBounds {
  double min_length = 0.01, max_length = 20.0;
  double min_signal = 0.05, max_signal = 20.0;
  double min_noise = 1e-6, max_noise = 0.5;
  // A log-normal prior on each length scale, ln l ~ N(ln length_prior_median, length_prior_sd^2),
  // added to the likelihood (a maximum a posteriori fit): with a handful of points the
  // likelihood alone often prefers a length far below the points' spacing (every point its own
  // spike) or far above the box (a flat model). length_prior_sd <= 0: no prior.
  double length_prior_median = 0.5;
  double length_prior_sd = 0.0;
};

class GaussianProcess {
 public:
  // The data: rows of x in [0, 1]^d, one target each (finite). Standardises the targets and
  // factorises with the current hyperparameters (the defaults: every length 0.3) when the
  // dimension changed. Needs at least one point.
  void SetData(const std::vector<std::vector<double>>& x, const std::vector<double>& y);
  // Replaces the hyperparameters and refactorises; false when the kernel matrix is not positive
  // definite even with the nugget (then the previous factorisation stays).
  bool SetHyperparameters(const Hyperparameters& h);
  const Hyperparameters& hyperparameters() const { return h_; }

  // Maximum marginal likelihood (times the length scales' prior, if `bounds` sets one): L-BFGS
  // (NLopt LD_LBFGS) from the current hyperparameters and from `restarts` random starts drawn
  // with `seed`, within `bounds`. Keeps the best; false when
  // no start gave a finite likelihood (the hyperparameters are then unchanged).
  bool Fit(const FitBounds& bounds, int restarts, std::uint64_t seed, int max_evaluations = 60);

  // ln p(y | X, h) of the standardised targets, and its gradient by (log_length..., log_signal,
  // log_noise) when `gradient` is not null. -inf when K is not positive definite.
  double LogMarginalLikelihood(const Hyperparameters& h, std::vector<double>* gradient) const;

  // Posterior mean and variance of the latent function at x, in the targets' units.
  void Predict(const std::vector<double>& x, double* mean, double* variance) const;

  int size() const { return static_cast<int>(x_.rows()); }
  int dimension() const { return static_cast<int>(x_.cols()); }
  double y_mean() const { return y_mean_; }
  double y_scale() const { return y_scale_; }

 private:
  double Kernel(const double* a, const double* b, const std::vector<double>& inv_length2,
                double signal) const;
  bool Factorize();

  // n x d, row-major: a point's coordinates are contiguous for the kernel.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> x_;
  Eigen::VectorXd y_;  // Standardised.
  double y_mean_ = 0.0, y_scale_ = 1.0;
  Hyperparameters h_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::VectorXd alpha_;  // K^-1 y.
  std::vector<double> inv_length2_;
  double signal_ = 1.0;
};

// Standard normal density and distribution function.
double NormalPdf(double z);
double NormalCdf(double z);
// Expected improvement below `best` of a Gaussian with `mean` and `sd` (minimisation); 0 for
// sd <= 0 unless mean < best.
double ExpectedImprovement(double mean, double sd, double best);

}  // namespace stereoloop::controllers::gp
