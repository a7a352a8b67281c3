#include "controllers/gaussian_process.h"

#include <algorithm>
#include <cassert>
#include <limits>
#include <numbers>

#include <nlopt.hpp>

#include "controllers/split_mix.h"

namespace stereoloop::controllers::gp {

namespace {

constexpr double kSqrt5 = 2.23606797749978969641;
constexpr double kDefaultLength = 0.3;  // Before the first fit: a third of the box.

// The fit's parameters, in order: ln l_1..ln l_d, ln s2, ln n2.
std::vector<double> Pack(const Hyperparameters& h) {
  std::vector<double> v = h.log_length;
  v.push_back(h.log_signal);
  v.push_back(h.log_noise);
  return v;
}

Hyperparameters Unpack(const std::vector<double>& v) {
  Hyperparameters h;
  h.log_length.assign(v.begin(), v.end() - 2);
  h.log_signal = v[v.size() - 2];
  h.log_noise = v.back();
  return h;
}

}  // namespace

double NormalPdf(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2.0 * std::numbers::pi); }

double NormalCdf(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

double ExpectedImprovement(double mean, double sd, double best) {
  if (!(sd > 0.0)) return std::max(0.0, best - mean);
  const double z = (best - mean) / sd;
  return (best - mean) * NormalCdf(z) + sd * NormalPdf(z);
}

double GaussianProcess::Kernel(const double* a, const double* b,
                               const std::vector<double>& inv_length2, double signal) const {
  double r2 = 0.0;
  for (std::size_t i = 0; i < inv_length2.size(); ++i) {
    const double d = a[i] - b[i];
    r2 += d * d * inv_length2[i];
  }
  const double r = std::sqrt(r2);
  return signal * (1.0 + kSqrt5 * r + 5.0 / 3.0 * r2) * std::exp(-kSqrt5 * r);
}

void GaussianProcess::SetData(const std::vector<std::vector<double>>& x,
                              const std::vector<double>& y) {
  assert(!x.empty() && x.size() == y.size());
  const int n = static_cast<int>(x.size());
  const int d = static_cast<int>(x[0].size());
  // Row-major copy so that a point's coordinates are contiguous for the kernel.
  x_.resize(n, d);
  for (int k = 0; k < n; ++k) {
    for (int i = 0; i < d; ++i) x_(k, i) = x[k][i];
  }
  double mean = 0.0;
  for (double v : y) mean += v;
  mean /= n;
  double var = 0.0;
  for (double v : y) var += (v - mean) * (v - mean);
  var /= n;
  y_mean_ = mean;
  // A constant target (or one point) has no spread: unit scale keeps the prediction finite.
  y_scale_ = var > 1e-300 ? std::sqrt(var) : 1.0;
  y_.resize(n);
  for (int k = 0; k < n; ++k) y_[k] = (y[k] - y_mean_) / y_scale_;
  if (static_cast<int>(h_.log_length.size()) != d) {
    h_ = Hyperparameters{};
    h_.log_length.assign(d, std::log(kDefaultLength));
  }
  if (!SetHyperparameters(h_)) {
    // The nugget floor failed to regularise (duplicated points and a tiny nugget): raise it.
    Hyperparameters safer = h_;
    safer.log_noise = std::max(h_.log_noise, std::log(1e-2));
    SetHyperparameters(safer);
  }
}

bool GaussianProcess::SetHyperparameters(const Hyperparameters& h) {
  const Hyperparameters old = h_;
  h_ = h;
  if (Factorize()) return true;
  h_ = old;
  Factorize();
  return false;
}

bool GaussianProcess::Factorize() {
  const int n = size(), d = dimension();
  inv_length2_.resize(d);
  for (int i = 0; i < d; ++i) inv_length2_[i] = std::exp(-2.0 * h_.log_length[i]);
  signal_ = std::exp(h_.log_signal);
  Eigen::MatrixXd k(n, n);
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b <= a; ++b) {
      k(a, b) = k(b, a) = Kernel(&x_(a, 0), &x_(b, 0), inv_length2_, signal_);
    }
    k(a, a) += std::exp(h_.log_noise);
  }
  llt_.compute(k);
  if (llt_.info() != Eigen::Success) return false;
  alpha_ = llt_.solve(y_);
  return alpha_.allFinite();
}

