#include "controllers/extremum_seeking.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "controllers/es_core.h"
#include "stereoloop/controller.h"
#include "stereoloop/error.h"
#include "stereoloop/matcher.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace stereoloop::controllers {
namespace {

using Axis = FunctionPlant::Axis;

PlantBudget Budget(int evaluations) {
  PlantBudget b;
  b.max_evaluations = evaluations;
  return b;
}

// Values (axis units) of the best point a Summary reports.
std::vector<double> BestValues(const FunctionPlant& plant, const Summary& s) {
  return plant.ToValues(s.best_x);
}

TEST(ExtremumSeekingTest, IsRegisteredWithOnlineMode) {
  ASSERT_TRUE(ControllerRegistry::Instance().Has("es"));
  const auto es = ControllerRegistry::Instance().Create("es");
  EXPECT_TRUE(es->SupportsOnline());
  std::vector<std::string> names;
  for (const auto& o : es->OptionList()) names.push_back(o.name);
  for (const char* key : {"preset", "dither", "frequencies", "highpass", "lowpass", "gain",
                          "dither_decay", "tolerance", "max_iterations"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), key), names.end()) << key;
  }
}

// A bowl with its minimum at 0.3 on a real axis: ES must end there, and from a start on the other
// side of the box, which only descending (not ascending) the cost can do.
TEST(ExtremumSeekingTest, DescendsAOneDimensionalQuadratic) {
  FunctionPlant plant(
      {{"x", -1.0, 1.0, 0.0, -0.6}},
      [](const std::vector<double>& v) { return std::pow(v[0] - 0.3, 2); }, Budget(300));
  ExtremumSeeking es;
  const Summary s = es.Minimize(plant, {});
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_EQ(s.termination, TerminationType::kConvergence) << s.message;
  EXPECT_NEAR(BestValues(plant, s)[0], 0.3, 0.02);
  EXPECT_NEAR(plant.ToValues(es.core().estimate())[0], 0.3, 0.05);
  EXPECT_LT(s.best_cost, 1e-3);
  RecordProperty("best_x", std::to_string(BestValues(plant, s)[0]));
  RecordProperty("evaluations", std::to_string(s.evaluations));
  // The cost fell along the run: the last iterations are far below the first.
  ASSERT_GT(s.iterations.size(), 20u);
  EXPECT_LT(s.iterations.back().cost, 0.05 * s.iterations.front().cost);
}

// The same bowl turned upside down has its maximum at 0.3: descending the cost drives the estimate
// away from it, to the box edge; an ascending controller would stay at 0.3.
TEST(ExtremumSeekingTest, MovesAwayFromAMaximum) {
  FunctionPlant plant(
      {{"x", -1.0, 1.0, 0.0, 0.2}},
      [](const std::vector<double>& v) { return -std::pow(v[0] - 0.3, 2); }, Budget(300));
  ExtremumSeeking es;
  const Summary s = es.Minimize(plant, {});
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_LT(BestValues(plant, s)[0], -0.9);  // The lower edge is the lowest cost in the box.
  EXPECT_LT(plant.ToValues(es.core().estimate())[0], -0.7);
}

