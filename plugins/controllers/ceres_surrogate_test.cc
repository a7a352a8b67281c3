#include "controllers/ceres_surrogate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>

#include "stereoloop/error.h"
#include "stereoloop/matcher.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/objective.h"
#include "stereoloop/plant.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace stereoloop::controllers {
namespace {

using surrogate::FitOptions;
using surrogate::FitSample;
using surrogate::QuadraticModel;
using ::testing::HasSubstr;

// m(u) = 1.5 - 0.4 u0 + 0.7 u1 + 1/2 (2 u0^2 + 1.2 u0 u1 + 1.2 u1 u0 + 3 u1^2)
double Truth(const std::vector<double>& u) {
  return 1.5 - 0.4 * u[0] + 0.7 * u[1] +
         0.5 * (2.0 * u[0] * u[0] + 2.4 * u[0] * u[1] + 3.0 * u[1] * u[1]);
}

std::vector<FitSample> Samples(int count) {
  std::vector<FitSample> s;
  for (int k = 0; k < count; ++k) {
    // A deterministic scatter in [-1, 1]^2 (golden-ratio sequence).
    const std::vector<double> u = {2.0 * std::fmod(0.5 + 0.618034 * k, 1.0) - 1.0,
                                   2.0 * std::fmod(0.25 + 0.754878 * k, 1.0) - 1.0};
    s.push_back({u, Truth(u)});
  }
  return s;
}

double CoefficientError(const QuadraticModel& m) {
  return std::abs(m.c - 1.5) + std::abs(m.g[0] + 0.4) + std::abs(m.g[1] - 0.7) +
         std::abs(m.h[0][0] - 2.0) + std::abs(m.h[0][1] - 1.2) + std::abs(m.h[1][1] - 3.0);
}

TEST(SurrogateFitTest, RecoversAQuadraticExactly) {
  QuadraticModel m;
  ASSERT_TRUE(surrogate::FitQuadratic(Samples(8), 2, FitOptions{}, &m));
  EXPECT_EQ(m.kind, QuadraticModel::Kind::kFull);
  EXPECT_LT(CoefficientError(m), 1e-6);
  EXPECT_NEAR(m.h[1][0], m.h[0][1], 1e-12);
}

TEST(SurrogateFitTest, FallsBackToSimplerModelsWhenTheSamplesAreFew) {
  QuadraticModel m;
  // 5 points determine the diagonal model (1 + 2n = 5 coefficients) but not the cross term.
  ASSERT_TRUE(surrogate::FitQuadratic(Samples(5), 2, FitOptions{}, &m));
  EXPECT_EQ(m.kind, QuadraticModel::Kind::kDiagonal);
  EXPECT_EQ(m.h[0][1], 0.0);
  ASSERT_TRUE(surrogate::FitQuadratic(Samples(3), 2, FitOptions{}, &m));
  EXPECT_EQ(m.kind, QuadraticModel::Kind::kLinear);
  EXPECT_FALSE(surrogate::FitQuadratic(Samples(2), 2, FitOptions{}, &m));
  // Collinear points do not determine a 2-D linear model however many there are.
  std::vector<FitSample> line;
  for (int k = 0; k < 6; ++k) line.push_back({{0.2 * k - 0.5, 0.2 * k - 0.5}, 1.0 * k});
  EXPECT_FALSE(surrogate::FitQuadratic(line, 2, FitOptions{}, &m));
}

TEST(SurrogateFitTest, RobustLossDiscountsAnOutlier) {
  std::vector<FitSample> s = Samples(14);
  s[5].cost += 20.0;  // One wild measurement.
  QuadraticModel plain, robust;
  ASSERT_TRUE(surrogate::FitQuadratic(s, 2, FitOptions{SurrogateLoss::kNone, 2.0}, &plain));
  ASSERT_TRUE(surrogate::FitQuadratic(s, 2, FitOptions{SurrogateLoss::kHuber, 2.0}, &robust));
  QuadraticModel cauchy;
  ASSERT_TRUE(surrogate::FitQuadratic(s, 2, FitOptions{SurrogateLoss::kCauchy, 2.0}, &cauchy));
  EXPECT_GT(CoefficientError(plain), 1.0);
  // Huber caps the outlier's influence; Cauchy's falls off, so it ignores it almost entirely.
  EXPECT_LT(CoefficientError(robust), 0.5 * CoefficientError(plain));
  EXPECT_LT(CoefficientError(cauchy), 0.05);
}

// The lowest model value on a dense grid over the box (a brute-force reference).
double GridMinimum(const QuadraticModel& m, const std::vector<double>& lo,
                   const std::vector<double>& hi) {
  double best = std::numeric_limits<double>::infinity();
  const int k = 400;
  for (int a = 0; a <= k; ++a) {
    for (int b = 0; b <= k; ++b) {
      best = std::min(best, m({lo[0] + (hi[0] - lo[0]) * a / k, lo[1] + (hi[1] - lo[1]) * b / k}));
    }
  }
  return best;
}

QuadraticModel Model(double c, std::vector<double> g, std::vector<std::vector<double>> h) {
  QuadraticModel m;
  m.c = c;
  m.g = std::move(g);
  m.h = std::move(h);
  m.kind = QuadraticModel::Kind::kFull;
  return m;
}

TEST(SurrogateBoxTest, FindsTheGlobalMinimumOfTheModelInTheBox) {
  const std::vector<double> lo = {-1.0, -0.5}, hi = {1.0, 1.0};
  // Convex, minimum inside: the Newton point.
  const QuadraticModel inside = Model(0.0, {-0.4, 0.3}, {{2.0, 0.0}, {0.0, 4.0}});
  const std::vector<double> u = surrogate::MinimizeInBox(inside, lo, hi);
  EXPECT_NEAR(u[0], 0.2, 1e-12);
  EXPECT_NEAR(u[1], -0.075, 1e-12);
  // Convex, minimum outside; a saddle; a concave bowl; a linear model.
  for (const QuadraticModel& m : {Model(0.0, {-5.0, 1.0}, {{2.0, 0.5}, {0.5, 1.0}}),
                                  Model(0.0, {0.1, -0.2}, {{2.0, 0.0}, {0.0, -3.0}}),
                                  Model(1.0, {0.3, 0.1}, {{-1.0, 0.2}, {0.2, -2.0}}),
                                  Model(0.0, {1.0, -2.0}, {{0.0, 0.0}, {0.0, 0.0}})}) {
    const std::vector<double> x = surrogate::MinimizeInBox(m, lo, hi);
    EXPECT_GE(x[0], lo[0]);
    EXPECT_LE(x[0], hi[0]);
    EXPECT_GE(x[1], lo[1]);
    EXPECT_LE(x[1], hi[1]);
    EXPECT_LE(m(x), GridMinimum(m, lo, hi) + 1e-9);
  }
  // A flat model keeps the centre.
  const std::vector<double> flat =
      surrogate::MinimizeInBox(Model(2.0, {0.0, 0.0}, {{0.0, 0.0}, {0.0, 0.0}}), lo, hi);
  EXPECT_EQ(flat, (std::vector<double>{0.0, 0.0}));
}

// (a - 1.3)^2 + 2 (b + 0.7)^2 + 0.5 (a - 1.3)(b + 0.7) over [-5, 5]^2, minimum 0 at (1.3, -0.7).
FunctionPlant ContinuousBowl(int budget) {
  return FunctionPlant(
      {{"a", -5, 5, 0.0, -3.0}, {"b", -5, 5, 0.0, 3.5}},
      [](const std::vector<double>& v) {
        const double a = v[0] - 1.3, b = v[1] + 0.7;
        return a * a + 2.0 * b * b + 0.5 * a * b;
      },
      PlantBudget{budget, 0.0, 0});
}

double Distance(const FunctionPlant& plant, const std::vector<double>& x,
                const std::vector<double>& target) {
  const std::vector<double> v = plant.ToValues(x);
  double d = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) d += (v[i] - target[i]) * (v[i] - target[i]);
  return std::sqrt(d);
}

