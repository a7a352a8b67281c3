#include "controllers/nlopt_controller.h"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <iterator>
#include <new>
#include <nlopt.hpp>
#include <set>
#include <stdexcept>
#include <utility>

#include "stereoloop/controller_options.h"
#include "stereoloop/text.h"
#include "stereoloop/error.h"
#include "stereoloop/objective.h"
#include "stereoloop/registry.h"
#include "stereoloop/summary_builder.h"

namespace stereoloop::controllers {
namespace {

// What the controller needs to know about an algorithm beyond its NLopt id.
enum Traits : unsigned {
  kNone = 0,
  kNeedsLocal = 1u << 0,   // Runs a local optimiser (option `local`).
  kPopulation = 1u << 1,   // Takes a population size (option `population`).
  kProbe = 1u << 2,        // Optional in NLopt builds: registered only if it runs.
  kLocalSearch = 1u << 3,  // A local method: uses the initial step (option initial_step).
};

struct Entry {
  const char* name;  // NLopt's name, without the NLOPT_ prefix.
  nlopt_algorithm id;
  unsigned traits;
};

// Every derivative-free algorithm of NLopt 2.7.1. The gradient-based ones (LD_*, GD_*) need a
// derivative the plant does not have.
constexpr Entry kAlgorithms[] = {
    {"LN_BOBYQA", NLOPT_LN_BOBYQA, kLocalSearch},
    {"LN_COBYLA", NLOPT_LN_COBYLA, kLocalSearch},
    {"LN_NELDERMEAD", NLOPT_LN_NELDERMEAD, kLocalSearch},
    {"LN_SBPLX", NLOPT_LN_SBPLX, kLocalSearch},
    {"LN_PRAXIS", NLOPT_LN_PRAXIS, kLocalSearch},
    {"LN_NEWUOA", NLOPT_LN_NEWUOA, kLocalSearch},
    {"LN_NEWUOA_BOUND", NLOPT_LN_NEWUOA_BOUND, kLocalSearch},
    // The augmented-Lagrangian wrappers exist for nonlinear constraints, which a plant has none
    // of (objective constraints are penalties): they run their local optimiser.
    {"LN_AUGLAG", NLOPT_LN_AUGLAG, kLocalSearch | kNeedsLocal},
    {"LN_AUGLAG_EQ", NLOPT_LN_AUGLAG_EQ, kLocalSearch | kNeedsLocal},
    {"AUGLAG", NLOPT_AUGLAG, kLocalSearch | kNeedsLocal},
    {"AUGLAG_EQ", NLOPT_AUGLAG_EQ, kLocalSearch | kNeedsLocal},
    {"GN_DIRECT", NLOPT_GN_DIRECT, kNone},
    {"GN_DIRECT_L", NLOPT_GN_DIRECT_L, kNone},
    {"GN_DIRECT_L_RAND", NLOPT_GN_DIRECT_L_RAND, kNone},
    {"GN_DIRECT_NOSCAL", NLOPT_GN_DIRECT_NOSCAL, kNone},
    {"GN_DIRECT_L_NOSCAL", NLOPT_GN_DIRECT_L_NOSCAL, kNone},
    {"GN_DIRECT_L_RAND_NOSCAL", NLOPT_GN_DIRECT_L_RAND_NOSCAL, kNone},
    // GN_ORIG_DIRECT and GN_ORIG_DIRECT_L (the original DIRECT code) are not registered: in
    // Debian's NLopt 2.7.1 they crash inside direct_direct_ when a run is stopped from the
    // objective (callback or budget), reproducibly (segmentation fault). GN_DIRECT and
    // GN_DIRECT_L are NLopt's own implementations of the same algorithms.
    {"GN_CRS2_LM", NLOPT_GN_CRS2_LM, kPopulation},
    {"GN_ISRES", NLOPT_GN_ISRES, kPopulation},
    {"GN_ESCH", NLOPT_GN_ESCH, kPopulation},
    {"GN_MLSL", NLOPT_GN_MLSL, kPopulation | kNeedsLocal},
    {"GN_MLSL_LDS", NLOPT_GN_MLSL_LDS, kPopulation | kNeedsLocal},
    {"G_MLSL", NLOPT_G_MLSL, kPopulation | kNeedsLocal},
    {"G_MLSL_LDS", NLOPT_G_MLSL_LDS, kPopulation | kNeedsLocal},
    {"GN_AGS", NLOPT_GN_AGS, kProbe},
};
constexpr int kNumAlgorithms = static_cast<int>(std::size(kAlgorithms));

// The local optimisers a `local` option may name.
constexpr const char* kLocalNames[] = {"LN_BOBYQA", "LN_COBYLA", "LN_NELDERMEAD",  "LN_SBPLX",
                                       "LN_PRAXIS", "LN_NEWUOA", "LN_NEWUOA_BOUND"};

// Objective calls per plant evaluation when max_calls = 0.
constexpr int kDefaultCallsPerEvaluation = 20;

int FindEntry(const std::string& name) {
  for (int i = 0; i < kNumAlgorithms; ++i) {
    if (name == kAlgorithms[i].name) return i;
  }
  return -1;
}

double Quadratic(unsigned n, const double* x, double*, void*) {
  double s = 0.0;
  for (unsigned i = 0; i < n; ++i) s += (x[i] - 0.3) * (x[i] - 0.3);
  return s;
}

// Whether the installed NLopt runs `id` (GN_AGS is compiled only into NLopt's C++ build).
bool Runs(nlopt_algorithm id) {
  nlopt_opt o = nlopt_create(id, 1);
  if (o == nullptr) return false;
  const double lo = 0.0, hi = 1.0;
  double x = 0.5, f = 0.0;
  nlopt_set_lower_bounds(o, &lo);
  nlopt_set_upper_bounds(o, &hi);
  nlopt_set_min_objective(o, Quadratic, nullptr);
  nlopt_set_maxeval(o, 3);
  const nlopt_result r = nlopt_optimize(o, &x, &f);
  nlopt_destroy(o);
  return r > 0 || r == NLOPT_ROUNDOFF_LIMITED;
}

// Probed once per process.
bool Available(const Entry& e) {
  static const std::vector<bool> available = [] {
    std::vector<bool> a;
    for (const Entry& entry : kAlgorithms) a.push_back(!(entry.traits & kProbe) || Runs(entry.id));
    return a;
  }();
  return available[static_cast<std::size_t>(&e - kAlgorithms)];
}

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// Why NLopt stopped, for the Summary.
enum class StopReason { kNone, kBudget, kUserSuccess, kUserFailure, kExhaustive, kError };

// Lattices up to this many points are tracked for the exhaustive stop (see RunState).
constexpr double kMaxTrackedLattice = 1e6;

// The number of points of the plant's product lattice (Plant::LatticeValues); 0 when an axis is
// continuous or the lattice is too large to track.
std::size_t LatticeSize(const Plant& plant) {
  double size = 1.0;
  for (int i = 0; i < plant.dimension(); ++i) {
    const double h = plant.LatticeStep(i);
    if (!(h > 0.0) || 2.0 / h > kMaxTrackedLattice) return 0;
    size *= static_cast<double>(plant.LatticeValues(i).size());
    if (size > kMaxTrackedLattice) return 0;
  }
  return static_cast<std::size_t>(size);
}

// What the objective callback shares with Minimize.
struct RunState {
  Plant* plant = nullptr;
  nlopt::opt* opt = nullptr;
  const MinimizeOptions* options = nullptr;
  std::chrono::steady_clock::time_point start;
  std::vector<IterationRecord> iterations;
  StopReason stop = StopReason::kNone;
  std::string budget_message;
  // Global algorithms keep proposing points on a finite lattice after every point has been
  // measured (all memo hits, until max_calls): stop as soon as the lattice is exhausted.
  std::size_t lattice_size = 0;  // 0 = not tracked.
  std::set<std::vector<double>> visited;
  std::exception_ptr error;  // A plant failure, rethrown after NLopt returns.
};

// What the objective returns once the run is stopping: a finite cost (the best so far), since
// HUGE_VAL poisons the quadratic models of NEWUOA and BOBYQA, whose subproblem solvers then spin
// for tens of seconds before NLopt looks at the stop flag again.
double StopValue(const RunState& state) {
  return state.plant->best() ? state.plant->best()->cost.value : Objective::kDegenerateCost;
}

// NLopt's objective: the plant's cost at the snapped point. Never throws (NLopt's C++ wrapper
// would turn any exception into a bare FAILURE): it records why it stopped and forces a stop.
double Objective(unsigned n, const double* x, double* /*grad*/, void* data) {
  auto& state = *static_cast<RunState*>(data);
  if (state.stop != StopReason::kNone) {
    // Some algorithms finish a batch of points before they look at the stop flag: measure
    // nothing more and report nothing more.
    state.opt->force_stop();
    return StopValue(state);
  }
  try {
    const Evaluation e = state.plant->Evaluate(std::vector<double>(x, x + n));
    IterationRecord record;
    record.iteration = static_cast<int>(state.iterations.size());
    record.evaluations = state.plant->evaluations();
    record.cost = e.cost.value;
    record.best_cost = state.plant->best() ? state.plant->best()->cost.value : e.cost.value;
    record.x = e.x;
    record.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - state.start).count();
    state.iterations.push_back(record);
    if (state.options->callback) {
      const CallbackReturn r = state.options->callback(record);
      if (r != CallbackReturn::kContinue) {
        state.stop =
            r == CallbackReturn::kStopSuccess ? StopReason::kUserSuccess : StopReason::kUserFailure;
        state.opt->force_stop();
      }
    }
    if (state.lattice_size > 0 && state.stop == StopReason::kNone) {
      state.visited.insert(e.x);
      if (state.visited.size() >= state.lattice_size) {
        state.stop = StopReason::kExhaustive;
        state.opt->force_stop();
      }
    }
    return e.cost.value;
  } catch (const BudgetExhausted& e) {
    state.stop = StopReason::kBudget;
    state.budget_message = e.what();
  } catch (...) {
    state.stop = StopReason::kError;
    state.error = std::current_exception();
  }
  state.opt->force_stop();
  return StopValue(state);
}

// The termination of a normal return from nlopt::opt::optimize.
std::pair<TerminationType, std::string> FromResult(nlopt::result r, const std::string& prefix,
                                                   int max_calls, int evaluations) {
  const std::string code = nlopt_result_to_string(static_cast<nlopt_result>(r));
  switch (r) {
    case nlopt::SUCCESS:
      return {TerminationType::kConvergence, prefix + code + " (the algorithm's own test)"};
    case nlopt::STOPVAL_REACHED:
      return {TerminationType::kConvergence, prefix + code + " (a cost <= stopval was found)"};
    case nlopt::FTOL_REACHED:
      return {TerminationType::kConvergence,
              prefix + code + " (a step changed the cost by less than ftol_rel/ftol_abs)"};
    case nlopt::XTOL_REACHED:
      return {TerminationType::kConvergence,
              prefix + code + " (a step moved x by less than xtol_rel/xtol_lattice)"};
    case nlopt::MAXEVAL_REACHED:
      return {TerminationType::kNoConvergence,
              prefix + code + ": max_calls = " + std::to_string(max_calls) +
                  " objective calls made (" + std::to_string(evaluations) +
                  " plant evaluations, the rest memo hits); raise max_calls or loosen the "
                  "tolerances"};
    case nlopt::MAXTIME_REACHED:
      return {TerminationType::kNoConvergence, prefix + code};
    default:
      return {TerminationType::kFailure, prefix + code};
  }
}

// Sets NLopt up and runs it from x; the termination and its message. NLopt's own exceptions for
// a bad set-up (invalid_argument, bad_alloc, runtime_error) propagate to the caller.
std::pair<TerminationType, std::string> Run(const Entry& algorithm,
                                            const NloptController::Options& options,
                                            std::uint64_t seed, std::vector<double> x,
                                            const std::vector<double>& steps,
                                            const std::vector<double>& xtol_abs, int max_calls,
                                            RunState& state) {
  const std::string prefix = "NLopt " + std::string(algorithm.name) + ": ";
  Plant& plant = *state.plant;
  const int n = plant.dimension();
  nlopt::opt opt(static_cast<nlopt::algorithm>(algorithm.id), static_cast<unsigned>(n));
  state.opt = &opt;
  auto set_stops = [&](nlopt::opt& o) {
    o.set_xtol_rel(options.xtol_rel);
    o.set_xtol_abs(xtol_abs);
    o.set_ftol_rel(options.ftol_rel);
    o.set_ftol_abs(options.ftol_abs);
    o.set_initial_step(steps);
  };
  opt.set_lower_bounds(0.0);
  opt.set_upper_bounds(1.0);
  opt.set_min_objective(Objective, &state);
  set_stops(opt);
  opt.set_maxeval(max_calls);
  if (options.stopval) opt.set_stopval(*options.stopval);
  if ((algorithm.traits & kPopulation) && options.population > 0) {
    opt.set_population(static_cast<unsigned>(options.population));
  }
  if (algorithm.traits & kNeedsLocal) {
    nlopt::opt local(
        static_cast<nlopt::algorithm>(nlopt_algorithm_from_string(options.local.c_str())),
        static_cast<unsigned>(n));
    set_stops(local);
    opt.set_local_optimizer(local);
  }
  nlopt::srand(static_cast<unsigned long>(seed));

  double f = 0.0;
  nlopt::result result = nlopt::FAILURE;
  try {
    result = opt.optimize(x, f);
  } catch (const nlopt::roundoff_limited&) {
    // NLopt 2.7.1 throws although the point is usable: a termination like any other.
    return {TerminationType::kConvergence,
            prefix +
                "ROUNDOFF_LIMITED (no further progress in floating point); the best point "
                "is kept"};
  } catch (const nlopt::forced_stop&) {
    const std::string after = std::to_string(static_cast<int>(state.iterations.size()) - 1);
    switch (state.stop) {
      case StopReason::kBudget:
        return {TerminationType::kNoConvergence, prefix + "stopped by the plant's budget (" +
                                                     state.budget_message +
                                                     ") before converging; the best point is kept"};
      case StopReason::kUserSuccess:
        return {TerminationType::kUserSuccess,
                prefix + "the callback asked to stop after iteration " + after};
      case StopReason::kUserFailure:
        return {TerminationType::kUserFailure,
                prefix + "the callback aborted the run after iteration " + after};
      case StopReason::kExhaustive:
        return {TerminationType::kConvergence,
                prefix + "every one of the " + std::to_string(state.lattice_size) +
                    " lattice points has been evaluated: the best is the lattice minimum"};
      case StopReason::kError:
        return {TerminationType::kFailure, prefix + "the plant failed"};  // Rethrown by caller.
      case StopReason::kNone:
        break;
    }
    return {TerminationType::kFailure, prefix + "FORCED_STOP for no known reason"};
  }
  return FromResult(result, prefix, max_calls, plant.evaluations());
}

}  // namespace