// With normalize (the default) the step does not depend on the cost's unit or level: a cost in
// bits, in percent or offset by 500 takes the same path.
TEST(ExtremumSeekingTest, NormalisedStepIgnoresTheCostsScaleAndOffset) {
  auto path = [](double scale, double offset) {
    FunctionPlant plant(
        {{"u", 0.0, 100.0, 1.0, 80.0}, {"w", 0.0, 1.0, 0.0, 0.2}},
        [=](const std::vector<double>& v) {
          return offset + scale * (std::pow((v[0] - 37) / 100, 2) + std::pow(v[1] - 0.6, 2));
        },
        Budget(150));
    ExtremumSeeking es;
    es.Minimize(plant, {});
    std::vector<std::vector<double>> points;
    for (const auto& e : plant.trace()) points.push_back(e.x);
    return points;
  };
  const auto reference = path(1.0, 0.0);
  for (const auto& [scale, offset] :
       {std::pair{1e-3, 0.0}, std::pair{100.0, 0.0}, std::pair{1.0, 500.0}}) {
    const auto other = path(scale, offset);
    ASSERT_EQ(other.size(), reference.size()) << scale << " " << offset;
    for (std::size_t k = 0; k < other.size(); ++k) {
      for (std::size_t i = 0; i < 2; ++i) {
        ASSERT_NEAR(other[k][i], reference[k][i], 1e-6)
            << "sample " << k << ", " << scale << "x+" << offset;
      }
    }
  }
  // The classic form's step is proportional to the slope: scaling the cost changes the path.
  auto classic = [](double scale) {
    FunctionPlant plant(
        {{"w", 0.0, 1.0, 0.0, 0.2}},
        [=](const std::vector<double>& v) { return scale * std::pow(v[0] - 0.6, 2); }, Budget(100));
    ExtremumSeeking es;
    es.SetOptions({{"normalize", "false"}, {"gain", "2"}});
    es.Minimize(plant, {});
    return plant.trace().back().x[0];
  };
  EXPECT_GT(std::fabs(classic(1.0) - classic(0.01)), 0.05);
}

TEST(ExtremumSeekingTest, WorksOnAOneDimensionalIntegerLattice) {
  FunctionPlant plant(
      {{"u", 0.0, 100.0, 1.0, 80.0}},
      [](const std::vector<double>& v) { return std::pow((v[0] - 37) / 100, 2); }, Budget(200));
  ExtremumSeeking es;
  const Summary s = es.Minimize(plant, {});
  EXPECT_EQ(s.termination, TerminationType::kConvergence) << s.message;
  EXPECT_NEAR(BestValues(plant, s)[0], 37.0, 2.0);
  EXPECT_NEAR(plant.ToValues(es.core().estimate())[0], 37.0, 2.0);
  // Memo hits are free: more iterations than matcher runs, and the budget was not needed.
  EXPECT_GT(s.calls, s.evaluations);
  EXPECT_LT(s.evaluations, 100);
  EXPECT_EQ(s.best_parameters.at("u"), BestValues(plant, s)[0]);
  EXPECT_EQ(s.best_metrics.count("cost"), 1u);
  RecordProperty("best_u", std::to_string(BestValues(plant, s)[0]));
  RecordProperty("evaluations", std::to_string(s.evaluations));
  RecordProperty("calls", std::to_string(s.calls));
}

TEST(ExtremumSeekingTest, TwoActuatorsFindTheBottomOfABowl) {
  // One integer and one real actuator, with a mixed term: the two dithers must not cross-talk.
  FunctionPlant plant(
      {{"u", 0.0, 100.0, 1.0, 80.0}, {"w", 0.0, 1.0, 0.0, 0.2}},
      [](const std::vector<double>& v) {
        const double a = (v[0] - 37) / 100, b = v[1] - 0.6;
        return a * a + 2 * b * b + 0.5 * a * b;
      },
      Budget(400));
  ExtremumSeeking es;
  const Summary s = es.Minimize(plant, {});
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  const std::vector<double> best = BestValues(plant, s);
  EXPECT_NEAR(best[0], 37.0, 3.0);
  EXPECT_NEAR(best[1], 0.6, 0.03);
  EXPECT_LT(s.best_cost, 5e-4);
  RecordProperty("best", std::to_string(best[0]) + "," + std::to_string(best[1]));
  RecordProperty("evaluations", std::to_string(s.evaluations));
  RecordProperty("termination", ToString(s.termination));
}