double GaussianProcess::LogMarginalLikelihood(const Hyperparameters& h,
                                              std::vector<double>* gradient) const {
  const int n = size(), d = dimension();
  std::vector<double> inv_length2(d);
  for (int i = 0; i < d; ++i) inv_length2[i] = std::exp(-2.0 * h.log_length[i]);
  const double signal = std::exp(h.log_signal), noise = std::exp(h.log_noise);
  Eigen::MatrixXd k(n, n);
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b <= a; ++b) k(a, b) = k(b, a) = Kernel(&x_(a, 0), &x_(b, 0), inv_length2, signal);
    k(a, a) += noise;
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(k);
  if (llt.info() != Eigen::Success) return -std::numeric_limits<double>::infinity();
  const Eigen::VectorXd alpha = llt.solve(y_);
  const Eigen::MatrixXd l = llt.matrixL();
  double log_det = 0.0;
  for (int a = 0; a < n; ++a) log_det += 2.0 * std::log(l(a, a));
  const double value =
      -0.5 * y_.dot(alpha) - 0.5 * log_det - 0.5 * n * std::log(2.0 * std::numbers::pi);
  if (!std::isfinite(value)) return -std::numeric_limits<double>::infinity();
  if (gradient != nullptr) {
    // d lnp / d theta = 1/2 tr((alpha alpha^T - K^-1) dK/dtheta), summed over the symmetric
    // pairs once (off-diagonal terms twice).
    const Eigen::MatrixXd w =
        alpha * alpha.transpose() - llt.solve(Eigen::MatrixXd::Identity(n, n));
    gradient->assign(d + 2, 0.0);
    std::vector<double>& g = *gradient;
    for (int a = 0; a < n; ++a) {
      for (int b = 0; b < a; ++b) {
        double r2 = 0.0;
        for (int i = 0; i < d; ++i) {
          const double diff = x_(a, i) - x_(b, i);
          r2 += diff * diff * inv_length2[i];
        }
        const double r = std::sqrt(r2);
        const double e = std::exp(-kSqrt5 * r);
        const double kab = signal * (1.0 + kSqrt5 * r + 5.0 / 3.0 * r2) * e;
        const double radial = signal * 5.0 / 3.0 * (1.0 + kSqrt5 * r) * e;  // times d_i^2 / l_i^2
        const double wab = w(a, b);  // Counted twice (a, b) and (b, a): 1/2 * 2.
        for (int i = 0; i < d; ++i) {
          const double diff = x_(a, i) - x_(b, i);
          g[i] += wab * radial * diff * diff * inv_length2[i];
        }
        g[d] += wab * kab;
      }
      g[d] += 0.5 * w(a, a) * signal;  // k(a, a) = s2.
      g[d + 1] += 0.5 * w(a, a) * noise;
    }
  }
  return value;
}

bool GaussianProcess::Fit(const FitBounds& bounds, int restarts, std::uint64_t seed,
                          int max_evaluations) {
  const int d = dimension();
  const int p = d + 2;
  std::vector<double> lo(p), hi(p);
  for (int i = 0; i < d; ++i) {
    lo[i] = std::log(bounds.min_length);
    hi[i] = std::log(bounds.max_length);
  }
  lo[d] = std::log(bounds.min_signal);
  hi[d] = std::log(bounds.max_signal);
  lo[d + 1] = std::log(bounds.min_noise);
  hi[d + 1] = std::log(bounds.max_noise);

  std::vector<std::vector<double>> starts = {Pack(h_)};
  SplitMix64 rng(seed);
  for (int s = 0; s < restarts; ++s) {
    std::vector<double> v(p);
    for (int i = 0; i < p; ++i) v[i] = lo[i] + rng.Uniform() * (hi[i] - lo[i]);
    // Restarts draw the lengths around the box's scale and a small nugget: a random noise level
    // of up to 0.5 mostly finds the "all noise" optimum.
    v[d + 1] = std::log(1e-4);
    starts.push_back(std::move(v));
  }

  struct Context {
    const GaussianProcess* gp;
    const FitBounds* bounds;
    int d;
  } context{this, &bounds, d};
  auto objective = [](const std::vector<double>& v, std::vector<double>& grad, void* data) {
    const auto* c = static_cast<const Context*>(data);
    std::vector<double> g;
    double value = c->gp->LogMarginalLikelihood(Unpack(v), grad.empty() ? nullptr : &g);
    if (!std::isfinite(value)) {
      if (!grad.empty()) std::fill(grad.begin(), grad.end(), 0.0);
      return 1e300;
    }
    if (c->bounds->length_prior_sd > 0.0) {
      const double mu = std::log(c->bounds->length_prior_median);
      const double var = c->bounds->length_prior_sd * c->bounds->length_prior_sd;
      for (int i = 0; i < c->d; ++i) {
        value -= 0.5 * (v[i] - mu) * (v[i] - mu) / var;
        if (!g.empty()) g[i] -= (v[i] - mu) / var;
      }
    }
    // NLopt minimises: the negative log likelihood.
    for (std::size_t i = 0; i < grad.size(); ++i) grad[i] = -g[i];
    return -value;
  };

  double best = -std::numeric_limits<double>::infinity();
  std::vector<double> best_v;
  for (std::vector<double> v : starts) {
    for (int i = 0; i < p; ++i) v[i] = std::clamp(v[i], lo[i], hi[i]);
    nlopt::opt opt(nlopt::LD_LBFGS, static_cast<unsigned>(p));
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_min_objective(objective, &context);
    opt.set_maxeval(max_evaluations);
    opt.set_ftol_rel(1e-6);
    double f = 0.0;
    try {
      opt.optimize(v, f);
    } catch (const std::exception&) {
      // Roundoff or a failed line search: v holds the last point NLopt accepted.
      f = -LogMarginalLikelihood(Unpack(v), nullptr);
    }
    const double value = -f;
    if (std::isfinite(value) && value < 1e299 && value > best) {
      best = value;
      best_v = v;
    }
  }
  if (best_v.empty()) return false;
  return SetHyperparameters(Unpack(best_v));
}

void GaussianProcess::Predict(const std::vector<double>& x, double* mean, double* variance) const {
  const int n = size();
  Eigen::VectorXd k(n);
  for (int a = 0; a < n; ++a) k[a] = Kernel(x.data(), &x_(a, 0), inv_length2_, signal_);
  const double m = k.dot(alpha_);
  const Eigen::VectorXd v = llt_.matrixL().solve(k);
  const double var = std::max(0.0, signal_ - v.squaredNorm());
  *mean = y_mean_ + y_scale_ * m;
  *variance = var * y_scale_ * y_scale_;
}

}  // namespace stereoloop::controllers::gp
