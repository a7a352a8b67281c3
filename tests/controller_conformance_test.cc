// The controller conformance suite: every registered controller, on analytic plants with known
// minima, must reach the minimum within a stated tolerance and budget, deterministically for a
// seed, and fill the Summary the same way. A controller is tested here the moment it registers.
//
// Plants (FunctionPlant, values in the axes' own units):
//   bowl         2-D continuous, rotated anisotropic quadratic, minimum 0 at (1.3, -0.7);
//                tolerance 5e-3, about half a percent of the box from the minimiser (finer than
//                the lattice of any matcher parameter).
//   valley       2-D continuous, bounded Rosenbrock (1 - a)^2 + 10 (b - a^2)^2, minimum 0 at
//                (1, 1) at the end of a curved valley; generous tolerance 1e-2 (|a - 1| <= 0.1
//                on the valley floor).
//   plateau-1d   1-D integer lattice, floor((x - 37)^2 / 16): flat steps, a 7-point flat bottom;
//                the exact minimum (tolerance 0).
//   plateau-2d   2-D lattice (integers x even numbers), floor-stepped anisotropic bowl; exact.
//   noisy        2-D lattice (integers x odd numbers, like blockSize), smooth bowl plus
//                deterministic pseudo-noise of amplitude 0.05 hashed from the point, so the memo
//                stays consistent; tolerance 0.1 above the lattice minimum (found by enumeration).
//
// Budgets are per plant (Cases(): 200, 300 for the valley, 100 for the 1-D lattice) and every
// controller runs its default options, except where SettingFor() says otherwise and why: the
// sweep (exhaustive by design) and NLopt's stochastic population methods (CRS2, ISRES, ESCH).
// A controller whose IsValid rejects a plant (e.g. an algorithm that needs n >= 2) must return a
// FAILURE summary there and is not asked to reach that minimum.
#include <cctype>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>

#include "stereoloop/controller.h"
#include "stereoloop/error.h"
#include "stereoloop/plant.h"
#include "stereoloop/registry.h"