// A curved valley (bounded Rosenbrock, the conformance suite's): along the floor the normalised
// step is set by the curvature across it, so ES crawls; a gain near the stability limit gets it
// to the end of the valley within 300 evaluations.
TEST(ExtremumSeekingTest, HigherGainReachesTheEndOfACurvedValley) {
  FunctionPlant plant(
      {{"a", -2, 2, 0.0, -1.2}, {"b", -1, 3, 0.0, 1.0}},
      [](const std::vector<double>& v) {
        return std::pow(1.0 - v[0], 2) + 10.0 * std::pow(v[1] - v[0] * v[0], 2);
      },
      Budget(300));
  ExtremumSeeking es;
  es.SetOptions({{"gain", "0.45"}});
  const Summary s = es.Minimize(plant, {});
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_LT(s.best_cost, 0.01) << s.BriefReport();
  RecordProperty("best_cost", std::to_string(s.best_cost));
}

// Online: one cost per "frame" from a plant whose minimum ramps from 30 to 70 (0.1 per frame)
// and then stays; the estimate follows within 3 units (3 % of the box) once it has caught on.
TEST(ExtremumSeekingTest, TracksAMovingOptimumOnline) {
  double target = 30.0;
  FunctionPlant plant(
      {{"u", 0.0, 100.0, 1.0, 30.0}},
      [&](const std::vector<double>& v) { return std::pow((v[0] - target) / 100, 2); },
      Budget(100000));
  ExtremumSeeking es;
  std::vector<double> x = es.Start(plant, {});
  double worst = 0.0;
  for (int frame = 0; frame < 600; ++frame) {
    target = 30.0 + 40.0 * std::min(1.0, frame / 400.0);
    plant.BeginFrame(frame);  // The scene changed: remembered costs are stale.
    const Evaluation e = plant.Evaluate(x);
    x = es.Step(e.cost.value);
    if (frame >= 50) {
      worst = std::max(worst, std::fabs(plant.ToValues(es.core().estimate())[0] - target));
    }
  }
  EXPECT_LT(worst, 3.0);
  RecordProperty("worst_error", std::to_string(worst));
  EXPECT_NEAR(plant.ToValues(es.core().estimate())[0], 70.0, 1.5);
}

// Offline Minimize is a loop of Step over Plant::Evaluate, then one evaluation at the final
// estimate: the same points in the same order as driving Start / Step by hand.
TEST(ExtremumSeekingTest, OfflineIsTheOnlineStateMachine) {
  auto cost = [](const std::vector<double>& v) { return std::pow((v[0] - 37) / 100, 2); };
  FunctionPlant offline({{"u", 0.0, 100.0, 1.0, 80.0}}, cost, Budget(200));
  FunctionPlant online({{"u", 0.0, 100.0, 1.0, 80.0}}, cost, Budget(200));
  ExtremumSeeking a, b;
  MinimizeOptions options;
  options.seed = 7;
  const Summary s = a.Minimize(offline, options);
  ASSERT_EQ(s.termination, TerminationType::kConvergence) << s.message;
  ASSERT_EQ(s.iterations.size(), offline.trace().size());
  std::vector<double> x = b.Start(online, {}, 7);
  for (std::size_t k = 0; k + 1 < s.iterations.size(); ++k) {
    x = b.Step(online.Evaluate(x).cost.value);
  }
  for (std::size_t k = 0; k < online.trace().size(); ++k) {
    ASSERT_EQ(offline.trace()[k].x, online.trace()[k].x) << "sample " << k;
  }
  EXPECT_EQ(offline.trace().back().x, offline.Snap(b.core().estimate()));
}

TEST(ExtremumSeekingTest, DitherBelowOneLatticeStepIsRejected) {
  // blockSize 5..255 odd: one lattice step is 2 / 250 = 0.008 of the box.
  FunctionPlant plant(
      {{"blockSize", 5.0, 255.0, 2.0, 21.0}}, [](const std::vector<double>& v) { return v[0]; },
      Budget(50));
  ExtremumSeeking es;
  es.SetOptions({{"dither", "0.005"}});
  std::string why;
  EXPECT_FALSE(es.IsValid(plant, &why));
  EXPECT_EQ(why,
            "es: dither = 0.005 of the box is below one lattice step of blockSize (0.008); "
            "use dither >= 0.008");
  // Minimize reports it as a FAILURE without evaluating; online Start throws it.
  const Summary s = es.Minimize(plant, {});
  EXPECT_EQ(s.termination, TerminationType::kFailure);
  EXPECT_EQ(s.message, why);
  EXPECT_EQ(s.evaluations, 0);
  EXPECT_THROW(es.Start(plant, {}), InvalidArgument);
  // One lattice step is enough, and auto always is.
  es.SetOptions({{"dither", "0.008"}});
  EXPECT_TRUE(es.IsValid(plant, &why)) << why;
  es.SetOptions({{"dither", "auto"}});
  EXPECT_TRUE(es.IsValid(plant, &why)) << why;
}

