// The frame-search controller on fast-bm: the decision grid, one batch per search, structural
// moves of at most one lattice step with hysteresis, the per-frame bound on measurements, and the
// offline compass search.
#include "controllers/frame_search.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "stereoloop/matcher_plant.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"
#include "stereoloop/sequence.h"

namespace stereoloop::controllers {
namespace frame_search_test {
namespace {

class FrameSearchTest : public ::testing::Test {
 protected:
  void SetUp() override { pair_ = LoadScene("synthetic:width=200,height=150"); }

  std::unique_ptr<MatcherPlant> Plant(int budget = 100000) {
    auto matcher = MatcherRegistry::Instance().Create("fast-bm");
    std::vector<Actuator> actuators;
    for (const char* a : {"uniquenessRatio=0:50", "textureThreshold=0:20", "blockSize=7:35"}) {
      actuators.push_back(Actuator::Parse(a, matcher->Spec()));
    }
    MatcherPlant::Options options;
    options.budget.max_evaluations = budget;
    options.extra_metrics = {"gt-bad-2"};
    return std::make_unique<MatcherPlant>(pair_, std::move(matcher),
                                          ParameterSet{{"numDisparities", 32}},
                                          std::move(actuators),
                                          Objective::Parse("gt-bad-2"), options);
  }
  StereoPair pair_;
};

TEST_F(FrameSearchTest, TheGridSpansTheDecisionAxesAtTheStructureOfThePoint) {
  const auto plant = Plant();
  FrameSearchController c;
  c.SetOptions({{"values", "5"}});
  ASSERT_TRUE(plant->IsDecisionAxis(0));
  ASSERT_TRUE(plant->IsDecisionAxis(1));
  ASSERT_FALSE(plant->IsDecisionAxis(2));  // blockSize: a search of its own.
  const std::vector<double> x = plant->DefaultPoint();
  const auto grid = c.DecisionGrid(*plant, x);
  EXPECT_EQ(grid.front(), x);
  std::set<std::vector<double>> distinct(grid.begin(), grid.end());
  EXPECT_EQ(distinct.size(), grid.size());
  EXPECT_EQ(grid.size(), 1u + 5u * 5u);  // The start is not on the grid.
  std::set<double> u;
  for (const auto& p : grid) {
    EXPECT_EQ(p[2], x[2]);
    u.insert(plant->ToParameters(p).at("uniquenessRatio"));
  }
  EXPECT_EQ(*u.begin(), 0.0);
  EXPECT_EQ(*u.rbegin(), 50.0);
}

TEST_F(FrameSearchTest, EveryGridHoldsTheStartsDecisionsAtItsStructure) {
  // Off the start, the grid still offers the start's decisions (uniquenessRatio 15 is off the
  // 5-value grid), so a frame never has to take a point it measures worse than those.
  const auto plant = Plant();
  FrameSearchController c;
  c.SetOptions({{"values", "5"}});
  const std::vector<double> start = plant->DefaultPoint();
  const std::vector<double> x = plant->Snap({0.9, 0.9, 0.1});
  const auto grid = c.DecisionGrid(*plant, x);
  ASSERT_GE(grid.size(), 2u);
  EXPECT_EQ(grid.front(), x);
  EXPECT_EQ(grid[1], plant->Snap({start[0], start[1], x[2]}));
  EXPECT_EQ(grid.size(), 2u + 5u * 5u);
}

TEST_F(FrameSearchTest, TheRefinedGridSpansOneCoarseSpacingAroundItsCentre) {
  const auto plant = Plant();
  FrameSearchController c;
  c.SetOptions({{"values", "5"}});
  // uniquenessRatio 0..50 in 5 values: a coarse spacing of 12.5; at 25 the fine values are
  // 12.5 apart around it: 12 or 13 .. 37 or 38, five of them.
  std::vector<double> x = plant->DefaultPoint();
  const auto params = [&](const std::vector<double>& p) { return plant->ToParameters(p); };
  x = plant->Snap({0.5, x[1], x[2]});
  ASSERT_EQ(params(x).at("uniquenessRatio"), 25.0);
  const auto fine = c.RefinedGrid(*plant, x);
  EXPECT_EQ(fine.front(), x);
  std::set<std::vector<double>> distinct(fine.begin(), fine.end());
  EXPECT_EQ(distinct.size(), fine.size());
  std::set<double> u;
  for (const auto& p : fine) {
    EXPECT_EQ(p[2], x[2]) << "the structure stays";
    u.insert(params(p).at("uniquenessRatio"));
  }
  EXPECT_EQ(u.size(), 5u);
  EXPECT_GE(*u.begin(), 12.0);
  EXPECT_LE(*u.begin(), 13.0);
  EXPECT_GE(*u.rbegin(), 37.0);
  EXPECT_LE(*u.rbegin(), 38.0);
  // At the end of an axis the values stop there, without repeats.
  const auto edge = c.RefinedGrid(*plant, plant->Snap({0.0, x[1], x[2]}));
  std::set<double> low;
  for (const auto& p : edge) low.insert(params(p).at("uniquenessRatio"));
  EXPECT_EQ(*low.begin(), 0.0);
  EXPECT_LE(*low.rbegin(), 13.0);
  EXPECT_LT(low.size(), 5u);
}

TEST_F(FrameSearchTest, FramesMoveTheStructureByOneStepAtMostAndWithinTheirBound) {
  const PhotometricSchedule schedule = PhotometricSchedule::Parse("frames=6,exposure=1:0.5");
  std::vector<StereoPair> frames;
  for (int t = 0; t < schedule.frames; ++t) frames.push_back(ApplySchedule(pair_, schedule, t));
  for (const char* hysteresis : {"0", "1e9"}) {
    const auto plant = Plant();
    FrameSearchController c;
    c.SetOptions({{"structure_period", "1"}, {"hysteresis", hysteresis}});
    c.StartFrames(*plant);
    std::vector<double> x = plant->DefaultPoint();
    bool moved = false;
    for (int t = 0; t < schedule.frames; ++t) {
      plant->SetFrame(frames[static_cast<std::size_t>(t)], t);
      const int before = plant->evaluations();
      const std::optional<Evaluation> adapted = c.AdaptFrame(*plant, x);
      ASSERT_TRUE(adapted.has_value()) << "period 1: a search on every frame";
      const Evaluation& e = *adapted;
      EXPECT_LE(plant->evaluations() - before, c.FrameEvaluations(*plant)) << "frame " << t;
      const double was = plant->ToParameters(x).at("blockSize");
      const double now = e.actuators.at("blockSize");
      EXPECT_LE(std::abs(now - was), 2.0) << "frame " << t << ": one lattice step is 2";
      moved = moved || now != was;
      // The frame's point is the best of what it measured on this frame at its structure, and
      // of everything it measured when any gain moves the structure.
      const bool any_gain = std::string(hysteresis) == "0";
      for (const Evaluation& other : plant->trace()) {
        if (other.frame != t) continue;
        if (any_gain || other.actuators.at("blockSize") == now) {
          EXPECT_LE(e.cost.value, other.cost.value) << "frame " << t;
        }
      }
      x = e.x;
    }
    if (std::string(hysteresis) == "1e9") {
      EXPECT_FALSE(moved) << "a hysteresis larger than any gain keeps the structure";
    } else {
      EXPECT_TRUE(moved) << "the default blockSize 21 is not the best one on this scene";
    }
  }
}

TEST_F(FrameSearchTest, OfflineItEndsNoWorseThanTheStart) {
  const auto plant = Plant(400);
  FrameSearchController c;
  const Evaluation start = plant->Evaluate(plant->DefaultPoint());
  const Summary s = c.Minimize(*plant, MinimizeOptions());
  ASSERT_TRUE(s.IsSolutionUsable()) << s.BriefReport();
  EXPECT_LT(s.best_cost, start.cost.value);
  EXPECT_LE(plant->evaluations(), 400);
}

}  // namespace
}  // namespace frame_search_test
}  // namespace stereoloop::controllers
