#include "controllers/ceres_surrogate.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numeric>
#include <utility>

#include "controllers/split_mix.h"
#include "stereoloop/controller_options.h"
#include "stereoloop/text.h"
#include "stereoloop/error.h"
#include "stereoloop/registry.h"
#include "stereoloop/summary_builder.h"

namespace stereoloop::controllers {

const char* ToString(SurrogateLoss loss) {
  switch (loss) {
    case SurrogateLoss::kNone:
      return "none";
    case SurrogateLoss::kHuber:
      return "huber";
    case SurrogateLoss::kSoftL1:
      return "soft_l1";
    case SurrogateLoss::kCauchy:
      return "cauchy";
  }
  return "unknown";
}

namespace {

constexpr double kMaxRadius = 0.5;        // Half the box: the trust region never needs more.
constexpr double kShrinkBelow = 0.25;     // Ratio below which a step failed.
constexpr double kExpandAbove = 0.75;     // Ratio above which a boundary step expands the region.
constexpr double kSpreadPerMad = 1.4826;  // Median absolute residual -> Gaussian sigma.
constexpr int kRobustPasses = 4;  // Robust re-fits, each with the scale of the last residuals.

using Rng = SplitMix64;

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) {
    m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return m;
}

}  // namespace

// ---- the quadratic model -------------------------------------------------------------------

namespace surrogate {
namespace {

using Kind = QuadraticModel::Kind;

int CoefficientCount(Kind kind, int n) {
  switch (kind) {
    case Kind::kConstant:
      return 1;
    case Kind::kLinear:
      return 1 + n;
    case Kind::kDiagonal:
      return 1 + 2 * n;
    case Kind::kFull:
      return 1 + 2 * n + n * (n - 1) / 2;
  }
  return 1;
}

// The basis functions of the model at u, in the order of the coefficients.
Eigen::VectorXd Basis(const std::vector<double>& u, Kind kind) {
  const int n = static_cast<int>(u.size());
  Eigen::VectorXd phi(CoefficientCount(kind, n));
  int k = 0;
  phi[k++] = 1.0;
  for (int i = 0; i < n; ++i) phi[k++] = u[i];
  if (kind == Kind::kDiagonal || kind == Kind::kFull) {
    for (int i = 0; i < n; ++i) phi[k++] = 0.5 * u[i] * u[i];
  }
  if (kind == Kind::kFull) {
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) phi[k++] = u[i] * u[j];
    }
  }
  return phi;
}

bool DeterminesModel(const std::vector<FitSample>& samples, Kind kind, int n) {
  const int p = CoefficientCount(kind, n);
  if (static_cast<int>(samples.size()) < p) return false;
  Eigen::MatrixXd phi(samples.size(), p);
  for (std::size_t s = 0; s < samples.size(); ++s) phi.row(s) = Basis(samples[s].u, kind);
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(phi);
  qr.setThreshold(1e-6);  // Relative pivot: nearly collinear designs count as rank deficient.
  return qr.rank() == p;
}

// Residual of one sample: m(u) - cost, the coefficients split into the blocks
// c (1), g (n), diagonal of H (n), off-diagonal of H (n(n-1)/2), as many as `kind` uses.
struct QuadraticResidual {
  std::vector<double> u;
  double cost = 0.0;
  Kind kind = Kind::kLinear;

  template <typename T>
  bool operator()(T const* const* p, T* residual) const {
    const int n = static_cast<int>(u.size());
    T m = p[0][0];
    for (int i = 0; i < n; ++i) m += p[1][i] * u[i];
    if (kind == Kind::kDiagonal || kind == Kind::kFull) {
      for (int i = 0; i < n; ++i) m += 0.5 * p[2][i] * (u[i] * u[i]);
    }
    if (kind == Kind::kFull && n > 1) {
      int k = 0;
      for (int i = 0; i < n; ++i) {
        for (int j = i + 1; j < n; ++j) m += p[3][k++] * (u[i] * u[j]);
      }
    }
    residual[0] = m - cost;
    return true;
  }
};

ceres::LossFunction* MakeLoss(SurrogateLoss loss, double scale) {
  switch (loss) {
    case SurrogateLoss::kNone:
      return nullptr;
    case SurrogateLoss::kHuber:
      return new ceres::HuberLoss(scale);
    case SurrogateLoss::kSoftL1:
      return new ceres::SoftLOneLoss(scale);
    case SurrogateLoss::kCauchy:
      return new ceres::CauchyLoss(scale);
  }
  return nullptr;
}