TEST(ExtremumSeekingTest, DeterministicForASeed) {
  auto run = [](std::uint64_t seed) {
    FunctionPlant plant(
        {{"u", 0.0, 100.0, 1.0, 80.0}, {"w", 0.0, 1.0, 0.0, 0.2}},
        [](const std::vector<double>& v) {
          return std::pow((v[0] - 37) / 100, 2) + std::pow(v[1] - 0.6, 2);
        },
        Budget(120));
    ExtremumSeeking es;
    MinimizeOptions options;
    options.seed = seed;
    es.Minimize(plant, options);
    std::vector<std::vector<double>> points;
    for (const auto& e : plant.trace()) points.push_back(e.x);
    return points;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));  // The seed draws the dither phases.
}

TEST(ExtremumSeekingTest, BudgetEndIsNoConvergenceWithTheBestKept) {
  FunctionPlant plant(
      {{"x", -1.0, 1.0, 0.0, -0.6}},
      [](const std::vector<double>& v) { return std::pow(v[0] - 0.3, 2); }, Budget(15));
  ExtremumSeeking es;
  const Summary s = es.Minimize(plant, {});
  EXPECT_EQ(s.termination, TerminationType::kNoConvergence);
  EXPECT_TRUE(s.IsSolutionUsable());
  EXPECT_NE(s.message.find("budget"), std::string::npos) << s.message;
  EXPECT_EQ(s.evaluations, 15);
  double lowest = 1e9;
  for (const auto& e : plant.trace()) lowest = std::min(lowest, e.cost.value);
  EXPECT_EQ(s.best_cost, lowest);
  EXPECT_EQ(s.best_x, plant.best()->x);
  EXPECT_EQ(s.best_parameters.at("x"), plant.ToValues(s.best_x)[0]);
  // Memo hits are iterations without a matcher run.
  EXPECT_EQ(static_cast<int>(s.iterations.size()), s.calls);
  EXPECT_GE(s.calls, 15);
  EXPECT_EQ(s.controller, "es");
}

TEST(ExtremumSeekingTest, MaxIterationsEndIsNoConvergence) {
  // A flat cost never moves the estimate far, but a tiny iteration cap ends the run first.
  FunctionPlant plant(
      {{"u", 0.0, 100.0, 1.0, 50.0}},
      [](const std::vector<double>& v) { return std::pow((v[0] - 37) / 100, 2); }, Budget(200));
  ExtremumSeeking es;
  es.SetOptions({{"max_iterations", "12"}});
  const Summary s = es.Minimize(plant, {});
  EXPECT_EQ(s.termination, TerminationType::kNoConvergence);
  EXPECT_NE(s.message.find("max_iterations = 12"), std::string::npos) << s.message;
  EXPECT_EQ(s.iterations.size(), 13u);  // 12 samples and the final estimate.
}