std::vector<std::string> NloptAlgorithmNames() {
  std::vector<std::string> names;
  for (const Entry& e : kAlgorithms) {
    if (Available(e)) names.push_back(e.name);
  }
  return names;
}

namespace {

// Every option; those an algorithm does not take (by its traits) are left out.
void DeclareNlopt(OptionBinder& b, NloptController::Options& o, unsigned traits) {
  if (traits & kLocalSearch) {
    b.Add("initial_step", &o.initial_step,
          "first step of the local search, normalised units in (0, 1]; raised per axis to one "
          "lattice step")
        .GreaterThan(0)
        .AtMost(1)
        .Note("(normalised units)");
  }
  b.Add("xtol_rel", &o.xtol_rel,
        "stop when a step moves x by less than this fraction of |x|, >= 0, 0 = off")
      .AtLeast(0)
      .Note("(0 = off)");
  b.Add("xtol_lattice", &o.xtol_lattice,
        "stop when a step moves x by less than this many lattice steps on every lattice axis, "
        ">= 0, 0 = off")
      .AtLeast(0)
      .Note("lattice steps (0 = off)");
  b.Add("ftol_rel", &o.ftol_rel,
        "stop when a step changes the cost by less than this fraction, >= 0, 0 = off")
      .AtLeast(0)
      .Note("(0 = off)");
  b.Add("ftol_abs", &o.ftol_abs,
        "stop when a step changes the cost by less than this (cost units), >= 0, 0 = off")
      .AtLeast(0)
      .Note("(0 = off)");
  b.Add("stopval", &o.stopval, "stop at the first cost <= this value; none = off")
      .Word("none", std::nullopt)
      .Word("off", std::nullopt);
  b.Add("max_calls", &o.max_calls,
        "objective calls including memo hits, >= 0; 0 = 20 x the plant's evaluation budget")
      .AtLeast(0)
      .Note("(0 = automatic)");
  if (traits & kPopulation) {
    b.Add("population", &o.population,
          "population / random points per round, >= 0; 0 = NLopt's default")
        .AtLeast(0)
        .Note("(0 = NLopt's default)");
  }
  if (traits & kNeedsLocal) {
    b.AddChoice("local", &o.local,
                std::vector<std::string>(std::begin(kLocalNames), std::end(kLocalNames)),
                "local optimiser: LN_BOBYQA, LN_COBYLA, LN_NELDERMEAD, LN_SBPLX, LN_PRAXIS, "
                "LN_NEWUOA or LN_NEWUOA_BOUND");
  }
}

}  // namespace