// One Ceres solve of the model's coefficients (in place) under `loss` at `scale`.
void Solve(const std::vector<FitSample>& samples, Kind kind, SurrogateLoss loss, double scale,
           std::vector<std::vector<double>>* blocks) {
  ceres::Problem problem;
  std::vector<double*> params;
  for (auto& b : *blocks) params.push_back(b.data());
  for (const FitSample& s : samples) {
    auto* cost = new ceres::DynamicAutoDiffCostFunction<QuadraticResidual, 8>(
        new QuadraticResidual{s.u, s.cost, kind});
    for (const auto& b : *blocks) cost->AddParameterBlock(static_cast<int>(b.size()));
    cost->SetNumResiduals(1);
    problem.AddResidualBlock(cost, MakeLoss(loss, scale), params);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-14;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-14;
  options.num_threads = 1;  // Deterministic and cheap: a handful of residuals.
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
}

}  // namespace

double QuadraticModel::operator()(const std::vector<double>& u) const {
  double m = c;
  const std::size_t n = u.size();
  for (std::size_t i = 0; i < n; ++i) {
    m += g[i] * u[i];
    for (std::size_t j = 0; j < n; ++j) m += 0.5 * u[i] * h[i][j] * u[j];
  }
  return m;
}

bool FitQuadratic(const std::vector<FitSample>& samples, int n, const FitOptions& options,
                  QuadraticModel* model) {
  Kind kind = Kind::kConstant;
  for (Kind k : {Kind::kFull, Kind::kDiagonal, Kind::kLinear}) {
    if (DeterminesModel(samples, k, n)) {
      kind = k;
      break;
    }
  }
  if (kind == Kind::kConstant) return false;

  std::vector<double> costs;
  for (const FitSample& s : samples) costs.push_back(s.cost);
  const double median_cost = Median(costs);
  std::vector<std::vector<double>> blocks = {{median_cost}, std::vector<double>(n, 0.0)};
  if (kind == Kind::kDiagonal || kind == Kind::kFull) blocks.emplace_back(n, 0.0);
  if (kind == Kind::kFull && n > 1) blocks.emplace_back(n * (n - 1) / 2, 0.0);

  // Least squares first; the robust passes then take their scale from the current residuals
  // (their median absolute value), so the scale means the same on any cost range and tightens as
  // the outliers lose their pull. An exact fit (spread ~ 0) needs no robust pass.
  Solve(samples, kind, SurrogateLoss::kNone, 1.0, &blocks);
  if (options.loss != SurrogateLoss::kNone) {
    const double floor = 1e-9 * (1.0 + std::abs(median_cost));
    double last_spread = std::numeric_limits<double>::infinity();
    for (int pass = 0; pass < kRobustPasses; ++pass) {
      std::vector<double> abs_residuals;
      for (const FitSample& s : samples) {
        const QuadraticResidual r{s.u, s.cost, kind};
        std::vector<const double*> p;
        for (const auto& b : blocks) p.push_back(b.data());
        double residual = 0.0;
        r(p.data(), &residual);
        abs_residuals.push_back(std::abs(residual));
      }
      const double spread = kSpreadPerMad * Median(abs_residuals);
      if (spread <= floor || spread > 0.9 * last_spread) break;
      Solve(samples, kind, options.loss, options.loss_scale * spread, &blocks);
      last_spread = spread;
    }
  }

  model->kind = kind;
  model->c = blocks[0][0];
  model->g = blocks[1];
  model->h.assign(n, std::vector<double>(n, 0.0));
  if (blocks.size() > 2) {
    for (int i = 0; i < n; ++i) model->h[i][i] = blocks[2][i];
  }
  if (blocks.size() > 3) {
    int k = 0;
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        model->h[i][j] = model->h[j][i] = blocks[3][k++];
      }
    }
  }
  return true;
}

