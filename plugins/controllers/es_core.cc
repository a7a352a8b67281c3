#include "controllers/es_core.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "stereoloop/text.h"

namespace stereoloop::controllers {
namespace {

constexpr double kPi = std::numbers::pi;

// A frequency [Nyquist] folded into [0, 1] as sampling sees it (f and 2 - f alias).
double Fold(double f) {
  f = std::fmod(std::fabs(f), 2.0);
  return f > 1.0 ? 2.0 - f : f;
}

bool Fail(std::string* error, const std::string& why) {
  if (error) *error = "es: " + why;
  return false;
}

}  // namespace

double ResonanceMargin(const std::vector<double>& f) {
  double m = std::numeric_limits<double>::infinity();
  const std::size_t n = f.size();
  for (std::size_t i = 0; i < n; ++i) {
    // A dither near 0 is not removed from the demodulated signal by the high-pass; one at the
    // Nyquist rate samples a sine at its zeros for some phases.
    m = std::min({m, Fold(f[i]), 1.0 - Fold(f[i])});
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      // Cross-talk of two dithers, and the cost's curvature in j (a sin^2 term at 2 f_j).
      m = std::min({m, std::fabs(Fold(f[i]) - Fold(f[j])), std::fabs(Fold(f[i]) - Fold(2 * f[j]))});
      for (std::size_t k = j + 1; k < n; ++k) {
        if (k == i) continue;
        // A mixed second derivative in (j, k) makes terms at f_j ± f_k.
        m = std::min({m, std::fabs(Fold(f[i]) - Fold(f[j] + f[k])),
                      std::fabs(Fold(f[i]) - Fold(f[j] - f[k]))});
      }
    }
  }
  return m;
}

std::vector<double> DefaultEsFrequencies(int n) {
  // Sets of largest ResonanceMargin on a 0.01 grid (with 0.5, period 4 samples, first); beyond
  // four actuators the set grows greedily on the same grid.
  static const std::vector<std::vector<double>> kTables = {
      {0.5}, {0.5, 0.33}, {0.5, 0.37, 0.62}, {0.5, 0.3, 0.7, 0.9}};
  if (n <= 0) return {};
  if (n <= static_cast<int>(kTables.size())) return kTables[static_cast<std::size_t>(n - 1)];
  std::vector<double> f = kTables.back();
  while (static_cast<int>(f.size()) < n) {
    double best_margin = -1.0, best = 0.0;
    for (int c = 20; c <= 90; ++c) {
      const double candidate = c / 100.0;
      if (std::find(f.begin(), f.end(), candidate) != f.end()) continue;
      std::vector<double> trial = f;
      trial.push_back(candidate);
      const double m = ResonanceMargin(trial);
      if (m > best_margin + 1e-12) {
        best_margin = m;
        best = candidate;
      }
    }
    f.push_back(best);
  }
  return f;
}