bool NloptOptions::IsValid(std::string* error) const {
  // Every option is checked, whichever algorithm takes it.
  NloptOptions copy = *this;
  OptionBinder binder;
  DeclareNlopt(binder, copy, kLocalSearch | kPopulation | kNeedsLocal);
  return binder.Validate(error);
}

NloptController::NloptController(const std::string& algorithm) : entry_(FindEntry(algorithm)) {
  if (entry_ < 0 || !Available(kAlgorithms[entry_])) {
    throw NotFound("unknown NLopt algorithm '" + algorithm +
                   "' (known: " + Join(NloptAlgorithmNames()) + ")");
  }
}

std::string NloptController::name() const {
  return std::string("nlopt:") + kAlgorithms[entry_].name;
}

std::vector<OptionInfo> NloptController::OptionList() const {
  const unsigned traits = kAlgorithms[entry_].traits;
  return DeclaredOptionList<Options>(
      name(), [traits](OptionBinder& b, Options& o) { DeclareNlopt(b, o, traits); });
}

void NloptController::SetOptions(const std::map<std::string, std::string>& options) {
  const unsigned traits = kAlgorithms[entry_].traits;
  options_ = DeclaredOptionsSet(
      name(), [traits](OptionBinder& b, Options& o) { DeclareNlopt(b, o, traits); }, options_, options,
      name() + " option ");
}

