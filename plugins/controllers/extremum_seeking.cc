#include "controllers/extremum_seeking.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "stereoloop/controller_options.h"
#include "stereoloop/text.h"
#include "stereoloop/error.h"
#include "stereoloop/registry.h"
#include "stereoloop/summary_builder.h"

namespace stereoloop::controllers {
namespace {

constexpr const char* kEsName = "es";

std::string Join(const std::vector<double>& values) {
  std::string out;
  for (double v : values) {
    if (!out.empty()) out += ',';
    out += FormatBrief(v);
  }
  return out;
}

// Fails with a FAILURE summary, as Minimize reports a bad configuration.
Summary Failure(const Plant& plant, std::string message, double seconds) {
  return MakeSummary(plant, kEsName, TerminationType::kFailure, std::move(message), {}, seconds);
}

}  // namespace

ExtremumSeeking::Options ExtremumSeeking::PaperPreset() {
  // Every field is set here, so that a change of the defaults does not change the preset.
  Options o;
  // 8 % of the box = 8 uniqueness units: wide enough to step over the small bumps of im(Tq),
  // shrinking (x0.8 per settled period) to 1 unit, the lattice step, to pin the minimum down.
  o.dither = 0.08;
  o.dither_min = 0.01;
  o.dither_decay = 0.8;
  o.frequencies = {0.5};  // Period 4 samples: the fastest clean dither for one actuator.
  o.highpass = 0.1;
  o.lowpass = 0.1;
  o.gain = 0.3;
  o.normalize = true;  // im is in bits with differences of a few hundredths: scale-free steps.
  o.max_step = 0.5;
  o.tolerance = 0.01;  // One uniqueness unit.
  o.settle_periods = 4;
  o.warmup_periods = 1;
  o.max_iterations = 1000;
  return o;
}

namespace {

// The preset, then every EsOptions field (es_core.cc).
void DeclareEs(OptionBinder& b, ExtremumSeeking::Options& o) {
  b.AddPreset("preset", &o,
              {{"default", ExtremumSeeking::Options()}, {"paper", ExtremumSeeking::PaperPreset()}},
              "paper = the paper's SISO settings (docs/controllers.md), applied before the other "
              "keys; default = the defaults below");
  DeclareEsOptions(b, o);
}

}  // namespace

std::vector<OptionInfo> ExtremumSeeking::OptionList() const {
  return DeclaredOptionList<Options>(kEsName, DeclareEs);
}

void ExtremumSeeking::SetOptions(const std::map<std::string, std::string>& options) {
  options_ = DeclaredOptionsSet(kEsName, DeclareEs, options_, options);
}

bool ExtremumSeeking::IsValid(const Plant& plant, std::string* error) const {
  if (!options_.IsValid(error)) return false;
  auto fail = [&](const std::string& why) {
    if (error) *error = "es: " + why;
    return false;
  };
  const int n = plant.dimension();
  if (n < 1) return fail("the plant has no actuator");
  if (!options_.frequencies.empty() && static_cast<int>(options_.frequencies.size()) != n) {
    return fail("frequencies = " + Join(options_.frequencies) + " gives " +
                std::to_string(options_.frequencies.size()) + " frequencies for " +
                std::to_string(n) + " actuators; give one per actuator or auto");
  }
  const std::vector<double> f =
      options_.frequencies.empty() ? DefaultEsFrequencies(n) : options_.frequencies;
  if (ResonanceMargin(f) < kMinResonanceMargin) {
    return fail("no non-resonant default frequencies for " + std::to_string(n) +
                " actuators (margin " + FormatBrief(ResonanceMargin(f)) + "); give frequencies=...");
  }
  const double f_min = *std::min_element(f.begin(), f.end());
  if (options_.highpass >= f_min) {
    return fail("highpass = " + FormatBrief(options_.highpass) +
                " is not below the lowest dither frequency " + FormatBrief(f_min) + "; use highpass < " +
                FormatBrief(f_min));
  }
  for (int i = 0; i < n; ++i) {
    const double step = plant.LatticeStep(i);
    if (options_.dither > 0.0 && options_.dither < step * (1.0 - 1e-9)) {
      return fail("dither = " + FormatBrief(options_.dither) + " of the box is below one lattice step of " +
                  plant.ActuatorName(i) + " (" + FormatBrief(step) + "); use dither >= " + FormatBrief(step));
    }
  }
  return true;
}

std::vector<double> ExtremumSeeking::Start(const Plant& plant, const std::vector<double>& x0) {
  return Start(plant, x0, MinimizeOptions{}.seed);
}

std::vector<double> ExtremumSeeking::Start(const Plant& plant, const std::vector<double>& x0,
                                           std::uint64_t seed) {
  std::string why;
  if (!IsValid(plant, &why)) throw InvalidArgument(why);
  std::vector<double> start = x0.empty() ? plant.DefaultPoint() : x0;
  if (static_cast<int>(start.size()) != plant.dimension()) {
    throw InvalidArgument("es: x0 has " + std::to_string(start.size()) +
                          " coordinates; the plant has " + std::to_string(plant.dimension()) +
                          " actuators");
  }
  for (double v : start) {
    if (!(v >= 0.0 && v <= 1.0)) {
      throw InvalidArgument("es: x0 coordinate " + FormatBrief(v) +
                            " is outside the normalised box [0, 1]");
    }
  }
  std::vector<double> steps(static_cast<std::size_t>(plant.dimension()));
  for (int i = 0; i < plant.dimension(); ++i)
    steps[static_cast<std::size_t>(i)] = plant.LatticeStep(i);
  return core_.Start(options_, std::move(steps), std::move(start), seed);
}

std::vector<double> ExtremumSeeking::Step(double cost) {
  if (!core_.started()) throw InvalidArgument("es: Step called before Start");
  if (!std::isfinite(cost)) {
    throw InvalidArgument("es: cost " + FormatBrief(cost) +
                          " is not finite; pass the objective's cost "
                          "(degenerate observations have a finite degenerate cost)");
  }
  return core_.Step(cost);
}

Summary ExtremumSeeking::Minimize(Plant& plant, const MinimizeOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::vector<double> x;
  try {
    x = Start(plant, options.x0, options.seed);
  } catch (const InvalidArgument& e) {
    return Failure(plant, e.what(), seconds());
  }

  std::vector<IterationRecord> records;
  auto record = [&](const Evaluation& e) {
    IterationRecord r;
    r.iteration = static_cast<int>(records.size());
    r.evaluations = plant.evaluations();
    r.cost = e.cost.value;
    r.best_cost = plant.best() ? plant.best()->cost.value : e.cost.value;
    r.x = e.x;
    r.wall_seconds = seconds();
    records.push_back(r);
  };
  auto budget_message = [&] {
    return plant.evaluations() + 1 >= plant.budget().max_evaluations
               ? "evaluation budget spent (" + std::to_string(plant.budget().max_evaluations) +
                     " evaluations, the last at the estimate) before the estimate settled"
               : "time limit of " + FormatBrief(plant.budget().time_limit_seconds) +
                     " s reached before the estimate settled";
  };

  TerminationType termination = TerminationType::kNoConvergence;
  std::string message;
  bool user_stop = false;
  while (true) {
    if (static_cast<int>(records.size()) >= options_.max_iterations) {
      message = "max_iterations = " + std::to_string(options_.max_iterations) +
                " reached before the estimate settled";
      break;
    }
    // One evaluation is kept for the estimate itself (below).
    if (plant.budget().max_evaluations - plant.evaluations() <= 1) {
      message = budget_message();
      break;
    }
    Evaluation e;
    try {
      e = plant.Evaluate(x);
    } catch (const BudgetExhausted&) {  // The time limit.
      message = budget_message();
      break;
    }
    x = core_.Step(e.cost.value);
    record(e);
    if (options.callback) {
      const CallbackReturn answer = options.callback(records.back());
      if (answer != CallbackReturn::kContinue) {
        const bool abort = answer == CallbackReturn::kAbort;
        termination = abort ? TerminationType::kUserFailure : TerminationType::kUserSuccess;
        message = std::string("callback ") + (abort ? "aborted the run" : "asked to stop") +
                  " after " + std::to_string(records.size()) + " iterations";
        user_stop = true;
        break;
      }
    }
    if (core_.Converged()) {
      termination = TerminationType::kConvergence;
      message = "estimate settled after " + std::to_string(records.size()) +
                " iterations: it moved less than the tolerance between two windows of " +
                std::to_string(options_.settle_periods * core_.period()) + " samples (dither " +
                Join(core_.amplitude()) + ")";
      break;
    }
  }
  // The dithered points are probes up to one amplitude away from the estimate; the estimate is
  // what ES has learnt, so it is evaluated too (a memo hit if it is a probed lattice point).
  if (!user_stop) {
    try {
      record(plant.Evaluate(core_.estimate()));
    } catch (const BudgetExhausted&) {
      // Time limit: the best probe stands.
    }
  }
  return MakeSummary(plant, kEsName, termination, std::move(message), std::move(records), seconds());
}

}  // namespace stereoloop::controllers

STEREOLOOP_REGISTER_CONTROLLER(stereoloop::controllers::ExtremumSeeking, "es",
                               "extremum seeking: sinusoidal dither, high-pass, demodulation, "
                               "integrator; offline and online (Ariyur and Krstic 2003)")