TEST(ExtremumSeekingTest, CallbackStopsAndAborts) {
  auto cost = [](const std::vector<double>& v) { return std::pow(v[0] - 0.3, 2); };
  for (const CallbackReturn answer : {CallbackReturn::kAbort, CallbackReturn::kStopSuccess}) {
    FunctionPlant plant({{"x", -1.0, 1.0, 0.0, -0.6}}, cost, Budget(300));
    ExtremumSeeking es;
    MinimizeOptions options;
    int calls = 0;
    options.callback = [&](const IterationRecord& r) {
      EXPECT_EQ(r.iteration, calls);
      ++calls;
      return r.iteration == 9 ? answer : CallbackReturn::kContinue;
    };
    const Summary s = es.Minimize(plant, options);
    EXPECT_EQ(calls, 10);
    EXPECT_EQ(s.iterations.size(), 10u);
    EXPECT_EQ(s.termination, answer == CallbackReturn::kAbort ? TerminationType::kUserFailure
                                                              : TerminationType::kUserSuccess);
    EXPECT_FALSE(s.best_x.empty());
  }
}

TEST(ExtremumSeekingTest, SetOptionsNamesUnknownKeysAndBadValues) {
  ExtremumSeeking es;
  try {
    es.SetOptions({{"ditherr", "0.1"}});
    FAIL() << "unknown key accepted";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("unknown option 'ditherr'"), std::string::npos) << what;
    EXPECT_NE(what.find("dither, dither_min"), std::string::npos) << what;
  }
  EXPECT_THROW(es.SetOptions({{"gain", "fast"}}), InvalidArgument);
  EXPECT_THROW(es.SetOptions({{"gain", "-1"}}), InvalidArgument);
  try {
    es.SetOptions({{"dither", "0"}});
    ADD_FAILURE() << "dither = 0 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "es option dither = 0; must be in (0, 0.5] of the box, or auto");
  }
  EXPECT_THROW(es.SetOptions({{"normalize", "maybe"}}), InvalidArgument);
  EXPECT_THROW(es.SetOptions({{"frequencies", "0.5,"}}), InvalidArgument);
  EXPECT_THROW(es.SetOptions({{"preset", "fast"}}), InvalidArgument);
  // A failed SetOptions changes nothing.
  EXPECT_EQ(es.options().gain, ExtremumSeeking::Options().gain);

  // The preset goes first; keys given with it override it.
  es.SetOptions({{"preset", "paper"}, {"gain", "0.3"}});
  EXPECT_EQ(es.options().dither, ExtremumSeeking::PaperPreset().dither);
  EXPECT_EQ(es.options().frequencies, std::vector<double>{0.5});
  EXPECT_EQ(es.options().gain, 0.3);
  es.SetOptions({{"frequencies", "0.5,0.33"}});
  EXPECT_EQ(es.options().frequencies, (std::vector<double>{0.5, 0.33}));
}

TEST(ExtremumSeekingTest, FrequenciesMustBeDistinctAndNonResonant) {
  for (int n = 1; n <= 6; ++n) {
    const std::vector<double> f = DefaultEsFrequencies(n);
    ASSERT_EQ(static_cast<int>(f.size()), n);
    EXPECT_GE(ResonanceMargin(f), kMinResonanceMargin) << n;
    EXPECT_LT(ExtremumSeeking::Options().highpass, *std::min_element(f.begin(), f.end()));
  }
  EXPECT_LT(ResonanceMargin({0.3, 0.6}), kMinResonanceMargin);       // 0.6 = 2 * 0.3.
  EXPECT_LT(ResonanceMargin({0.4, 0.4}), kMinResonanceMargin);       // Equal.
  EXPECT_LT(ResonanceMargin({0.2, 0.3, 0.5}), kMinResonanceMargin);  // 0.5 = 0.2 + 0.3.
  EXPECT_LT(ResonanceMargin({0.7, 0.6}), kMinResonanceMargin);       // 2 * 0.7 aliases to 0.6.

  ExtremumSeeking es;
  EXPECT_THROW(es.SetOptions({{"frequencies", "0.3,0.6"}}), InvalidArgument);
  EXPECT_THROW(es.SetOptions({{"frequencies", "1"}}), InvalidArgument);  // Nyquist.
  es.SetOptions({{"frequencies", "0.5,0.33"}});
  FunctionPlant one(
      {{"u", 0.0, 1.0, 0.0, 0.5}}, [](const std::vector<double>& v) { return v[0]; }, Budget(10));
  std::string why;
  EXPECT_FALSE(es.IsValid(one, &why));
  EXPECT_NE(why.find("one per actuator"), std::string::npos) << why;
  es.SetOptions({{"frequencies", "auto"}, {"highpass", "0.6"}});
  EXPECT_FALSE(es.IsValid(one, &why));
  EXPECT_NE(why.find("highpass"), std::string::npos) << why;
}