std::vector<double> MinimizeInBox(const QuadraticModel& model, const std::vector<double>& lo,
                                  const std::vector<double>& hi) {
  const int n = static_cast<int>(lo.size());
  std::vector<double> best(n, 0.0);
  double best_value = model(best);
  double best_norm = 0.0;
  auto consider = [&](std::vector<double> u) {
    for (int i = 0; i < n; ++i) u[i] = std::clamp(u[i], lo[i], hi[i]);
    const double value = model(u);
    double norm = 0.0;
    for (double v : u) norm += v * v;
    const double tie = 1e-12 * (1.0 + std::abs(best_value));
    if (value < best_value - tie || (value <= best_value + tie && norm < best_norm)) {
      best = std::move(u);
      best_value = value;
      best_norm = norm;
    }
  };

  Eigen::MatrixXd h(n, n);
  Eigen::VectorXd g(n);
  for (int i = 0; i < n; ++i) {
    g[i] = model.g[i];
    for (int j = 0; j < n; ++j) h(i, j) = model.h[i][j];
  }

  if (n <= 8) {
    // The global minimum lies in the relative interior of some face of the box, where the model
    // restricted to the face is stationary; a face whose restricted Hessian is singular has its
    // minimum on a smaller face too. So the stationary points of all 3^n faces (each axis free,
    // at lo or at hi) contain the minimum.
    int faces = 1;
    for (int i = 0; i < n; ++i) faces *= 3;
    for (int code = 0; code < faces; ++code) {
      std::vector<double> u(n, 0.0);
      std::vector<int> free_axes;
      for (int i = 0, c = code; i < n; ++i, c /= 3) {
        if (c % 3 == 0) free_axes.push_back(i);
        u[i] = c % 3 == 1 ? lo[i] : hi[i];
      }
      const int f = static_cast<int>(free_axes.size());
      if (f > 0) {
        Eigen::MatrixXd hf(f, f);
        Eigen::VectorXd rhs(f);
        for (int a = 0; a < f; ++a) {
          rhs[a] = -g[free_axes[a]];
          for (int i = 0; i < n; ++i) {
            if (std::find(free_axes.begin(), free_axes.end(), i) == free_axes.end()) {
              rhs[a] -= h(free_axes[a], i) * u[i];
            }
          }
          for (int b = 0; b < f; ++b) hf(a, b) = h(free_axes[a], free_axes[b]);
        }
        Eigen::FullPivLU<Eigen::MatrixXd> lu(hf);
        lu.setThreshold(1e-10);
        if (!lu.isInvertible()) continue;
        const Eigen::VectorXd uf = lu.solve(rhs);
        bool inside = true;
        for (int a = 0; a < f; ++a) {
          const int i = free_axes[a];
          const double tol = 1e-12 * (1.0 + hi[i] - lo[i]);
          inside = inside && uf[a] >= lo[i] - tol && uf[a] <= hi[i] + tol;
          u[i] = uf[a];
        }
        if (!inside) continue;
      }
      consider(std::move(u));
    }
    return best;
  }

  // Many axes: projected gradient from the centre, the clamped Newton point and the corner the
  // gradient points to.
  const double lipschitz = std::max(h.norm(), 1e-12);
  std::vector<std::vector<double>> starts(3, std::vector<double>(n, 0.0));
  Eigen::FullPivLU<Eigen::MatrixXd> lu(h);
  if (lu.isInvertible()) {
    const Eigen::VectorXd newton = lu.solve(-g);
    for (int i = 0; i < n; ++i) starts[1][i] = newton[i];
  }
  for (int i = 0; i < n; ++i) starts[2][i] = g[i] > 0.0 ? lo[i] : hi[i];
  for (auto u : starts) {
    for (int it = 0; it < 2000; ++it) {
      for (int i = 0; i < n; ++i) u[i] = std::clamp(u[i], lo[i], hi[i]);
      Eigen::VectorXd grad = g;
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) grad[i] += h(i, j) * u[j];
      }
      for (int i = 0; i < n; ++i) u[i] -= grad[i] / lipschitz;
    }
    consider(std::move(u));
  }
  return best;
}

}  // namespace surrogate

// ---- options ---------------------------------------------------------------------------------