TEST(CeresSurrogateTest, FindsAQuadraticsMinimumInFewEvaluations) {
  FunctionPlant plant = ContinuousBowl(40);
  CeresSurrogate controller;
  const Summary s = controller.Minimize(plant, MinimizeOptions{});
  EXPECT_EQ(s.termination, TerminationType::kConvergence) << s.BriefReport();
  EXPECT_LE(s.evaluations, 40);
  EXPECT_LT(Distance(plant, s.best_x, {1.3, -0.7}), 1e-3) << s.FullReport();
  EXPECT_LT(s.best_cost, 1e-6);
  EXPECT_EQ(s.controller, "ceres-surrogate");
  EXPECT_FALSE(s.iterations.empty());
  ASSERT_NE(plant.best(), nullptr);
  EXPECT_EQ(s.best_cost, plant.best()->cost.value);
}

// A pseudo-random fraction in [0, 1) fixed by the point (SplitMix64 of its micro-units).
double PointHash(const std::vector<double>& v) {
  std::uint64_t z =
      static_cast<std::uint64_t>(std::llround(v[0] * 1e6) * 7919 + std::llround(v[1] * 1e6));
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
}

TEST(CeresSurrogateTest, IsRobustToDegeneratePoints) {
  // The bowl, but one point in five, scattered everywhere including next to the minimum (not at
  // it), returns NaN, which the plant turns into kDegenerateCost (1e3). A fit that took 1e3 at
  // face value would point anywhere.
  FunctionPlant plant(
      {{"a", -5, 5, 0.0, -3.0}, {"b", -5, 5, 0.0, 3.5}},
      [](const std::vector<double>& v) {
        const double a = v[0] - 1.3, b = v[1] + 0.7;
        if (a * a + b * b > 1e-12 && PointHash(v) < 0.2) {
          return std::numeric_limits<double>::quiet_NaN();
        }
        return a * a + 2.0 * b * b + 0.5 * a * b;
      },
      PlantBudget{60, 0.0, 0});
  CeresSurrogate controller;
  const Summary s = controller.Minimize(plant, MinimizeOptions{});
  ASSERT_TRUE(s.IsSolutionUsable()) << s.BriefReport();
  int degenerate = 0;
  for (const Evaluation& e : plant.trace()) degenerate += e.cost.degenerate ? 1 : 0;
  EXPECT_GE(degenerate, 3) << "the test should put degenerate points in the designs";
  EXPECT_LT(Distance(plant, s.best_x, {1.3, -0.7}), 1e-3) << s.FullReport();
}

