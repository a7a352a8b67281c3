// The sweep controller: the exact lattice minimum, parallel == serial, coarse-to-fine refinement,
// budgets smaller than the grid, options.
#include "controllers/sweep_controller.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "stereoloop/error.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/plant.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace stereoloop::controllers {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// A bumpy cost with several local minima on a = 0..20 (step 1) x b = -5..5 (step 0.5): 21 x 21
// lattice points.
double Bumpy(const std::vector<double>& v) {
  return 0.05 * std::pow(v[0] - 7, 2) + 0.3 * std::pow(v[1] - 1.5, 2) + std::sin(1.7 * v[0]) +
         0.5 * std::cos(2.3 * v[1]);
}

FunctionPlant BumpyPlant(int budget, int threads = 1) {
  return FunctionPlant({{"a", 0, 20, 1, 0}, {"b", -5, 5, 0.5, 0}}, Bumpy,
                       PlantBudget{budget, 0.0, threads});
}

// (a - 37)^2 + (b - 11)^2 on integers 0..60: 61 x 61 = 3721 lattice points, minimum 0 at (37, 11).
FunctionPlant Bowl(int budget) {
  return FunctionPlant(
      {{"a", 0, 60, 1, 0}, {"b", 0, 60, 1, 0}},
      [](const std::vector<double>& v) { return std::pow(v[0] - 37, 2) + std::pow(v[1] - 11, 2); },
      PlantBudget{budget, 0.0, 2});
}

std::unique_ptr<Controller> Make(const std::map<std::string, std::string>& options = {}) {
  auto c = ControllerRegistry::Instance().Create("sweep");
  c->SetOptions(options);
  return c;
}

TEST(SweepControllerTest, FindsTheExactLatticeMinimum) {
  // The minimum by enumeration in the axes' own units.
  double best = std::numeric_limits<double>::infinity(), best_a = 0, best_b = 0;
  for (int i = 0; i <= 20; ++i) {
    for (int j = 0; j <= 20; ++j) {
      const double a = i, b = -5 + 0.5 * j, c = Bumpy({a, b});
      if (c < best) best = c, best_a = a, best_b = b;
    }
  }
  FunctionPlant plant = BumpyPlant(441);
  const Summary s = Make()->Minimize(plant, {});
  EXPECT_EQ(s.termination, TerminationType::kConvergence) << s.message;
  EXPECT_THAT(s.message, HasSubstr("exhaustive grid done (21 x 21; 441 points visited"));
  EXPECT_DOUBLE_EQ(s.best_cost, best);
  EXPECT_DOUBLE_EQ(s.best_parameters.at("a"), best_a);
  EXPECT_DOUBLE_EQ(s.best_parameters.at("b"), best_b);
  EXPECT_EQ(s.evaluations, 441);
  // The trace is the whole table: every lattice point once.
  std::set<std::pair<double, double>> points;
  for (const auto& e : plant.trace()) points.insert({e.actuators.at("a"), e.actuators.at("b")});
  EXPECT_EQ(points.size(), 441u);
  ASSERT_EQ(s.iterations.size(), 1u);
  EXPECT_DOUBLE_EQ(s.iterations[0].cost, best);
  EXPECT_EQ(s.iterations[0].evaluations, 441);
  EXPECT_EQ(s.controller, "sweep");
  EXPECT_TRUE(s.best_metrics.count("cost"));
}

TEST(SweepControllerTest, ParallelEqualsSerial) {
  FunctionPlant serial = BumpyPlant(441, 1), parallel = BumpyPlant(441, 2);
  const Summary a = Make()->Minimize(serial, {});
  const Summary b = Make()->Minimize(parallel, {});
  ASSERT_EQ(serial.trace().size(), parallel.trace().size());
  for (std::size_t i = 0; i < serial.trace().size(); ++i) {
    EXPECT_EQ(serial.trace()[i].x, parallel.trace()[i].x) << i;
    EXPECT_EQ(serial.trace()[i].cost.value, parallel.trace()[i].cost.value) << i;
  }
  EXPECT_EQ(a.best_x, b.best_x);
  EXPECT_EQ(a.message, b.message);
}