namespace {

void DeclareCeres(OptionBinder& b, CeresSurrogate::Options& o) {
  b.Add("initial_radius", &o.initial_radius,
        "starting trust-region half-width, normalised box units, (0, 0.5]")
      .GreaterThan(0)
      .AtMost(kMaxRadius)
      .Note("(normalised box)");
  // At most initial_radius: checked in Options::IsValid.
  b.Add("min_radius", &o.min_radius,
        "radius on continuous axes at which a step without progress converges, (0, "
        "initial_radius]")
      .GreaterThan(0);
  b.Add("design_size", &o.design_size,
        "distinct samples per fit; 0 = (n+1)(n+2)/2 + n, else >= n + 1")
      .AtLeast(0)
      .Note("(0 = automatic, else >= n + 1)");
  std::vector<std::pair<std::string, SurrogateLoss>> losses;
  for (SurrogateLoss l : {SurrogateLoss::kNone, SurrogateLoss::kHuber, SurrogateLoss::kSoftL1,
                          SurrogateLoss::kCauchy}) {
    losses.emplace_back(ToString(l), l);
  }
  b.AddChoice("loss", &o.loss, std::move(losses),
              "robust loss of the fit: none, huber, soft_l1, cauchy");
  b.Add("loss_scale", &o.loss_scale,
        "robust loss scale in multiples of the least-squares residual spread, > 0")
      .GreaterThan(0)
      .Note("(multiple of the residual spread)");
  b.Add("shrink_factor", &o.shrink_factor, "radius multiplier after a failed step, (0, 1)")
      .GreaterThan(0)
      .LessThan(1);
  b.Add("max_iterations", &o.max_iterations, "fit-and-step iterations, >= 1").AtLeast(1);
}

}  // namespace

bool CeresSurrogate::Options::IsValid(std::string* error) const {
  Options copy = *this;
  OptionBinder binder(kName);
  DeclareCeres(binder, copy);
  if (!binder.Validate(error)) return false;
  if (min_radius > initial_radius) {
    if (error) {
      *error = std::string(kName) + " option min_radius = " + FormatBrief(min_radius) +
               "; must be in (0, initial_radius = " + FormatBrief(initial_radius) + "]";
    }
    return false;
  }
  return true;
}

std::vector<OptionInfo> CeresSurrogate::OptionList() const {
  return DeclaredOptionList<Options>(kName, DeclareCeres);
}

void CeresSurrogate::SetOptions(const std::map<std::string, std::string>& options) {
  options_ = DeclaredOptionsSet(kName, DeclareCeres, options_, options);
}

int CeresSurrogate::DesignSize(int n) const {
  return options_.design_size > 0 ? options_.design_size : (n + 1) * (n + 2) / 2 + n;
}

bool CeresSurrogate::IsValid(const Plant& plant, std::string* error) const {
  if (!options_.IsValid(error)) return false;
  const int n = plant.dimension();
  if (options_.design_size > 0 && options_.design_size < n + 1) {
    if (error) {
      *error = std::string(kName) +
               " option design_size = " + std::to_string(options_.design_size) +
               "; must be 0 (automatic) or >= n + 1 = " + std::to_string(n + 1) + " for this plant";
    }
    return false;
  }
  return true;
}

// ---- the search ------------------------------------------------------------------------------

namespace {

struct Sample {
  double cost = 0.0;
  bool degenerate = false;
};

// The plant flags costs it could not measure (kDegenerateCost); regular costs are used as they are.
bool IsDegenerate(const Evaluation& e) { return e.cost.degenerate; }

}  // namespace