TEST(CeresSurrogateTest, SolvesIntegerLattices) {
  // (a - 3)^2 + (b + 2)^2 on the integers of [-10, 10]^2, and a 1-D lattice with steps of 16.
  FunctionPlant plant(
      {{"a", -10, 10, 1.0, -8.0}, {"b", -10, 10, 1.0, 9.0}},
      [](const std::vector<double>& v) { return std::pow(v[0] - 3, 2) + std::pow(v[1] + 2, 2); },
      PlantBudget{200, 0.0, 0});
  CeresSurrogate controller;
  const Summary s = controller.Minimize(plant, MinimizeOptions{});
  EXPECT_EQ(s.termination, TerminationType::kConvergence) << s.BriefReport();
  EXPECT_EQ(s.best_parameters.at("a"), 3.0);
  EXPECT_EQ(s.best_parameters.at("b"), -2.0);
  EXPECT_LE(s.evaluations, 60);

  FunctionPlant one(
      {{"numDisparities", 16, 256, 16.0, 256.0}},
      [](const std::vector<double>& v) { return std::abs(v[0] - 100.0); },
      PlantBudget{200, 0.0, 0});
  const Summary t = controller.Minimize(one, MinimizeOptions{});
  EXPECT_EQ(t.termination, TerminationType::kConvergence) << t.BriefReport();
  EXPECT_EQ(t.best_parameters.at("numDisparities"), 96.0);  // |96 - 100| < |112 - 100|
  EXPECT_LE(t.evaluations, 16);                             // Fewer than the 16 lattice points.
}