TEST(ExtremumSeekingTest, OnlineNeedsStartAndFiniteCosts) {
  ExtremumSeeking es;
  EXPECT_THROW(es.Step(1.0), InvalidArgument);
  FunctionPlant plant(
      {{"u", 0.0, 1.0, 0.0, 0.5}}, [](const std::vector<double>& v) { return v[0]; }, Budget(10));
  const std::vector<double> x = es.Start(plant, {});
  ASSERT_EQ(x.size(), 1u);
  EXPECT_GE(x[0], 0.0);
  EXPECT_LE(x[0], 1.0);
  EXPECT_THROW(es.Step(std::nan("")), InvalidArgument);
  EXPECT_THROW(es.Start(plant, {0.5, 0.5}), InvalidArgument);
  EXPECT_THROW(es.Start(plant, {1.5}), InvalidArgument);
}

// The paper's loop on the synthetic scene (its default size, where im(Tq) has the paper's interior
// minimum; smaller renderings of it do not): uniquenessRatio 0..100, p8 entropy of the scene's
// horopter segmentation. From the paper's over-segmenting Tq = 68, preset=paper must reach the
// lowest cost of Tq 10..30 (a window around the minimum, swept for reference) within 1 %, in fewer
// evaluations than a sweep of the box, and report every matcher parameter at the best.
TEST(ExtremumSeekingTest, PaperPresetFindsTheMinimumOfTheSyntheticIoCurve) {
  const StereoPair pair = LoadScene("synthetic");
  ASSERT_TRUE(pair.default_horopter_px.has_value());
  auto make = [&](int budget) {
    auto matcher = MatcherRegistry::Instance().Create("opencv-bm");
    std::vector<Actuator> acts = {Actuator::Parse("uniquenessRatio=0:100", matcher->Spec())};
    MatcherPlant::Options options;
    options.budget.max_evaluations = budget;
    options.horopter =
        Horopter::FromPixels((*pair.default_horopter_px)[0], (*pair.default_horopter_px)[1]);
    return std::make_unique<MatcherPlant>(pair, std::move(matcher),
                                          ParameterSet{{"numDisparities", 64}, {"blockSize", 21}},
                                          std::move(acts), Objective::Parse("p8-entropy"), options);
  };
  auto reference = make(21);
  std::vector<std::vector<double>> window;
  for (int u = 10; u <= 30; ++u) window.push_back({u / 100.0});
  double lowest = 1e9;
  for (const auto& e : reference->EvaluateBatch(window)) lowest = std::min(lowest, e.cost.value);

  auto plant = make(100);
  ExtremumSeeking es;
  es.SetOptions({{"preset", "paper"}});
  MinimizeOptions options;
  options.x0 = {0.68};
  const Summary s = es.Minimize(*plant, options);
  ASSERT_TRUE(s.IsSolutionUsable()) << s.message;
  EXPECT_LE(s.best_cost, lowest * 1.01) << s.BriefReport();
  EXPECT_LT(s.evaluations, 101) << s.BriefReport();
  EXPECT_EQ(s.best_parameters.at("numDisparities"), 64);
  EXPECT_EQ(s.best_parameters.at("blockSize"), 21);
  EXPECT_EQ(s.best_parameters.count("preFilterCap"), 1u);  // Fixed ones at their defaults too.
  EXPECT_EQ(s.best_metrics.count("p8-entropy"), 1u);
  RecordProperty("best_uniqueness_ratio", std::to_string(s.best_parameters.at("uniquenessRatio")));
  RecordProperty("evaluations", std::to_string(s.evaluations));
}

}  // namespace
}  // namespace stereoloop::controllers
