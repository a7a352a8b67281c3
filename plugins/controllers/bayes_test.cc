// The bayes controller beyond the conformance suite: sample efficiency against random sampling,
// points the plant already measured, batches, the feasibility model, small lattices searched
// whole, options.
#include "controllers/bayes.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "controllers/split_mix.h"
#include "stereoloop/error.h"
#include "stereoloop/plant.h"
#include "stereoloop/registry.h"

namespace stereoloop::controllers {
namespace {

using ::testing::HasSubstr;

// A smooth 4-D cost on a lattice like opencv-bm's four actuators (51 x 15 x 21 x 201 points):
// a tilted bowl with its minimum inside the box, off the lattice's centre.
std::vector<FunctionPlant::Axis> BmLikeAxes() {
  return {{"uniquenessRatio", 0, 50, 1, 15},
          {"blockSize", 7, 35, 2, 21},
          {"textureThreshold", 0, 20, 1, 10},
          {"speckleWindowSize", 0, 200, 1, 0}};
}
double BmLikeCost(const std::vector<double>& v) {
  const double a = (v[0] - 8) / 50, b = (v[1] - 13) / 28, c = (v[2] - 3) / 20, d = (v[3] - 120) / 200;
  return 4 * a * a + 2 * b * b + c * c + 0.5 * d * d + 0.8 * a * b;
}

double RandomSearchBest(int budget, std::uint64_t seed) {
  FunctionPlant plant(BmLikeAxes(), BmLikeCost, PlantBudget{budget, 0.0, 1});
  SplitMix64 rng(seed);
  double best = plant.Evaluate(plant.DefaultPoint()).cost.value;
  while (!plant.Exhausted()) {
    std::vector<double> x(4);
    for (double& v : x) v = rng.Uniform();
    best = std::min(best, plant.Evaluate(x).cost.value);
  }
  return best;
}

TEST(BayesTest, BeatsRandomSamplingAtTenAndTwentyFiveEvaluations) {
  for (int budget : {10, 25}) {
    double bayes = 0.0, random = 0.0;
    const int seeds = 5;
    for (int seed = 1; seed <= seeds; ++seed) {
      FunctionPlant plant(BmLikeAxes(), BmLikeCost, PlantBudget{budget, 0.0, 1});
      MinimizeOptions options;
      options.seed = static_cast<std::uint64_t>(seed);
      const Summary s = Bayes().Minimize(plant, options);
      ASSERT_TRUE(s.IsSolutionUsable()) << s.BriefReport();
      EXPECT_EQ(s.evaluations, budget);
      bayes += s.best_cost / seeds;
      random += RandomSearchBest(budget, static_cast<std::uint64_t>(seed)) / seeds;
    }
    EXPECT_LT(bayes, random) << "budget " << budget;
  }
}

TEST(BayesTest, PointsThePlantMeasuredBeforeAreItsData) {
  FunctionPlant plant(BmLikeAxes(), BmLikeCost, PlantBudget{20, 0.0, 1});
  // A warm start: the start and eight more points, measured before Minimize.
  std::vector<std::vector<double>> warm = {plant.DefaultPoint()};
  for (int k = 1; k <= 8; ++k) warm.push_back({k / 9.0, 1 - k / 9.0, 0.5, k % 2 ? 0.2 : 0.8});
  plant.EvaluateBatch(warm);
  ASSERT_EQ(plant.evaluations(), 9);
  const Summary s = Bayes().Minimize(plant, MinimizeOptions{});
  ASSERT_TRUE(s.IsSolutionUsable()) << s.BriefReport();
  // The design (2n - 1 = 7 points) is complete already: every later measurement is a proposal,
  // and none repeats a warm point.
  std::set<std::vector<double>> seen;
  for (const Evaluation& e : plant.trace()) {
    EXPECT_FALSE(e.cached) << "evaluation " << e.index << " repeats a point";
    EXPECT_TRUE(seen.insert(e.x).second);
  }
  EXPECT_EQ(s.evaluations, 20);
  EXPECT_EQ(s.iterations.size(), 11u);  // One proposal per iteration.
}

TEST(BayesTest, BatchesProposeDistinctPointsAndDoNotDependOnThreads) {
  auto run = [](int threads) {
    FunctionPlant plant(BmLikeAxes(), BmLikeCost, PlantBudget{27, 0.0, threads});
    Bayes bayes;
    bayes.SetOptions({{"batch", "4"}});
    const Summary s = bayes.Minimize(plant, MinimizeOptions{});
    EXPECT_TRUE(s.IsSolutionUsable()) << s.BriefReport();
    std::vector<std::vector<double>> xs;
    for (const Evaluation& e : plant.trace()) xs.push_back(e.x);
    return std::make_pair(s, xs);
  };
  const auto [one, xs1] = run(1);
  const auto [two, xs2] = run(2);
  EXPECT_EQ(xs1, xs2);
  EXPECT_EQ(one.best_cost, two.best_cost);
  // 7 design points, then 5 iterations of 4 proposals.
  EXPECT_EQ(one.evaluations, 27);
  EXPECT_EQ(one.iterations.size(), 6u);
  EXPECT_EQ(std::set<std::vector<double>>(xs1.begin(), xs1.end()).size(), xs1.size());
}

// A plant whose constraint (a + b <= 0.8, values in [0, 1]) shows in the cost's feasibility flag
// and a penalty, as Objective reports a broken constraint.
class ConstrainedPlant : public FunctionPlant {
 public:
  explicit ConstrainedPlant(int budget)
      : FunctionPlant({{"a", 0, 1, 0.02, 0.1}, {"b", 0, 1, 0.02, 0.1}},
                      [](const std::vector<double>& v) { return Raw(v); }, PlantBudget{budget, 0.0, 1}) {}
  // Unconstrained minimum at (0.7, 0.7); under a + b <= 0.8 at (0.4, 0.4), cost 0.18.
  static double Raw(const std::vector<double>& v) {
    return (v[0] - 0.7) * (v[0] - 0.7) + (v[1] - 0.7) * (v[1] - 0.7);
  }