void DeclareEsOptions(OptionBinder& b, EsOptions& o) {
  b.Add("dither", &o.dither,
        "dither amplitude [fraction of the box], (0, 0.5], >= one lattice step of every actuator; "
        "auto = per actuator max(0.05, 1.5 lattice steps)")
      .GreaterThan(0)
      .AtMost(0.5)
      .Note("of the box, or auto")
      .Word("auto", 0.0);
  b.Add("dither_min", &o.dither_min,
        "smallest amplitude the decay reaches [box], (0, 0.5]; never below one lattice step")
      .GreaterThan(0)
      .AtMost(0.5)
      .Note("of the box");
  b.Add("dither_decay", &o.dither_decay,
        "amplitude factor per period while the estimate is settled, (0, 1]; 1 = constant")
      .GreaterThan(0)
      .AtMost(1)
      .Note("(factor per period, 1 = constant)");
  b.Add("frequencies", &o.frequencies,
        "dither frequency per actuator [fraction of Nyquist], comma-separated, each in (0, 1), "
        "distinct and non-resonant; auto = 0.5 | 0.5,0.33 | 0.5,0.37,0.62 | 0.5,0.3,0.7,0.9 | ...")
      .GreaterThan(0)
      .LessThan(1)
      .Note("(a fraction of the Nyquist rate; a sampled sine at 0 or 1 carries no dither)")
      .Require(
          [](const std::vector<double>& f) { return ResonanceMargin(f) >= kMinResonanceMargin; },
          "must be distinct and non-resonant (margin >= " + FormatBrief(kMinResonanceMargin) +
              "): no f_i may be near f_j, 2 f_j or f_j ± f_k (aliased)")
      .Word("auto", {});
  b.Add("highpass", &o.highpass,
        "cut-off of the first-order high-pass on the cost [fraction of Nyquist], below every "
        "dither frequency")
      .GreaterThan(0)
      .LessThan(1)
      .Note("of the Nyquist rate");
  b.Add("lowpass", &o.lowpass,
        "cut-off of the first-order low-pass after demodulation [fraction of Nyquist], [0, 1); "
        "0 = off")
      .AtLeast(0)
      .LessThan(1)
      .Note("(0 = off)");
  b.Add("gain", &o.gain,
        "integrator gain, > 0; normalized: speed far from the optimum [dither amplitudes per "
        "sample], stable below about 0.5; classic: box per unit of cost per sample")
      .GreaterThan(0);
  b.Add("normalize", &o.normalize,
        "divide the demodulated cost by its running RMS (scale-free step) instead of classic ES");
  b.Add("max_step", &o.max_step, "largest move of the estimate per sample [dither amplitudes]")
      .GreaterThan(0)
      .Note("(dither amplitudes)");
  b.Add("tolerance", &o.tolerance,
        "settled when the window-mean estimate moves less than max(tolerance, one lattice step) "
        "[box] between consecutive windows, (0, 1)")
      .GreaterThan(0)
      .LessThan(1)
      .Note("of the box");
  b.Add("settle_periods", &o.settle_periods,
        "window of the settling test [periods of the slowest dither], >= 1")
      .AtLeast(1);
  b.Add("warmup_periods", &o.warmup_periods,
        "periods dithering around x0 before the integrator starts, >= 0")
      .AtLeast(0);
  b.Add("max_iterations", &o.max_iterations,
        "samples (plant calls, memo hits included) per offline run, >= 1")
      .AtLeast(1);
}

bool EsOptions::IsValid(std::string* error) const {
  EsOptions copy = *this;
  OptionBinder binder("es");
  DeclareEsOptions(binder, copy);
  if (!binder.Validate(error)) return false;
  // Across options: the high-pass must keep the dither in the cost.
  if (!frequencies.empty()) {
    const double f_min = *std::min_element(frequencies.begin(), frequencies.end());
    if (highpass >= f_min) {
      return Fail(error, "highpass = " + FormatBrief(highpass) +
                             " is not below the lowest dither frequency " + FormatBrief(f_min) +
                             "; it would remove the dither from the cost");
    }
  }
  return true;
}

std::vector<double> EsCore::Start(const EsOptions& options, std::vector<double> lattice_steps,
                                  std::vector<double> x0, std::uint64_t seed) {
  const std::size_t n = lattice_steps.size();
  options_ = options;
  lattice_ = std::move(lattice_steps);
  f_ =
      options.frequencies.empty() ? DefaultEsFrequencies(static_cast<int>(n)) : options.frequencies;
  const double f_min = *std::min_element(f_.begin(), f_.end());
  period_ = static_cast<int>(std::ceil(2.0 / f_min - 1e-9));
  warmup_ = options.warmup_periods * period_;

  // Phases from the seed through the raw 64-bit stream (std distributions differ between
  // standard libraries; this does not).
  std::mt19937_64 rng(seed);
  phase_.resize(n);
  for (auto& p : phase_) p = 2.0 * kPi * static_cast<double>(rng() >> 11) * 0x1.0p-53;

  a_.resize(n);
  a_min_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    // Auto: 5 % of the box resolves the slope of a smooth cost; 1.5 lattice steps make the
    // snapped dither reach both neighbours wherever xhat sits inside its lattice cell.
    const double a = options.dither > 0.0 ? options.dither : std::max(0.05, 1.5 * lattice_[i]);
    a_[i] = std::min(a, 0.5);
    a_min_[i] = std::min(a_[i], std::max(options.dither_min, lattice_[i]));
  }
  decay_per_sample_ = std::pow(options.dither_decay, 1.0 / period_);
  h_hp_ = 1.0 - std::exp(-kPi * options.highpass);
  h_lp_ = options.lowpass > 0.0 ? 1.0 - std::exp(-kPi * options.lowpass) : 1.0;
  h_pow_ = 1.0 / period_;

  xhat_ = std::move(x0);
  ClampEstimate();
  z_.assign(n, 0.0);
  k_ = 0;
  eta_ = 0.0;
  power_ = 0.0;
  history_.clear();
  x_ = DitheredPoint();
  return x_;
}