TEST(SweepControllerTest, RefinementFindsTheMinimumWithFewerEvaluations) {
  FunctionPlant plant = Bowl(3721);
  const Summary s = Make({{"refine", "5"}})->Minimize(plant, {});
  EXPECT_EQ(s.termination, TerminationType::kConvergence) << s.message;
  EXPECT_THAT(s.message, HasSubstr("5 levels"));
  EXPECT_DOUBLE_EQ(s.best_cost, 0.0);
  EXPECT_DOUBLE_EQ(s.best_parameters.at("a"), 37.0);
  EXPECT_DOUBLE_EQ(s.best_parameters.at("b"), 11.0);
  // Stride 16 over 61 points (0, 16, 32, 48, 60: 25 points), then four 5 x 5 windows.
  EXPECT_LE(s.evaluations, 25 + 4 * 25);
  EXPECT_LT(s.evaluations, 3721 / 20);
  ::testing::Test::RecordProperty("evaluations", s.evaluations);  // Quoted in the docs.
  ASSERT_EQ(s.iterations.size(), 5u);
  for (std::size_t l = 1; l < s.iterations.size(); ++l) {
    EXPECT_LE(s.iterations[l].cost, s.iterations[l - 1].cost);  // The window holds the best.
  }
}

TEST(SweepControllerTest, GridLargerThanTheBudgetFailsWithAdvice) {
  FunctionPlant plant = Bowl(200);
  const Summary s = Make()->Minimize(plant, {});
  EXPECT_EQ(s.termination, TerminationType::kFailure);
  EXPECT_THAT(s.message, HasSubstr("the grid has 3721 points (61 x 61), more than the 200 "
                                   "evaluations left in the budget"));
  EXPECT_THAT(s.message, HasSubstr("refine="));
  EXPECT_THAT(s.message, HasSubstr("allow_partial=true"));
  EXPECT_EQ(plant.evaluations(), 0);
  std::string why;
  EXPECT_FALSE(Make()->IsValid(plant, &why));
  EXPECT_EQ(why, s.message);
}

TEST(SweepControllerTest, PartialGridCoversTheBoxCoarseFirst) {
  FunctionPlant plant = Bowl(100);
  const Summary s = Make({{"allow_partial", "true"}})->Minimize(plant, {});
  EXPECT_EQ(s.termination, TerminationType::kNoConvergence) << s.message;
  EXPECT_THAT(s.message, HasSubstr("3621 grid points skipped"));
  EXPECT_EQ(s.evaluations, 100);
  // Coarse first: the corners and the 17 x 17 grid at stride 4 would need 289; within 100 the
  // sweep has every point of the 9 x 9 grid at stride 8 (indices 0, 8, ..., 56, 60).
  std::set<std::pair<double, double>> seen;
  for (const auto& e : plant.trace()) seen.insert({e.actuators.at("a"), e.actuators.at("b")});
  for (int a : {0, 8, 16, 24, 32, 40, 48, 56, 60}) {
    for (int b : {0, 8, 16, 24, 32, 40, 48, 56, 60}) {
      EXPECT_TRUE(seen.count({a, b})) << a << ", " << b;
    }
  }
  EXPECT_LE(s.best_cost, 4.0 * 4 + 5 * 5);  // Within one coarse cell: (40, 8) or so.
}

TEST(SweepControllerTest, BudgetSpentDuringRefinementIsNoConvergence) {
  FunctionPlant plant = Bowl(30);
  const Summary s = Make({{"refine", "5"}})->Minimize(plant, {});
  EXPECT_EQ(s.termination, TerminationType::kNoConvergence) << s.message;
  EXPECT_THAT(s.message, HasSubstr("level 2 of 5"));
  EXPECT_THAT(s.message, HasSubstr("skipped"));
  EXPECT_EQ(s.evaluations, 30);
  EXPECT_FALSE(s.best_x.empty());
}

TEST(SweepControllerTest, StepAndPointsShapeTheGrid) {
  FunctionPlant plant(
      {{"a", 0, 20, 1, 0}, {"u", -1, 1, 0, 0}},
      [](const std::vector<double>& v) { return std::abs(v[0] - 9) + v[1] * v[1]; },
      PlantBudget{100, 0.0, 1});
  SweepController c;
  c.SetOptions({{"step", "3"}, {"points", "5"}});
  std::vector<double> a, u;
  for (double x : c.AxisValues(plant, 0)) a.push_back(std::round(x * 20));
  EXPECT_THAT(a, ElementsAre(0, 3, 6, 9, 12, 15, 18, 20));  // The upper end is always in.
  for (double x : c.AxisValues(plant, 1)) u.push_back(-1 + 2 * x);
  EXPECT_THAT(u, ElementsAre(-1, -0.5, 0, 0.5, 1));
  const Summary s = c.Minimize(plant, {});
  EXPECT_EQ(s.evaluations, 8 * 5);
  EXPECT_DOUBLE_EQ(s.best_parameters.at("a"), 9.0);
  EXPECT_DOUBLE_EQ(s.best_parameters.at("u"), 0.0);
}