 protected:
  Measurement Measure(const std::vector<double>& snapped) const override {
    Measurement m = FunctionPlant::Measure(snapped);
    const std::vector<double> v = ToValues(snapped);
    const double violation = v[0] + v[1] - 0.8;
    if (violation > 1e-9) {
      m.cost.feasible = false;
      m.cost.value += 10 * violation;
      m.cost.note = "a + b > 0.8";
    }
    return m;
  }
};

TEST(BayesTest, FeasibilityModelKeepsTheSearchInsideTheConstraint) {
  ConstrainedPlant plant(40);
  const Summary s = Bayes().Minimize(plant, MinimizeOptions{});
  ASSERT_TRUE(s.IsSolutionUsable()) << s.BriefReport();
  ASSERT_NE(plant.best(), nullptr);
  EXPECT_TRUE(plant.best()->cost.feasible);
  EXPECT_LT(s.best_cost, 0.18 + 0.01) << s.FullReport();
  // The proposals close in on the constraint's boundary, where the minimum is: the last 20 break
  // it by far less on average than points drawn over the box would (0.28 of a unit; 68 % of the
  // box is beyond it).
  double violation = 0.0;
  for (const Evaluation& e : plant.trace()) {
    if (e.index < 20) continue;
    violation += std::max(0.0, e.actuators.at("a") + e.actuators.at("b") - 0.8) / 20;
  }
  EXPECT_LT(violation, 0.05);
}

TEST(BayesTest, SmallLatticeIsSearchedWholeAndEndsWhenEveryPointIsMeasured) {
  // 6 x 5 = 30 points, budget 40.
  FunctionPlant plant({{"a", 0, 5, 1, 0}, {"b", 0, 4, 1, 0}},
                      [](const std::vector<double>& v) { return std::cos(v[0]) + 0.1 * v[1]; },
                      PlantBudget{40, 0.0, 1});
  const Summary s = Bayes().Minimize(plant, MinimizeOptions{});
  EXPECT_EQ(s.termination, TerminationType::kConvergence) << s.BriefReport();
  EXPECT_THAT(s.message, HasSubstr("every point of the lattice"));
  EXPECT_EQ(s.evaluations, 30);
  EXPECT_NEAR(s.best_cost, std::cos(3.0), 1e-12);
}

TEST(BayesTest, OptionsAreCheckedAndListed) {
  Bayes bayes;
  EXPECT_THROW(bayes.SetOptions({{"batch", "0"}}), InvalidArgument);
  EXPECT_THROW(bayes.SetOptions({{"max_model_points", "5"}}), InvalidArgument);
  EXPECT_THROW(bayes.SetOptions({{"xi", "-1"}}), InvalidArgument);
  bayes.SetOptions({{"initial_points", "auto"}, {"batch", "2"}});
  EXPECT_EQ(bayes.options().batch, 2);
  EXPECT_EQ(bayes.InitialPoints(4), 7);
  EXPECT_EQ(bayes.InitialPoints(1), 3);
  bayes.SetOptions({{"initial_points", "5"}});
  EXPECT_EQ(bayes.InitialPoints(4), 5);
  EXPECT_THAT(ControllerRegistry::Instance().Names(), ::testing::Contains("bayes"));
}

}  // namespace
}  // namespace stereoloop::controllers