Summary CeresSurrogate::Minimize(Plant& plant, const MinimizeOptions& options) {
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

  std::vector<double> step(n);
  for (int i = 0; i < n; ++i) step[i] = plant.LatticeStep(i);
  // The radius at which every axis is at its floor: one lattice step, or min_radius.
  double floor_radius = kMaxRadius;
  for (int i = 0; i < n; ++i) {
    floor_radius = std::min(
        floor_radius, step[i] > 0.0 ? std::max(step[i], options_.min_radius) : options_.min_radius);
  }
  // Per-axis half-width: a whole number of lattice steps, at least one.
  auto axis_radius = [&](double r, int i) {
    if (step[i] <= 0.0) return r;
    return step[i] * std::max(1.0, std::floor(r / step[i] + 1e-9));
  };

  const int design_size = DesignSize(n);
  Rng rng(options.seed);
  std::map<std::vector<double>, Sample> samples;  // Snapped point -> what it cost (this run).
  std::vector<double> center;
  double center_cost = 0.0;
  auto record = [&](const Evaluation& e) {
    samples[e.x] = Sample{e.cost.value, IsDegenerate(e)};
    if (center.empty() || e.cost.value < center_cost) {
      center = e.x;
      center_cost = e.cost.value;
    }
  };
  int iteration = 0;
  // The budget can run out inside an iteration (during its design or its step); that iteration
  // is still recorded, at the incumbent, so every run has at least one record.
  auto out_of_budget = [&] {
    if (static_cast<int>(records.size()) <= iteration && !center.empty()) {
      IterationRecord rec;
      rec.iteration = iteration;
      rec.evaluations = plant.evaluations();
      rec.cost = center_cost;
      rec.best_cost = center_cost;
      rec.x = center;
      rec.wall_seconds = seconds();
      records.push_back(std::move(rec));
    }
    return finish(TerminationType::kNoConvergence,
                  "budget spent (" + std::to_string(plant.evaluations()) + " of " +
                      std::to_string(plant.budget().max_evaluations) +
                      " evaluations, or the time limit) before the search converged");
  };

  try {
    record(plant.Evaluate(plant.Snap(x0)));
    double radius = options_.initial_radius;
    for (;; ++iteration) {
      if (iteration >= options_.max_iterations) {
        return finish(TerminationType::kNoConvergence,
                      "max_iterations = " + std::to_string(options_.max_iterations) +
                          " reached at radius " + FormatBrief(radius));
      }
      if (plant.Exhausted()) return out_of_budget();
      const std::vector<double> c = center;
      const double f_c = center_cost;
      std::vector<double> r(n), lo(n), hi(n);
      for (int i = 0; i < n; ++i) {
        r[i] = axis_radius(radius, i);
        lo[i] = std::max(0.0, c[i] - r[i]);
        hi[i] = std::min(1.0, c[i] + r[i]);
      }
      auto inside = [&](const std::vector<double>& x) {
        for (int i = 0; i < n; ++i) {
          if (std::abs(x[i] - c[i]) > r[i] * (1.0 + 1e-9)) return false;
        }
        return true;
      };

      // The design: known points in the trust region, a star point wherever an axis has no
      // sample in the outer half of the region on one side, then a Latin hypercube.
      std::vector<std::vector<double>> known, fresh;
      for (const auto& [x, s] : samples) {
        if (inside(x)) known.push_back(x);
      }
      auto is_new = [&](const std::vector<double>& x) {
        return !samples.count(x) && std::find(fresh.begin(), fresh.end(), x) == fresh.end();
      };
      for (int i = 0; i < n; ++i) {
        for (int side : {-1, 1}) {
          const double room = side < 0 ? c[i] - lo[i] : hi[i] - c[i];
          if (room < 0.5 * r[i]) continue;  // Against the box edge: nothing to sample there.
          bool covered = false;
          for (const auto& x : known) covered = covered || side * (x[i] - c[i]) >= 0.5 * r[i];
          if (covered) continue;
          std::vector<double> x = c;
          x[i] = side < 0 ? lo[i] : hi[i];
          x = plant.Snap(x);
          if (is_new(x)) fresh.push_back(std::move(x));
        }
      }
      for (int round = 0; round < 4; ++round) {
        const int need = design_size - static_cast<int>(known.size() + fresh.size());
        if (need <= 0) break;
        std::vector<std::vector<int>> strata(n);
        for (int i = 0; i < n; ++i) {
          strata[i].resize(need);
          std::iota(strata[i].begin(), strata[i].end(), 0);
          for (int k = need - 1; k > 0; --k) std::swap(strata[i][k], strata[i][rng.Below(k + 1)]);
        }
        for (int k = 0; k < need; ++k) {
          std::vector<double> x(n);
          for (int i = 0; i < n; ++i) {
            x[i] = lo[i] + (strata[i][k] + rng.Uniform()) / need * (hi[i] - lo[i]);
          }
          x = plant.Snap(x);
          if (is_new(x)) fresh.push_back(std::move(x));
        }
      }
      if (!fresh.empty()) {
        const std::vector<Evaluation> got = plant.EvaluateBatch(fresh);
        for (const Evaluation& e : got) record(e);
        if (got.size() < fresh.size()) {
          return out_of_budget();
        }
      }

      // Fit in local coordinates u = (x - c) / r on the regular samples: degenerate ones
      // (kDegenerateCost) carry no shape information and are left out, whatever the loss.
      std::vector<surrogate::FitSample> fit;
      for (const auto& [x, s] : samples) {
        if (s.degenerate || !inside(x)) continue;
        surrogate::FitSample fs{std::vector<double>(n), s.cost};
        for (int i = 0; i < n; ++i) fs.u[i] = (x[i] - c[i]) / r[i];
        fit.push_back(std::move(fs));
      }
      surrogate::QuadraticModel model;
      const bool fitted = surrogate::FitQuadratic(
          fit, n, surrogate::FitOptions{options_.loss, options_.loss_scale}, &model);

      // Step to the model's minimum in the trust region, snapped; the ratio of actual to
      // predicted decrease judges the model.
      double rho = -std::numeric_limits<double>::infinity();
      double step_length = 0.0;  // max |u| of the snapped step, in radii.
      double model_step = 1.0;   // max |u| of the model's minimum (1 without a model).
      IterationRecord rec;
      rec.x = c;
      rec.cost = f_c;
      if (fitted) {
        std::vector<double> ulo(n), uhi(n);
        for (int i = 0; i < n; ++i) {
          ulo[i] = (lo[i] - c[i]) / r[i];
          uhi[i] = (hi[i] - c[i]) / r[i];
        }
        const std::vector<double> u_star = surrogate::MinimizeInBox(model, ulo, uhi);
        model_step = 0.0;
        for (double v : u_star) model_step = std::max(model_step, std::abs(v));
        std::vector<double> x(n);
        for (int i = 0; i < n; ++i) x[i] = c[i] + r[i] * u_star[i];
        x = plant.Snap(x);
        std::vector<double> u(n);
        for (int i = 0; i < n; ++i) {
          u[i] = (x[i] - c[i]) / r[i];
          step_length = std::max(step_length, std::abs(u[i]));
        }
        const double predicted = model(std::vector<double>(n, 0.0)) - model(u);
        if (predicted > 1e-12 * (1.0 + std::abs(f_c))) {
          const Evaluation e = plant.Evaluate(x);
          record(e);
          rho = (f_c - e.cost.value) / predicted;
          rec.x = e.x;
          rec.cost = e.cost.value;
        }
      }

      // Radius update: a good step to the boundary doubles it; a failed step (or none: the
      // model's minimum is the incumbent) shrinks it by shrink_factor, and further to twice the
      // model step when that is shorter, since the cost then varies on a smaller scale (with an
      // exact quadratic at its minimum this goes straight to the floor).
      const double ran_at = radius;
      if (rho >= kExpandAbove && step_length >= 0.99) {
        radius = std::min(kMaxRadius, 2.0 * radius);
      } else if (rho < kShrinkBelow) {
        radius =
            std::max(floor_radius, std::min(options_.shrink_factor, 2.0 * model_step) * radius);
      }
      const bool improved = center_cost < f_c - 1e-12 * (1.0 + std::abs(f_c));

      rec.iteration = iteration;
      rec.evaluations = plant.evaluations();
      rec.best_cost = center_cost;
      rec.wall_seconds = seconds();
      records.push_back(rec);
      if (options.callback) {
        const CallbackReturn answer = options.callback(rec);
        if (answer == CallbackReturn::kStopSuccess) {
          return finish(TerminationType::kUserSuccess,
                        "stopped by the callback after iteration " + std::to_string(iteration));
        }
        if (answer == CallbackReturn::kAbort) {
          return finish(TerminationType::kUserFailure,
                        "aborted by the callback after iteration " + std::to_string(iteration));
        }
      }
      if (!improved && ran_at <= floor_radius) {
        return finish(TerminationType::kConvergence,
                      "no progress with the trust region at its floor (one lattice step, or "
                      "min_radius = " +
                          FormatBrief(options_.min_radius) + " on continuous axes)");
      }
    }
  } catch (const BudgetExhausted&) {
    return out_of_budget();
  }
}

}  // namespace stereoloop::controllers

STEREOLOOP_REGISTER_CONTROLLER(stereoloop::controllers::CeresSurrogate, "ceres-surrogate",
                               "response-surface search: robust quadratic fits with Ceres in a "
                               "trust region, snapped to the lattice")