namespace stereoloop {
namespace {

using Axis = FunctionPlant::Axis;

// ---- the plants ------------------------------------------------------------------------------

struct PlantCase {
  std::string name;
  std::vector<Axis> axes;
  FunctionPlant::CostFunction cost;
  // Known minimum of the cost; NaN = enumerate the lattice (every axis has a step).
  double minimum = std::numeric_limits<double>::quiet_NaN();
  double tolerance = 0.0;  // Allowed best_cost - minimum (cost units).
  int budget = 200;        // Evaluations (PlantBudget's default).
};

// Pseudo-noise in [0, 1) from the lattice point (SplitMix64 of the rounded values).
double HashNoise(double a, double b) {
  std::uint64_t z = static_cast<std::uint64_t>(std::llround(a) * 1000003 + std::llround(b));
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

const std::vector<PlantCase>& Cases() {
  static const std::vector<PlantCase> cases = {
      {"bowl",
       {{"a", -5, 5, 0.0, -3.0}, {"b", -5, 5, 0.0, 3.5}},
       [](const std::vector<double>& v) {
         const double a = v[0] - 1.3, b = v[1] + 0.7;
         return a * a + 2.0 * b * b + 0.5 * a * b;
       },
       0.0, 5e-3, 200},
      {"valley",
       {{"a", -2, 2, 0.0, -1.2}, {"b", -1, 3, 0.0, 1.0}},
       [](const std::vector<double>& v) {
         return std::pow(1.0 - v[0], 2) + 10.0 * std::pow(v[1] - v[0] * v[0], 2);
       },
       0.0, 1e-2, 300},
      {"plateau-1d",
       {{"x", 0, 60, 1.0, 5.0}},
       [](const std::vector<double>& v) { return std::floor(std::pow(v[0] - 37.0, 2) / 16.0); },
       std::numeric_limits<double>::quiet_NaN(), 0.0, 100},
      {"plateau-2d",
       {{"a", 0, 40, 1.0, 2.0}, {"b", 0, 30, 2.0, 28.0}},
       [](const std::vector<double>& v) {
         return std::floor((std::pow(v[0] - 13.0, 2) + 0.5 * std::pow(v[1] - 18.0, 2)) / 8.0);
       },
       std::numeric_limits<double>::quiet_NaN(), 0.0, 200},
      {"noisy",
       {{"a", 0, 60, 1.0, 5.0}, {"b", 5, 51, 2.0, 45.0}},
       [](const std::vector<double>& v) {
         return std::pow((v[0] - 22.0) / 10.0, 2) + std::pow((v[1] - 31.0) / 8.0, 2) +
                0.05 * HashNoise(v[0], v[1]);
       },
       std::numeric_limits<double>::quiet_NaN(), 0.1, 200},
  };
  return cases;
}

const PlantCase& CaseNamed(const std::string& name) {
  for (const PlantCase& c : Cases()) {
    if (c.name == name) return c;
  }
  throw NotFound("no plant case '" + name + "'");
}

std::vector<std::string> CaseNames() {
  std::vector<std::string> names;
  for (const PlantCase& c : Cases()) names.push_back(c.name);
  return names;
}

std::unique_ptr<FunctionPlant> MakePlant(const PlantCase& c, int budget) {
  return std::make_unique<FunctionPlant>(c.axes, c.cost, PlantBudget{budget, 0.0, 0});
}

// The minimum of a lattice case by enumeration (every point of the product lattice).
double Minimum(const PlantCase& c) {
  if (!std::isnan(c.minimum)) return c.minimum;
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> v(c.axes.size());
  std::function<void(std::size_t)> visit = [&](std::size_t i) {
    if (i == c.axes.size()) {
      best = std::min(best, c.cost(v));
      return;
    }
    const Axis& a = c.axes[i];
    const int count = static_cast<int>(std::floor((a.hi - a.lo) / a.step + 1e-9));
    for (int k = 0; k <= count; ++k) {
      v[i] = a.lo + k * a.step;
      visit(i + 1);
    }
  };
  visit(0);
  return best;
}

// ---- per-controller settings -----------------------------------------------------------------

struct Setting {
  int budget = 0;  // 0 = the plant case's.
  std::map<std::string, std::string> options;
};

// Budgets and options where a controller's nature needs them; everything else runs its default
// options on the case's budget.
Setting SettingFor(const std::string& controller, const PlantCase& c) {
  Setting s;
  const bool continuous = !std::isnan(c.minimum);  // Lattice cases are enumerated.
  if (controller == "sweep") {
    // Exhaustive by design: lattice plants get a budget of the whole lattice; continuous axes
    // need a grid fine enough for the tolerance (201 points, 0.02-0.05 apart) searched coarse to
    // fine, since the plain 201^2 grid would cost 40401 evaluations.
    if (continuous) {
      s.options = {{"points", "201"}, {"refine", "6"}};
      s.budget = 1000;
    } else {
      double grid = 1.0;
      for (const Axis& a : c.axes) grid *= std::floor((a.hi - a.lo) / a.step + 1e-9) + 1.0;
      s.budget = static_cast<int>(grid);
    }
  } else if (controller == "nlopt:GN_CRS2_LM" || controller == "nlopt:GN_ISRES" ||
             controller == "nlopt:GN_ESCH") {
    // Stochastic population methods sample the whole box and close in on a minimum slowly:
    // reaching the bowl's 5e-3 takes them thousands of evaluations. The other global NLopt
    // algorithms (DIRECT, MLSL, AGS) reach every tolerance on the plain budget.
    s.budget = 25 * c.budget;
  } else if (controller == "es" && c.name == "valley") {
    // Extremum seeking follows a dither-estimated gradient: along the curved narrow valley the
    // estimate zig-zags and needs about 370 evaluations to settle within the tolerance
    // (measured), more than the case's 300.
    s.budget = 2 * c.budget;
  } else if (controller == "frame-search" && c.name == "valley") {
    // Offline, frame-search is a compass search over its structural axes (here both): along the
    // curved valley it moves a step at a time and needs about 380 evaluations to settle
    // within the tolerance (measured), more than the case's 300.
    s.budget = 2 * c.budget;
  }
  return s;
}

// ---- helpers ---------------------------------------------------------------------------------

std::vector<std::string> ControllerNames() { return ControllerRegistry::Instance().Names(); }

std::string ControllerTestName(const std::string& s) {
  std::string out;
  for (char ch : s) out += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  return out;
}

std::unique_ptr<Controller> MakeController(const std::string& name, const Setting& setting) {
  std::unique_ptr<Controller> c = ControllerRegistry::Instance().Create(name);
  if (!setting.options.empty()) c->SetOptions(setting.options);
  return c;
}

// The Summary fields every controller fills the same way.
void ExpectSummaryFilled(const std::string& name, const Plant& plant, const Summary& s) {
  EXPECT_EQ(s.controller, name);
  if (s.termination == TerminationType::kFailure) {
    EXPECT_FALSE(s.message.empty());
  }
  EXPECT_GT(s.evaluations, 0);
  EXPECT_EQ(s.evaluations, plant.evaluations());
  EXPECT_EQ(s.calls, plant.calls());
  EXPECT_GE(s.calls, s.evaluations);
  EXPECT_GE(s.wall_seconds, 0.0);
  ASSERT_NE(plant.best(), nullptr);
  EXPECT_EQ(s.best_cost, plant.best()->cost.value);
  EXPECT_EQ(s.best_x, plant.best()->x);
  EXPECT_EQ(s.best_parameters, plant.ActuatorValues(plant.best()->x));
  EXPECT_EQ(s.best_metrics.size(), plant.best()->metrics.size());
  EXPECT_TRUE(s.best_metrics.count("cost"));
  EXPECT_FALSE(s.iterations.empty()) << "per-iteration records are part of the Summary";
  int last = 0;
  for (const IterationRecord& r : s.iterations) {
    EXPECT_GE(r.evaluations, last) << "iteration " << r.iteration;
    EXPECT_LE(r.evaluations, s.evaluations);
    EXPECT_GE(r.best_cost, s.best_cost);
    last = r.evaluations;
  }
}

// ---- reaching the minimum --------------------------------------------------------------------

class ControllerReachesMinimum
    : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(ControllerReachesMinimum, WithinToleranceAndBudget) {
  const auto& [name, case_name] = GetParam();
  const PlantCase& c = CaseNamed(case_name);
  const Setting setting = SettingFor(name, c);
  const int budget = setting.budget > 0 ? setting.budget : c.budget;
  std::unique_ptr<FunctionPlant> plant = MakePlant(c, budget);
  std::unique_ptr<Controller> controller = MakeController(name, setting);
  MinimizeOptions options;
  options.seed = 1;
  std::string why;
  if (!controller->IsValid(*plant, &why)) {
    // The controller cannot run this plant and says so: then Minimize must fail cleanly.
    const Summary s = controller->Minimize(*plant, options);
    EXPECT_EQ(s.termination, TerminationType::kFailure) << why;
    EXPECT_FALSE(s.message.empty());
    EXPECT_EQ(plant->evaluations(), 0);
    return;
  }
  const Summary s = controller->Minimize(*plant, options);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.BriefReport();
  ExpectSummaryFilled(name, *plant, s);
  EXPECT_LE(s.evaluations, budget);
  const double minimum = Minimum(c);
  EXPECT_LE(s.best_cost - minimum, c.tolerance)
      << name << " on " << case_name << ": minimum " << minimum << ", budget " << budget << "\n"
      << s.FullReport();
}

INSTANTIATE_TEST_SUITE_P(
    Every, ControllerReachesMinimum,
    ::testing::Combine(::testing::ValuesIn(ControllerNames()), ::testing::ValuesIn(CaseNames())),
    [](const ::testing::TestParamInfo<ControllerReachesMinimum::ParamType>& info) {
      return ControllerTestName(std::get<0>(info.param)) + "_" + ControllerTestName(std::get<1>(info.param));
    });

// ---- the rest of the contract ----------------------------------------------------------------

class ControllerContract : public ::testing::TestWithParam<std::string> {};

TEST_P(ControllerContract, IsDeterministicForASeed) {
  const std::string& name = GetParam();
  for (const std::string case_name : {"noisy", "bowl"}) {
    SCOPED_TRACE(case_name);
    const PlantCase& c = CaseNamed(case_name);
    const Setting setting = SettingFor(name, c);
    const int budget = setting.budget > 0 ? setting.budget : c.budget;
    std::unique_ptr<FunctionPlant> p1 = MakePlant(c, budget), p2 = MakePlant(c, budget);
    MinimizeOptions options;
    options.seed = 3;
    const Summary a = MakeController(name, setting)->Minimize(*p1, options);
    const Summary b = MakeController(name, setting)->Minimize(*p2, options);
    EXPECT_EQ(a.termination, b.termination);
    EXPECT_EQ(a.best_x, b.best_x);
    EXPECT_EQ(a.best_cost, b.best_cost);
    EXPECT_EQ(a.evaluations, b.evaluations);
    EXPECT_EQ(a.iterations.size(), b.iterations.size());
    ASSERT_EQ(p1->trace().size(), p2->trace().size());
    for (std::size_t i = 0; i < p1->trace().size(); ++i) {
      ASSERT_EQ(p1->trace()[i].x, p2->trace()[i].x) << "evaluation " << i;
    }
  }
}

TEST_P(ControllerContract, BudgetExhaustionKeepsTheBest) {
  const std::string& name = GetParam();
  std::unique_ptr<FunctionPlant> plant = MakePlant(CaseNamed("bowl"), 5);
  const Summary s = MakeController(name, {})->Minimize(*plant, MinimizeOptions{});
  if (s.termination == TerminationType::kFailure) {
    // A controller may refuse up front a budget it knows to be too small (sweep without
    // allow_partial), but then it says so and measures nothing.
    EXPECT_EQ(plant->evaluations(), 0) << s.BriefReport();
    EXPECT_THAT(s.message, ::testing::HasSubstr("budget")) << s.BriefReport();
    return;
  }
  EXPECT_EQ(s.termination, TerminationType::kNoConvergence) << s.BriefReport();
  EXPECT_FALSE(s.message.empty());
  EXPECT_EQ(s.evaluations, 5);
  ExpectSummaryFilled(name, *plant, s);
}

TEST_P(ControllerContract, CallbackStopsAndAborts) {
  const std::string& name = GetParam();
  const PlantCase& c = CaseNamed("plateau-2d");
  const Setting setting = SettingFor(name, c);
  const int budget = setting.budget > 0 ? setting.budget : c.budget;

  std::unique_ptr<FunctionPlant> plant = MakePlant(c, budget);
  int calls = 0;
  MinimizeOptions stop;
  stop.callback = [&](const IterationRecord& r) {
    ++calls;
    EXPECT_GE(r.evaluations, 1);
    return CallbackReturn::kStopSuccess;
  };
  const Summary s = MakeController(name, setting)->Minimize(*plant, stop);
  EXPECT_EQ(s.termination, TerminationType::kUserSuccess) << s.BriefReport();
  EXPECT_EQ(calls, 1);
  ExpectSummaryFilled(name, *plant, s);

  std::unique_ptr<FunctionPlant> other = MakePlant(c, budget);
  MinimizeOptions abort;
  abort.callback = [](const IterationRecord&) { return CallbackReturn::kAbort; };
  const Summary a = MakeController(name, setting)->Minimize(*other, abort);
  EXPECT_EQ(a.termination, TerminationType::kUserFailure) << a.BriefReport();
  EXPECT_FALSE(a.message.empty());
}

// A stop request (the plant's stop flag, which the CLI sets on SIGINT / SIGTERM) ends Minimize
// with Cancelled, however the controller drives the plant (one point at a time, batches, a
// library's own loop): a controller must neither swallow it nor turn it into a summary, which
// would make a stopped run look finished.
TEST_P(ControllerContract, StopRequestEndsMinimizeWithCancelled) {
  const std::string& name = GetParam();
  const PlantCase& c = CaseNamed("plateau-2d");
  const Setting setting = SettingFor(name, c);
  const int budget = setting.budget > 0 ? setting.budget : c.budget;
  // The request comes during the third measurement, as a signal would: in a batch, the points
  // already running finish and the others are not measured.
  std::atomic<bool> stop{false};
  std::atomic<int> measured{0};
  auto plant = std::make_unique<FunctionPlant>(
      c.axes,
      [&](const std::vector<double>& v) {
        if (++measured == 3) stop = true;
        return c.cost(v);
      },
      PlantBudget{budget, 0.0, 0});
  plant->set_stop_flag(&stop);
  EXPECT_THROW(MakeController(name, setting)->Minimize(*plant, MinimizeOptions{}), Cancelled);
  EXPECT_GE(measured, 3);
  EXPECT_LT(measured, budget);
}

TEST_P(ControllerContract, BadStartIsAFailureSummary) {
  const std::string& name = GetParam();
  std::unique_ptr<FunctionPlant> plant = MakePlant(CaseNamed("bowl"), 50);
  MinimizeOptions options;
  options.x0 = {0.5, 0.5, 0.5};  // The plant has two actuators.
  Summary s;
  ASSERT_NO_THROW(s = MakeController(name, {})->Minimize(*plant, options));
  EXPECT_EQ(s.termination, TerminationType::kFailure);
  EXPECT_FALSE(s.message.empty());
  EXPECT_EQ(s.controller, name);
  EXPECT_EQ(plant->evaluations(), 0);
}

TEST_P(ControllerContract, OptionsAreListedAndUnknownOnesRejected) {
  const std::string& name = GetParam();
  std::unique_ptr<Controller> c = ControllerRegistry::Instance().Create(name);
  for (const OptionInfo& o : c->OptionList()) {
    SCOPED_TRACE(o.name);
    EXPECT_FALSE(o.name.empty());
    EXPECT_FALSE(o.help.empty());
    // Every listed default is accepted back as a value.
    if (!o.default_value.empty()) {
      EXPECT_NO_THROW(c->SetOptions({{o.name, o.default_value}}));
    }
  }
  EXPECT_THROW(c->SetOptions({{"no_such_option", "1"}}), InvalidArgument);
  std::string why;
  // The defaults are valid on a plain 2-D plant with a generous budget.
  std::unique_ptr<FunctionPlant> plant = MakePlant(CaseNamed("bowl"), 1000);
  EXPECT_TRUE(ControllerRegistry::Instance().Create(name)->IsValid(*plant, &why)) << why;
}

TEST_P(ControllerContract, OnlineModeSmoke) {
  const std::string& name = GetParam();
  std::unique_ptr<Controller> c = ControllerRegistry::Instance().Create(name);
  std::unique_ptr<FunctionPlant> plant = MakePlant(CaseNamed("bowl"), 1000);
  if (!c->SupportsOnline()) {
    EXPECT_THROW(c->Start(*plant, plant->DefaultPoint()), InvalidArgument);
    return;
  }
  // One evaluation per frame; the points stay in the box, move, and repeat for the same inputs.
  auto run = [&](Controller& controller, FunctionPlant& p) {
    std::vector<std::vector<double>> points = {controller.Start(p, p.DefaultPoint())};
    for (int frame = 0; frame < 80; ++frame) {
      const double cost = p.Evaluate(points.back()).cost.value;
      points.push_back(controller.Step(cost));
    }
    return points;
  };
  const std::vector<std::vector<double>> points = run(*c, *plant);
  bool moved = false;
  for (const auto& x : points) {
    ASSERT_EQ(x.size(), 2u);
    for (double v : x) {
      EXPECT_TRUE(std::isfinite(v));
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, 1.0);
    }
    moved = moved || x != points.front();
  }
  EXPECT_TRUE(moved);
  std::unique_ptr<FunctionPlant> again = MakePlant(CaseNamed("bowl"), 1000);
  EXPECT_EQ(run(*ControllerRegistry::Instance().Create(name), *again), points);
}

TEST_P(ControllerContract, SearchOnEachFrameSmoke) {
  const std::string& name = GetParam();
  std::unique_ptr<Controller> c = ControllerRegistry::Instance().Create(name);
  std::unique_ptr<FunctionPlant> plant = MakePlant(CaseNamed("plateau-2d"), 100000);
  if (!c->SearchesEachFrame()) {
    EXPECT_THROW(c->StartFrames(*plant), InvalidArgument);
    return;
  }
  // Many evaluations per frame, within the controller's bound; the points stay in the box, move,
  // and repeat for the same inputs.
  auto run = [&](Controller& controller, FunctionPlant& p) {
    controller.StartFrames(p);
    std::vector<std::vector<double>> points = {p.DefaultPoint()};
    for (int frame = 0; frame < 30; ++frame) {
      p.BeginFrame(frame);
      const int before = p.evaluations();
      const std::optional<Evaluation> e = controller.AdaptFrame(p, points.back());
      points.push_back(e ? e->x : points.back());
      EXPECT_LE(p.evaluations() - before, controller.FrameEvaluations(p)) << "frame " << frame;
    }
    return points;
  };
  const std::vector<std::vector<double>> points = run(*c, *plant);
  bool moved = false;
  for (const auto& x : points) {
    ASSERT_EQ(x.size(), 2u);
    for (double v : x) {
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, 1.0);
    }
    moved = moved || x != points.front();
  }
  EXPECT_TRUE(moved);
  std::unique_ptr<FunctionPlant> again = MakePlant(CaseNamed("plateau-2d"), 100000);
  EXPECT_EQ(run(*ControllerRegistry::Instance().Create(name), *again), points);
}

INSTANTIATE_TEST_SUITE_P(Every, ControllerContract, ::testing::ValuesIn(ControllerNames()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return ControllerTestName(info.param);
                         });

TEST(ControllerConformanceTest, EveryBuiltInControllerIsRegistered) {
  const std::vector<std::string> names = ControllerNames();
  for (const char* expected : {"es", "sweep", "ceres-surrogate", "nlopt:LN_SBPLX",
                               "nlopt:LN_BOBYQA", "nlopt:GN_DIRECT_L"}) {
    EXPECT_THAT(names, ::testing::Contains(expected));
  }
}

TEST(ControllerConformanceTest, LatticeMinimaAreWhereTheCasesSayTheyAre) {
  // The enumeration the suite relies on, checked against minima known by hand.
  EXPECT_EQ(Minimum(CaseNamed("plateau-1d")), 0.0);
  EXPECT_EQ(Minimum(CaseNamed("plateau-2d")), 0.0);
  const double noisy = Minimum(CaseNamed("noisy"));
  EXPECT_GE(noisy, 0.0);
  EXPECT_LE(noisy, CaseNamed("noisy").cost({22.0, 31.0}));
}

}  // namespace
}  // namespace stereoloop