std::vector<double> EsCore::Step(double cost) {
  const std::size_t n = xhat_.size();
  if (k_ == 0) eta_ = cost;  // No start-up transient in the high-pass.
  eta_ += h_hp_ * (cost - eta_);
  const double hp = cost - eta_;
  if (k_ < std::max(warmup_, period_)) {
    power_ += (hp * hp - power_) / static_cast<double>(k_ + 1);  // Plain mean while filling.
  } else {
    power_ += h_pow_ * (hp * hp - power_);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double s = std::sin(kPi * f_[i] * static_cast<double>(k_) + phase_[i]);
    z_[i] += h_lp_ * (hp * s - z_[i]);
  }
  if (k_ >= warmup_) {
    const double rms = std::max(std::sqrt(power_), 1e-9 * (1.0 + std::fabs(eta_)));
    for (std::size_t i = 0; i < n; ++i) {
      // Averaged over a period, hp sin = (a_i / 2) dJ/dx_i; with hp's RMS a_i |dJ/dx_i| / sqrt(2)
      // (one actuator, far from the optimum) the normalised step is gain * a_i * sign(dJ/dx_i).
      double step = options_.normalize ? options_.gain * a_[i] * std::numbers::sqrt2 * z_[i] / rms
                                       : options_.gain * z_[i];
      const double cap = options_.max_step * a_[i];
      step = std::clamp(step, -cap, cap);
      xhat_[i] -= step;  // Descend.
    }
    // The dither shrinks only while the estimate is settled: shrinking it while the estimate
    // travels would slow the travel too (the step scales with the amplitude) and stall it short
    // of the optimum.
    if (decay_per_sample_ < 1.0 && Settled()) {
      for (std::size_t i = 0; i < n; ++i) {
        a_[i] = std::max(a_min_[i], a_[i] * decay_per_sample_);
      }
    }
    ClampEstimate();
  }
  history_.push_back(xhat_);
  const std::size_t keep =
      2 * static_cast<std::size_t>(options_.settle_periods) * static_cast<std::size_t>(period_);
  while (history_.size() > keep) history_.pop_front();
  ++k_;
  x_ = DitheredPoint();
  return x_;
}

double EsCore::Movement() const {
  // Means over whole windows of periods remove the dither's ripple and the slow beats between
  // dithers from xhat, so what is compared is its drift: the latest window against the one before.
  const std::size_t window = static_cast<std::size_t>(options_.settle_periods) * period_;
  if (k_ - warmup_ < static_cast<long>(2 * window) || history_.size() < 2 * window) {
    return std::numeric_limits<double>::infinity();
  }
  const std::size_t size = history_.size();
  double worst = 0.0;
  for (std::size_t i = 0; i < xhat_.size(); ++i) {
    double now = 0.0, before = 0.0;
    for (std::size_t j = 0; j < window; ++j) {
      now += history_[size - 1 - j][i];
      before += history_[size - 1 - window - j][i];
    }
    const double tol = std::max(options_.tolerance, lattice_[i]);
    worst = std::max(worst, std::fabs(now - before) / static_cast<double>(window) / tol);
  }
  return worst;
}

bool EsCore::Settled() const { return Movement() < 1.0; }

bool EsCore::AtSmallestDither() const {
  for (std::size_t i = 0; i < a_.size(); ++i) {
    if (a_[i] > a_min_[i] * (1.0 + 1e-9)) return false;
  }
  return true;
}

bool EsCore::Converged() const {
  return Settled() && (options_.dither_decay >= 1.0 || AtSmallestDither());
}

std::vector<double> EsCore::DitheredPoint() const {
  std::vector<double> x(xhat_.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double s = std::sin(kPi * f_[i] * static_cast<double>(k_) + phase_[i]);
    x[i] = std::clamp(xhat_[i] + a_[i] * s, 0.0, 1.0);
  }
  return x;
}

void EsCore::ClampEstimate() {
  // Keep xhat at least one amplitude inside the box so the dither is never cut off by the
  // boundary (a clipped sine biases the gradient estimate); the dithered points still reach it.
  for (std::size_t i = 0; i < xhat_.size(); ++i) {
    const double margin = std::min(a_[i], 0.5);
    xhat_[i] = std::clamp(xhat_[i], margin, 1.0 - margin);
  }
}

}  // namespace stereoloop::controllers