TEST(CeresSurrogateTest, ReachesTheExhaustiveOptimumOfAMatcherPlant) {
  // opencv-bm on the synthetic scene, blockSize (odd, 5..31) x uniquenessRatio (0..40), judged
  // by the ground-truth bad-2 rate: the exhaustive table (14 x 41 = 574 runs) is the reference.
  const StereoPair pair = LoadScene("synthetic:width=160,height=120");
  auto make = [&](int budget) {
    auto matcher = MatcherRegistry::Instance().Create("opencv-bm");
    std::vector<Actuator> actuators = {Actuator::Parse("blockSize=5:31", matcher->Spec()),
                                       Actuator::Parse("uniquenessRatio=0:40", matcher->Spec())};
    MatcherPlant::Options options;
    options.budget.max_evaluations = budget;
    return std::make_unique<MatcherPlant>(pair, std::move(matcher),
                                          ParameterSet{{"numDisparities", 32}}, actuators,
                                          Objective::Parse("gt-bad-2"), options);
  };
  auto table = make(1000);
  std::vector<std::vector<double>> grid;
  for (int a = 0; a <= 13; ++a) {
    for (int b = 0; b <= 40; ++b) grid.push_back({a / 13.0, b / 40.0});
  }
  table->EvaluateBatch(grid);
  ASSERT_EQ(table->evaluations(), 574);
  const double optimum = table->best()->cost.value;

  auto plant = make(200);
  const Summary s = CeresSurrogate().Minimize(*plant, MinimizeOptions{});
  ASSERT_TRUE(s.IsSolutionUsable()) << s.BriefReport();
  EXPECT_LE(s.best_cost, optimum + 0.01) << s.FullReport();  // Within 1 % bad-2 pixels.
  EXPECT_LE(s.evaluations, 60);                              // About a tenth of the table.
  // Every matcher parameter is reported, fixed ones included.
  EXPECT_EQ(s.best_parameters.size(), plant->matcher().Spec().parameters().size());
  EXPECT_EQ(s.best_parameters.at("numDisparities"), 32.0);
  EXPECT_TRUE(s.best_metrics.count("gt-bad-2"));
}

TEST(CeresSurrogateTest, BudgetEndsTheSearchWithTheBestKept) {
  FunctionPlant plant = ContinuousBowl(6);
  CeresSurrogate controller;
  const Summary s = controller.Minimize(plant, MinimizeOptions{});
  EXPECT_EQ(s.termination, TerminationType::kNoConvergence);
  EXPECT_THAT(s.message, HasSubstr("budget"));
  EXPECT_EQ(s.evaluations, 6);
  ASSERT_NE(plant.best(), nullptr);
  EXPECT_EQ(s.best_x, plant.best()->x);
  EXPECT_EQ(s.best_cost, plant.best()->cost.value);
  // The start alone costs 21.9; the design found better.
  EXPECT_LT(s.best_cost, plant.trace().front().cost.value);

  FunctionPlant few = ContinuousBowl(200);
  CeresSurrogate short_run(CeresSurrogate::Options{.max_iterations = 2});
  const Summary t = short_run.Minimize(few, MinimizeOptions{});
  EXPECT_EQ(t.termination, TerminationType::kNoConvergence);
  EXPECT_THAT(t.message, HasSubstr("max_iterations"));
  EXPECT_EQ(t.iterations.size(), 2u);
}

TEST(CeresSurrogateTest, IsDeterministicForASeed) {
  // A noisy lattice cost, so the design's randomness matters.
  auto make = [] {
    return FunctionPlant(
        {{"a", 0, 60, 1.0, 5.0}, {"b", 0, 60, 1.0, 50.0}},
        [](const std::vector<double>& v) {
          const double noise = std::sin(12.9898 * v[0] + 78.233 * v[1]) * 43758.5453;
          return std::pow((v[0] - 20) / 10, 2) + std::pow((v[1] - 35) / 10, 2) +
                 0.05 * (noise - std::floor(noise));
        },
        PlantBudget{150, 0.0, 0});
  };
  CeresSurrogate controller;
  FunctionPlant p1 = make(), p2 = make();
  const Summary a = controller.Minimize(p1, MinimizeOptions{{}, 7, {}});
  const Summary b = controller.Minimize(p2, MinimizeOptions{{}, 7, {}});
  EXPECT_EQ(a.best_x, b.best_x);
  EXPECT_EQ(a.evaluations, b.evaluations);
  ASSERT_EQ(p1.trace().size(), p2.trace().size());
  for (std::size_t i = 0; i < p1.trace().size(); ++i) EXPECT_EQ(p1.trace()[i].x, p2.trace()[i].x);
}