TEST(SweepControllerTest, StepPerActuator) {
  FunctionPlant plant(
      {{"a", 0, 20, 1, 0}, {"b", 0, 20, 1, 0}},
      [](const std::vector<double>& v) { return std::abs(v[0] - 9) + std::abs(v[1] - 10); },
      PlantBudget{1000, 0.0, 1});
  SweepController c;
  c.SetOptions({{"step", "1,10"}});
  EXPECT_EQ(c.AxisValues(plant, 0).size(), 21u);
  std::vector<double> b;
  for (double x : c.AxisValues(plant, 1)) b.push_back(std::round(x * 20));
  EXPECT_THAT(b, ElementsAre(0, 10, 20));
  const Summary s = c.Minimize(plant, {});
  EXPECT_EQ(s.evaluations, 21 * 3);
  EXPECT_DOUBLE_EQ(s.best_parameters.at("a"), 9.0);
  EXPECT_DOUBLE_EQ(s.best_parameters.at("b"), 10.0);

  // A list must have one value per actuator.
  c.SetOptions({{"step", "1,2,3"}});
  std::string why;
  EXPECT_FALSE(c.IsValid(plant, &why));
  EXPECT_THAT(why, HasSubstr("step has 3 values but the plant has 2 actuators"));
  EXPECT_EQ(c.Minimize(plant, {}).termination, TerminationType::kFailure);
  EXPECT_THROW(c.SetOptions({{"step", "1,0"}}), InvalidArgument);
  EXPECT_THROW(c.SetOptions({{"step", "1,"}}), InvalidArgument);
}

TEST(SweepControllerTest, SweepsAMatcherParameterLattice) {
  // blockSize=5:21 holds the odd values only; the sweep must visit each exactly once.
  const StereoPair pair = LoadScene("synthetic:width=96,height=64");
  auto matcher = MatcherRegistry::Instance().Create("opencv-bm");
  std::vector<Actuator> actuators = {Actuator::Parse("blockSize=5:21", matcher->Spec())};
  MatcherPlant::Options options;
  options.budget.max_evaluations = 20;
  options.extra_metrics = {"gt-bad-2"};
  MatcherPlant plant(pair, std::move(matcher), {{"numDisparities", 16}}, std::move(actuators),
                     Objective::Parse("gt-bad-2"), options);
  const Summary s = Make()->Minimize(plant, {});
  EXPECT_EQ(s.termination, TerminationType::kConvergence) << s.message;
  std::vector<double> sizes;
  for (const auto& e : plant.trace()) sizes.push_back(e.actuators.at("blockSize"));
  std::sort(sizes.begin(), sizes.end());
  EXPECT_THAT(sizes, ElementsAre(5, 7, 9, 11, 13, 15, 17, 19, 21));
  // A MatcherPlant reports every matcher parameter at the best, fixed ones included.
  EXPECT_DOUBLE_EQ(s.best_parameters.at("numDisparities"), 16.0);
  EXPECT_TRUE(s.best_parameters.count("uniquenessRatio"));
  EXPECT_TRUE(s.best_metrics.count("gt-bad-2"));
}

TEST(SweepControllerTest, CallbackStopsAfterALevel) {
  FunctionPlant plant = Bowl(3721);
  MinimizeOptions options;
  options.callback = [](const IterationRecord& r) {
    return r.iteration == 1 ? CallbackReturn::kStopSuccess : CallbackReturn::kContinue;
  };
  const Summary s = Make({{"refine", "4"}})->Minimize(plant, options);
  EXPECT_EQ(s.termination, TerminationType::kUserSuccess) << s.message;
  EXPECT_THAT(s.message, HasSubstr("after level 2 of 4"));
  EXPECT_EQ(s.iterations.size(), 2u);
}

TEST(SweepControllerTest, WrongStartIsAFailureSummary) {
  FunctionPlant plant = BumpyPlant(441);
  MinimizeOptions options;
  options.x0 = {0.5, 0.5, 0.5};
  const Summary s = Make()->Minimize(plant, options);
  EXPECT_EQ(s.termination, TerminationType::kFailure);
  EXPECT_THAT(s.message, HasSubstr("x0 has 3 coordinates; the plant has 2"));
  EXPECT_EQ(plant.evaluations(), 0);
}

TEST(SweepControllerTest, OptionsAreCheckedWithMessages) {
  try {
    Make({{"stride", "2"}});
    FAIL() << "an unknown option must be refused";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(),
                 "unknown option 'stride' of sweep (known: step, points, refine, allow_partial)");
  }
  EXPECT_THROW(Make({{"step", "0"}}), InvalidArgument);
  EXPECT_THROW(Make({{"points", "1"}}), InvalidArgument);
  EXPECT_THROW(Make({{"refine", "0"}}), InvalidArgument);
  EXPECT_THROW(Make({{"allow_partial", "maybe"}}), InvalidArgument);
}

}  // namespace
}  // namespace stereoloop::controllers
