// Discrete-time perturbation-based extremum seeking (Ariyur and Krstić 2003, ch. 4), as a state
// machine that takes one cost per sample and returns the next point. The offline controller is a
// loop of Step over Plant::Evaluate; online adaptation calls Step once per frame.
//
// Per sample k, in the normalised box [0, 1]^n:
//   x_i(k)   = xhat_i(k) + a_i sin(w_i k + phi_i)                 dithered point
//   hp(k)    = J(k) - eta(k),  eta = first-order low-pass of J   high-pass (washout) of the cost
//   xi_i(k)  = hp(k) sin(w_i k + phi_i)                           demodulation
//   z_i(k)   = optional first-order low-pass of xi_i
//   xhat_i  -= gain * a_i * sqrt(2) * z_i / rms(hp)   (normalize)  or  gain * z_i (classic)
// The minus sign makes the estimate descend the cost. Normalising by the running RMS of the
// high-passed cost makes the step independent of the cost's scale: far from the optimum the
// estimate moves about `gain` dither amplitudes per sample towards lower cost.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "stereoloop/controller_options.h"

namespace stereoloop::controllers {

// Units: "box" is the normalised actuator range [0, 1]; frequencies are fractions of the Nyquist
// rate (1 = pi rad/sample); a "period" is one period of the slowest dither, ceil(2 / min f)
// samples.
struct EsOptions {
  // Dither amplitude a [box], the same for every actuator. 0 = auto: per actuator
  // max(0.05, 1.5 lattice steps). Explicit: (0, 0.5], and at least one lattice step of every
  // actuator (checked against the plant).
  double dither = 0.0;
  // Smallest amplitude the decay reaches [box], (0, 0.5]. Integer actuators never go below one
  // lattice step, whatever this says.
  double dither_min = 0.01;
  // Amplitude factor per period while the estimate is settled, (0, 1]; 1 = constant dither.
  // With decay < 1 an offline run converges once settled at the smallest amplitude.
  double dither_decay = 0.8;
  // Dither frequency per actuator [Nyquist], each in (0, 1), distinct and non-resonant (no f_i
  // near f_j, 2 f_j or f_j ± f_k, aliasing included); empty = built-in defaults (0.5 for one
  // actuator, {0.5, 0.33} for two, ...).
  std::vector<double> frequencies;
  // Cut-off of the first-order high-pass on the cost [Nyquist], (0, min f).
  double highpass = 0.1;
  // Cut-off of the first-order low-pass on the demodulated signal [Nyquist], [0, 1); 0 = off.
  double lowpass = 0.1;
  // Integrator gain, > 0. With normalize: dimensionless, the estimate's speed far from the
  // optimum in dither amplitudes per sample (stable near the optimum below about 0.5). Without:
  // box per unit of cost per sample (classic ES; depends on the cost's scale).
  double gain = 0.3;
  // Divide the demodulated signal by the running RMS of the high-passed cost.
  bool normalize = true;
  // Largest move of the estimate per sample [dither amplitudes], > 0 (limits the kick of a
  // degenerate cost).
  double max_step = 0.5;
  // Settling test: the mean of the estimate over the last window of `settle_periods` periods
  // differs from its mean over the window before by less than max(tolerance, one lattice step)
  // [box] in every actuator. tolerance in (0, 1).
  double tolerance = 0.01;
  int settle_periods = 4;  // >= 1.
  // Periods spent dithering around x0 before the integrator starts, so the filters hold the cost
  // level and its RMS, >= 0.
  int warmup_periods = 1;
  // Samples (plant calls, memo hits included) per offline run, >= 1; the offline run's final
  // evaluation at the estimate comes on top.
  int max_iterations = 1000;

  // The ranges of DeclareEsOptions, and highpass below every given frequency.
  bool IsValid(std::string* error) const;
};

// Declares every EsOptions field as a controller option on `options` (controller_options.h): the
// one place that names, explains and bounds them.
void DeclareEsOptions(OptionBinder& binder, EsOptions& options);

// Built-in dither frequencies [Nyquist] for n actuators (n >= 1).
std::vector<double> DefaultEsFrequencies(int n);
// Smallest distance [Nyquist] between a frequency and 0, Nyquist, another frequency, twice
// another, or the sum or difference of two others (all folded into [0, 1]). Larger is better;
// cross-talk of a pair closer than this averages out only over about 2 / margin samples.
double ResonanceMargin(const std::vector<double>& frequencies);
// The smallest margin the options accept.
inline constexpr double kMinResonanceMargin = 0.01;

class EsCore {
 public:
  // Starts at x0 (clamped so the dither stays in the box) with one lattice step per actuator
  // [box] (0 = real). Phases phi_i are drawn from `seed`. Returns the first point to evaluate.
  // Options must be valid (EsOptions::IsValid) and x0.size() == lattice_steps.size().
  std::vector<double> Start(const EsOptions& options, std::vector<double> lattice_steps,
                            std::vector<double> x0, std::uint64_t seed);
  // Takes the cost at the last returned point; returns the next point (in [0, 1]^n).
  std::vector<double> Step(double cost);

  bool started() const { return !x_.empty(); }
  long samples() const { return k_; }     // Costs taken so far.
  int period() const { return period_; }  // Samples per period of the slowest dither.
  const std::vector<double>& point() const { return x_; }        // Last returned point.
  const std::vector<double>& estimate() const { return xhat_; }  // xhat.
  const std::vector<double>& amplitude() const { return a_; }    // Current dither [box].
  const std::vector<double>& frequencies() const { return f_; }  // [Nyquist].
  const std::vector<double>& gradient() const { return z_; }     // Last demodulated signal.
  // True when the settling test of EsOptions holds at the current sample.
  bool Settled() const;
  // Every dither is at its smallest amplitude.
  bool AtSmallestDither() const;
  // The offline stopping test: settled, and (with decay) the dither fully shrunk.
  bool Converged() const;
  // Largest difference between the estimate's means over the last two settling windows, in
  // units of each actuator's tolerance (< 1 = settled); infinity before both windows are full.
  double Movement() const;

 private:
  std::vector<double> DitheredPoint() const;
  void ClampEstimate();

  EsOptions options_;
  std::vector<double> lattice_;  // Per actuator [box].
  std::vector<double> f_, phase_, a_, a_min_, xhat_, x_, z_;
  long k_ = 0;
  int period_ = 4;
  int warmup_ = 0;  // Samples.
  double decay_per_sample_ = 1.0;
  double h_hp_ = 0.0, h_lp_ = 0.0, h_pow_ = 0.0;  // EMA coefficients.
  double eta_ = 0.0;                              // Low-passed cost (what the high-pass removes).
  double power_ = 0.0;                            // Running mean of hp^2.
  std::deque<std::vector<double>> history_;       // xhat after each sample, newest last.
};

}  // namespace stereoloop::controllers