TEST(CeresSurrogateTest, CallbackCanStopOrAbort) {
  CeresSurrogate controller;
  FunctionPlant p1 = ContinuousBowl(200);
  int calls = 0;
  MinimizeOptions stop;
  stop.callback = [&](const IterationRecord& r) {
    ++calls;
    EXPECT_EQ(r.iteration, calls - 1);
    EXPECT_GE(r.evaluations, 1);
    return calls == 2 ? CallbackReturn::kStopSuccess : CallbackReturn::kContinue;
  };
  const Summary s = controller.Minimize(p1, stop);
  EXPECT_EQ(s.termination, TerminationType::kUserSuccess);
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(s.iterations.size(), 2u);

  FunctionPlant p2 = ContinuousBowl(200);
  MinimizeOptions abort;
  abort.callback = [](const IterationRecord&) { return CallbackReturn::kAbort; };
  EXPECT_EQ(controller.Minimize(p2, abort).termination, TerminationType::kUserFailure);
}

TEST(CeresSurrogateTest, RejectsBadOptionsWithClearMessages) {
  std::string why;
  EXPECT_TRUE(CeresSurrogate::Options{}.IsValid(&why));
  EXPECT_FALSE(CeresSurrogate::Options{.initial_radius = 0.0}.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("initial_radius = 0; must be in (0, 0.5]"));
  EXPECT_FALSE((CeresSurrogate::Options{.initial_radius = 0.1, .min_radius = 0.2}.IsValid(&why)));
  EXPECT_THAT(why, HasSubstr("min_radius"));
  EXPECT_FALSE(CeresSurrogate::Options{.loss_scale = -1.0}.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("loss_scale"));
  EXPECT_FALSE(CeresSurrogate::Options{.shrink_factor = 1.0}.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("shrink_factor"));

  CeresSurrogate controller;
  EXPECT_THROW(controller.SetOptions({{"radius", "0.1"}}), InvalidArgument);
  EXPECT_THROW(controller.SetOptions({{"loss", "l2"}}), InvalidArgument);
  EXPECT_THROW(controller.SetOptions({{"design_size", "many"}}), InvalidArgument);
  // Out-of-range values are refused when they are set, naming the option and its range.
  try {
    controller.SetOptions({{"shrink_factor", "1"}});
    ADD_FAILURE() << "shrink_factor = 1 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "ceres-surrogate option shrink_factor = 1; must be in (0, 1)");
  }
  EXPECT_THROW(controller.SetOptions({{"initial_radius", "0.0005"}}), InvalidArgument);  // < min.
  controller.SetOptions({{"loss", "cauchy"}, {"design_size", "2"}, {"initial_radius", "0.3"}});
  EXPECT_EQ(controller.options().loss, SurrogateLoss::kCauchy);
  EXPECT_EQ(controller.options().initial_radius, 0.3);

  // design_size 2 is too small for a 2-D plant: a FAILURE summary, not an exception.
  FunctionPlant plant = ContinuousBowl(50);
  EXPECT_FALSE(controller.IsValid(plant, &why));
  EXPECT_THAT(why, HasSubstr("design_size = 2"));
  const Summary s = controller.Minimize(plant, MinimizeOptions{});
  EXPECT_EQ(s.termination, TerminationType::kFailure);
  EXPECT_THAT(s.message, HasSubstr("design_size"));
  EXPECT_EQ(s.evaluations, 0);
}

TEST(CeresSurrogateTest, IsRegistered) {
  EXPECT_TRUE(ControllerRegistry::Instance().Has("ceres-surrogate"));
  EXPECT_FALSE(ControllerRegistry::Instance().Create("ceres-surrogate")->SupportsOnline());
}

}  // namespace
}  // namespace stereoloop::controllers