bool NloptController::IsValid(const Plant& plant, std::string* error) const {
  std::string why;
  if (!options_.IsValid(&why)) {
    why = name() + " option " + why;
  } else if ((kAlgorithms[entry_].id == NLOPT_LN_NEWUOA ||
              kAlgorithms[entry_].id == NLOPT_LN_NEWUOA_BOUND) &&
             plant.dimension() < 2) {
    why = name() + " needs at least 2 actuators; the plant has 1 (use nlopt:LN_BOBYQA)";
  } else if (kAlgorithms[entry_].id == NLOPT_GN_AGS && plant.dimension() > 10) {
    why = name() + " handles at most 10 actuators; the plant has " +
          std::to_string(plant.dimension());
  }
  if (why.empty()) return true;
  if (error) *error = why;
  return false;
}

Summary NloptController::Minimize(Plant& plant, const MinimizeOptions& options) {
  const Entry& algorithm = kAlgorithms[entry_];
  const std::string me = name();
  const std::string prefix = "NLopt " + std::string(algorithm.name) + ": ";
  RunState state;
  state.plant = &plant;
  state.options = &options;
  state.start = std::chrono::steady_clock::now();
  state.lattice_size = LatticeSize(plant);
  std::string note;  // Appended to the final message (e.g. a raised initial step).
  auto finish = [&](TerminationType type, std::string message) {
    if (!note.empty()) message += "; " + note;
    if (plant.best() == nullptr && type != TerminationType::kFailure &&
        type != TerminationType::kUserFailure) {
      type = TerminationType::kFailure;
      message = "no point was evaluated: " + message;
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - state.start).count();
    return MakeSummary(plant, me, type, std::move(message), std::move(state.iterations), wall);
  };

  std::string why;
  if (!IsValid(plant, &why)) return finish(TerminationType::kFailure, why);
  const int n = plant.dimension();
  std::vector<double> x;
  if (!ResolveStart(plant, options, &x, &why)) return finish(TerminationType::kFailure, why);
  for (double& v : x) v = std::clamp(v, 0.0, 1.0);  // NLopt refuses a start outside the bounds.

  // Steps and tolerances per axis, from the lattice.
  std::vector<double> steps(n), xtol_abs(n);
  std::vector<std::string> raised;
  for (int i = 0; i < n; ++i) {
    const double lattice = plant.LatticeStep(i);
    steps[i] = std::min(1.0, std::max(options_.initial_step, lattice));
    if (options_.initial_step < lattice) raised.push_back(plant.ActuatorName(i));
    xtol_abs[i] = lattice > 0.0 ? options_.xtol_lattice * lattice : 0.0;
  }
  if ((algorithm.traits & kLocalSearch) && !raised.empty()) {
    note = "initial_step " + FormatBrief(options_.initial_step) + " raised to one lattice step on " +
           Join(raised);
  }
  const long long default_calls =
      static_cast<long long>(kDefaultCallsPerEvaluation) * plant.budget().max_evaluations;
  const int max_calls = options_.max_calls > 0
                            ? options_.max_calls
                            : static_cast<int>(std::min<long long>(default_calls, INT_MAX));

  std::pair<TerminationType, std::string> outcome;
  try {
    outcome = Run(algorithm, options_, options.seed, x, steps, xtol_abs, max_calls, state);
  } catch (const std::invalid_argument& e) {
    outcome = {TerminationType::kFailure,
               prefix + "INVALID_ARGS: NLopt rejected the set-up (" + e.what() + ")"};
  } catch (const std::bad_alloc&) {
    outcome = {TerminationType::kFailure, prefix + "OUT_OF_MEMORY"};
  } catch (const std::runtime_error& e) {
    if (static_cast<int>(state.iterations.size()) >= max_calls) {
      // The original DIRECT sizes its arrays by maxeval and fails once they are full: that is
      // the call limit, not a failure of the search.
      outcome = {TerminationType::kNoConvergence,
                 prefix + "FAILURE (" + e.what() +
                     ") after max_calls = " + std::to_string(max_calls) +
                     " objective calls: the call limit is spent; "
                     "the best point is kept"};
    } else {
      outcome = {TerminationType::kFailure, prefix + "FAILURE (" + e.what() + ")"};
    }
  }
  // A plant failure inside the objective: runtime errors propagate, as from any controller.
  if (state.error) std::rethrow_exception(state.error);
  return finish(outcome.first, std::move(outcome.second));
}

namespace {

// One registrar per available table entry: "nlopt:LN_SBPLX", ... Registrar records (rather than
// throws) a duplicate name, so this is safe at static initialisation.
const bool kRegistered = [] {
  for (const Entry& e : kAlgorithms) {
    if (!Available(e)) continue;
    std::string help = std::string("NLopt ") + e.name + ": " + nlopt_algorithm_name(e.id);
    if (e.traits & kNeedsLocal) help += " with a local optimiser (option local, default LN_SBPLX)";
    const std::string name = std::string("nlopt:") + e.name;
    const std::string algorithm = e.name;
    const Registrar<Controller> registrar(name.c_str(), help.c_str(),
                                          [algorithm]() -> std::unique_ptr<Controller> {
                                            return std::make_unique<NloptController>(algorithm);
                                          });
  }
  return true;
}();

}  // namespace
}  // namespace stereoloop::controllers
