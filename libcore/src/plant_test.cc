#include "stereoloop/plant.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <random>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <utility>
#include <vector>

#include "stereoloop/error.h"
#include "stereoloop/evaluation.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/observation.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace stereoloop {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

FunctionPlant Bowl(int budget, double step = 1.0) {
  // (a - 3)^2 + (b + 2)^2 on an integer lattice a in [-10, 10], b in [-10, 10].
  return FunctionPlant(
      {{"a", -10, 10, step, 0}, {"b", -10, 10, step, 0}},
      [](const std::vector<double>& v) { return std::pow(v[0] - 3, 2) + std::pow(v[1] + 2, 2); },
      PlantBudget{budget, 0.0, 0});
}

TEST(FunctionPlantTest, SnapsOntoTheLatticeAndMemoises) {
  FunctionPlant plant = Bowl(10);
  EXPECT_DOUBLE_EQ(plant.LatticeStep(0), 1.0 / 20.0);
  const Evaluation e = plant.Evaluate({0.651, 0.41});  // a = 3.02 -> 3, b = -1.8 -> -2
  EXPECT_DOUBLE_EQ(e.actuators.at("a"), 3.0);
  EXPECT_DOUBLE_EQ(e.actuators.at("b"), -2.0);
  EXPECT_DOUBLE_EQ(e.cost.value, 0.0);
  EXPECT_FALSE(e.cached);
  const Evaluation again = plant.Evaluate({0.649, 0.39});  // same lattice point
  EXPECT_TRUE(again.cached);
  EXPECT_EQ(plant.evaluations(), 1);
  EXPECT_EQ(plant.calls(), 2);
  EXPECT_EQ(again.index, 1);
  ASSERT_NE(plant.best(), nullptr);
  EXPECT_EQ(plant.best()->index, 0);
}

TEST(FunctionPlantTest, EnforcesTheEvaluationBudget) {
  FunctionPlant plant = Bowl(2);
  plant.Evaluate({0.0, 0.0});
  plant.Evaluate({1.0, 1.0});
  EXPECT_TRUE(plant.Exhausted());
  EXPECT_THROW(plant.Evaluate({0.5, 0.5}), BudgetExhausted);
  EXPECT_NO_THROW(plant.Evaluate({0.0, 0.0}));  // memo hits stay free
  EXPECT_THROW(plant.Evaluate({0.5}), InvalidArgument);
  EXPECT_THROW(plant.Evaluate({NAN, 0.5}), InvalidArgument);
}

TEST(FunctionPlantTest, BatchEqualsSerial) {
  std::vector<std::vector<double>> xs;
  for (int i = 0; i < 40; ++i) xs.push_back({(i % 7) / 6.0, (i % 5) / 4.0});
  FunctionPlant serial = Bowl(25);
  std::vector<Evaluation> s;
  for (const auto& x : xs) {
    if (serial.Exhausted()) {
      try {
        s.push_back(serial.Evaluate(x));
      } catch (const BudgetExhausted&) {
        break;
      }
    } else {
      s.push_back(serial.Evaluate(x));
    }
  }
  FunctionPlant batch = Bowl(25);
  const std::vector<Evaluation> b = batch.EvaluateBatch(xs);
  ASSERT_EQ(s.size(), b.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(s[i].x, b[i].x) << i;
    EXPECT_EQ(s[i].cost.value, b[i].cost.value) << i;
    EXPECT_EQ(s[i].cached, b[i].cached) << i;
    EXPECT_EQ(s[i].index, b[i].index) << i;
  }
  EXPECT_EQ(serial.evaluations(), batch.evaluations());
  EXPECT_EQ(batch.best()->index, serial.best()->index);
}

// A store backed by a map, as a checkpoint journal would be (keyed by frame and point).
class MapStore : public MeasurementStore {
 public:
  bool Find(int frame, const std::vector<double>& snapped, PlantMeasurement* m,
            double* seconds) override {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = recorded_.find({frame, snapped});
    if (it == recorded_.end()) return false;
    *m = it->second.first;
    *seconds = it->second.second;
    ++found_;
    return true;
  }
  void Record(int frame, const std::vector<double>& snapped, const PlantMeasurement& m,
              double seconds) override {
    std::lock_guard<std::mutex> lock(mutex_);
    recorded_[{frame, snapped}] = {m, seconds};
  }
  // Keeps the first `n` recorded points only (a run killed after n measurements).
  void KeepFirst(const std::vector<Evaluation>& trace, std::size_t n) {
    std::map<std::pair<int, std::vector<double>>, std::pair<PlantMeasurement, double>> kept;
    for (const Evaluation& e : trace) {
      if (kept.size() == n) break;
      if (!e.cached) kept[{e.frame, e.x}] = recorded_.at({e.frame, e.x});
    }
    recorded_ = std::move(kept);
  }
  std::size_t size() const { return recorded_.size(); }
  int found() const { return found_; }

 private:
  std::mutex mutex_;
  std::map<std::pair<int, std::vector<double>>, std::pair<PlantMeasurement, double>> recorded_;
  int found_ = 0;
};

// A plant served the first measurements of an earlier run from a store measures only the rest,
// and its trace, budget count and best equal the uninterrupted run's: a replayed point counts as
// a measurement, not as a memo hit. Serial and batch evaluation alike.
TEST(FunctionPlantTest, StoreReplaysRecordedMeasurementsExactly) {
  std::vector<std::vector<double>> xs;
  for (int i = 0; i < 40; ++i) xs.push_back({(i % 7) / 6.0, (i % 5) / 4.0});
  for (const bool batch : {false, true}) {
    SCOPED_TRACE(batch ? "EvaluateBatch" : "Evaluate");
    const auto run = [&](FunctionPlant& plant) {
      if (batch) {
        plant.EvaluateBatch(xs);
        return;
      }
      for (const auto& x : xs) {
        if (plant.Exhausted()) break;
        plant.Evaluate(x);
      }
    };
    MapStore store;
    FunctionPlant first = Bowl(25);
    first.set_measurement_store(&store);
    run(first);
    ASSERT_EQ(store.size(), 25u);
    EXPECT_EQ(store.found(), 0);

    store.KeepFirst(first.trace(), 10);
    std::vector<std::vector<double>> kept;
    for (const Evaluation& e : first.trace()) {
      if (!e.cached && kept.size() < 10) kept.push_back(e.x);
    }
    int measured = 0;
    FunctionPlant resumed(
        {{"a", -10, 10, 1.0, 0}, {"b", -10, 10, 1.0, 0}},
        [&](const std::vector<double>& v) {
          ++measured;
          return std::pow(v[0] - 3, 2) + std::pow(v[1] + 2, 2);
        },
        PlantBudget{25, 0.0, 0});
    resumed.set_measurement_store(&store);
    run(resumed);
    EXPECT_EQ(store.found(), 10);
    EXPECT_EQ(measured, 15);
    EXPECT_EQ(store.size(), 25u);
    ASSERT_EQ(resumed.trace().size(), first.trace().size());
    for (std::size_t i = 0; i < first.trace().size(); ++i) {
      const Evaluation& a = first.trace()[i];
      const Evaluation& b = resumed.trace()[i];
      EXPECT_EQ(a.x, b.x) << i;
      EXPECT_EQ(a.cost.value, b.cost.value) << i;
      EXPECT_EQ(a.cached, b.cached) << i;
      // Replayed measurements keep the recorded time; memo hits have none.
      if (a.cached || std::count(kept.begin(), kept.end(), a.x) > 0) {
        EXPECT_EQ(a.seconds, b.seconds) << i;
      }
    }
    EXPECT_EQ(resumed.evaluations(), first.evaluations());
    EXPECT_EQ(resumed.best()->index, first.best()->index);
  }
}

TEST(FunctionPlantTest, NonFiniteCostsBecomeTheDegenerateCost) {
  FunctionPlant plant(
      {{"a", 0, 1, 0, 0.5}}, [](const std::vector<double>&) { return NAN; },
      PlantBudget{5, 0.0, 0});
  const Evaluation e = plant.Evaluate({0.5});
  EXPECT_TRUE(e.cost.degenerate);
  EXPECT_EQ(e.cost.value, Objective::kDegenerateCost);
}

TEST(FunctionPlantTest, NewFrameClearsTheMemo) {
  FunctionPlant plant = Bowl(10);
  plant.Evaluate({0.5, 0.5});
  plant.BeginFrame(1);
  const Evaluation e = plant.Evaluate({0.5, 0.5});
  EXPECT_FALSE(e.cached);
  EXPECT_EQ(e.frame, 1);
  EXPECT_EQ(plant.evaluations(), 2);
}

TEST(FunctionPlantTest, LatticeValuesAreWhatSnapGives) {
  FunctionPlant plant(
      {{"a", 0, 10, 2.5, 0}, {"u", -1, 1, 0, 0}},
      [](const std::vector<double>& v) { return v[0] + v[1]; }, PlantBudget{5, 0.0, 0});
  EXPECT_THAT(plant.LatticeValues(0), ElementsAre(0.0, 0.25, 0.5, 0.75, 1.0));
  EXPECT_TRUE(plant.LatticeValues(1).empty());  // Continuous.
}

// Without a trace a plant keeps nothing per evaluation: no trace, no memo (a repeated point is
// measured again), but the results, counts and best are those of a plant with one.
TEST(FunctionPlantTest, WithoutATraceEveryPointIsMeasuredAndNothingKept) {
  std::vector<std::vector<double>> xs;
  for (int i = 0; i < 12; ++i) xs.push_back({(i % 4) / 3.0, (i % 3) / 2.0});
  xs.push_back(xs.front());  // A repeat.
  FunctionPlant traced = Bowl(100);
  FunctionPlant untraced = Bowl(100);
  untraced.set_keep_trace(false);
  EXPECT_FALSE(untraced.keeps_trace());
  const std::vector<Evaluation> a = traced.EvaluateBatch(xs);
  const std::vector<Evaluation> b = untraced.EvaluateBatch(xs);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].x, b[i].x) << i;
    EXPECT_EQ(a[i].cost.value, b[i].cost.value) << i;
    EXPECT_EQ(a[i].index, b[i].index) << i;
    EXPECT_FALSE(b[i].cached) << i;
  }
  EXPECT_TRUE(a.back().cached);
  EXPECT_EQ(traced.evaluations(), 12);
  EXPECT_EQ(untraced.evaluations(), 13);
  EXPECT_EQ(untraced.calls(), 13);
  EXPECT_TRUE(untraced.trace().empty());
  ASSERT_NE(untraced.best(), nullptr);
  EXPECT_EQ(untraced.best()->index, traced.best()->index);
  EXPECT_EQ(untraced.best()->x, traced.best()->x);
  const Evaluation again = untraced.Evaluate(xs.front());
  EXPECT_FALSE(again.cached);
  EXPECT_EQ(again.index, 13);
  EXPECT_EQ(untraced.evaluations(), 14);
}

class MatcherPlantTest : public ::testing::Test {
 protected:
  void SetUp() override { pair_ = LoadScene("synthetic:width=160,height=120"); }
  MatcherPlant Make(std::vector<std::string> actuators, const std::string& objective,
                    int budget = 50) {
    auto matcher = MatcherRegistry::Instance().Create("opencv-bm");
    std::vector<Actuator> acts;
    for (const auto& a : actuators) acts.push_back(Actuator::Parse(a, matcher->Spec()));
    MatcherPlant::Options options;
    options.budget.max_evaluations = budget;
    options.extra_metrics = {"gt-bad-2"};
    return MatcherPlant(pair_, std::move(matcher), {{"numDisparities", 32}, {"blockSize", 11}},
                        std::move(acts), Objective::Parse(objective), options);
  }
  StereoPair pair_;
};

TEST_F(MatcherPlantTest, SnapsOddAndMultipleOfParameters) {
  MatcherPlant plant = Make({"blockSize=5:21", "numDisparities=16:48"}, "p8-entropy");
  EXPECT_DOUBLE_EQ(plant.LatticeStep(0), 2.0 / 16.0);
  EXPECT_DOUBLE_EQ(plant.LatticeStep(1), 16.0 / 32.0);
  const ParameterSet p = plant.ToParameters({0.3, 0.7});  // 9.8 -> 9 or 11; 38.4 -> 32
  EXPECT_EQ(static_cast<int>(p.at("blockSize")) % 2, 1);
  EXPECT_DOUBLE_EQ(p.at("numDisparities"), 32.0);
  EXPECT_DOUBLE_EQ(p.at("uniquenessRatio"), 15.0);  // fixed default
  const Evaluation e = plant.Evaluate({0.3, 0.7});
  EXPECT_TRUE(e.metrics.count("p8-entropy"));
  EXPECT_TRUE(e.metrics.count("gt-bad-2"));
  EXPECT_FALSE(e.cost.degenerate);
}

TEST_F(MatcherPlantTest, DefaultPointIsTheMatcherDefaults) {
  MatcherPlant plant = Make({"uniquenessRatio=0:60"}, "p8-entropy");
  ASSERT_EQ(plant.DefaultPoint().size(), 1u);
  EXPECT_DOUBLE_EQ(plant.ToParameters(plant.DefaultPoint()).at("uniquenessRatio"), 15.0);
}

TEST_F(MatcherPlantTest, BatchEqualsSerial) {
  std::vector<std::vector<double>> xs;
  for (int i = 0; i <= 10; ++i) xs.push_back({i / 10.0});
  MatcherPlant a = Make({"uniquenessRatio=0:50"}, "p8-entropy");
  MatcherPlant b = Make({"uniquenessRatio=0:50"}, "p8-entropy");
  const auto batch = a.EvaluateBatch(xs);
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const Evaluation s = b.Evaluate(xs[i]);
    EXPECT_EQ(batch[i].cost.value, s.cost.value) << i;
    EXPECT_EQ(batch[i].metrics.at("gt-bad-2").value, s.metrics.at("gt-bad-2").value) << i;
  }
}

// fast-bm's points that share a search are measured in one batch (MeasureBatch): with metrics
// that decompose (one pass for every point), with one that does not (a map per point), and with
// the speckle filter among the actuators (values differ per point), the results equal
// measuring the points one by one.
TEST_F(MatcherPlantTest, FastBmBatchesEqualOneByOne) {
  auto make = [&](std::vector<std::string> actuators, std::vector<std::string> extra) {
    auto matcher = MatcherRegistry::Instance().Create("fast-bm");
    std::vector<Actuator> acts;
    for (const auto& a : actuators) acts.push_back(Actuator::Parse(a, matcher->Spec()));
    MatcherPlant::Options options;
    options.budget.max_evaluations = 1000;
    options.extra_metrics = std::move(extra);
    return std::make_unique<MatcherPlant>(pair_, std::move(matcher),
                                          ParameterSet{{"numDisparities", 32}, {"blockSize", 11}},
                                          std::move(acts), Objective::Parse("density"), options);
  };
  const std::vector<std::string> decomposing = {"gt-bad-2",   "gt-err-2", "gt-density",
                                                "gt-epe",     "gt-d1",    "gt-bad-0.5",
                                                "uniqueness-margin"};
  struct Case {
    std::vector<std::string> actuators;
    std::vector<std::string> metrics;
  };
  const std::vector<Case> cases = {
      {{"uniquenessRatio=0:100", "textureThreshold=0:50"}, decomposing},
      {{"uniquenessRatio=0:100", "textureThreshold=0:50"}, {"gt-bad-2", "p8-entropy"}},
      {{"uniquenessRatio=0:30", "speckleWindowSize=0:100"}, decomposing},
      {{"uniquenessRatio=0:30", "blockSize=5:15"}, decomposing},
  };
  std::mt19937 random(3);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (const Case& c : cases) {
    std::vector<std::vector<double>> xs;
    for (int i = 0; i < 40; ++i) xs.push_back({uniform(random), uniform(random)});
    const auto batched = make(c.actuators, c.metrics);
    const auto single = make(c.actuators, c.metrics);
    const std::vector<Evaluation> got = batched->EvaluateBatch(xs);
    ASSERT_EQ(got.size(), xs.size());
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const Evaluation want = single->Evaluate(xs[i]);
      EXPECT_EQ(got[i].cached, want.cached);
      EXPECT_DOUBLE_EQ(got[i].cost.value, want.cost.value) << c.actuators[1] << " point " << i;
      for (const auto& [name, value] : want.metrics) {
        ASSERT_TRUE(got[i].metrics.count(name)) << name;
        EXPECT_EQ(got[i].metrics.at(name).defined(), value.defined()) << name;
        if (value.defined()) {
          EXPECT_NEAR(got[i].metrics.at(name).value, value.value, 1e-9 * (1 + std::abs(value.value)))
              << c.actuators[1] << " " << name << " point " << i;
        }
      }
    }
  }
}

// A batch measured together (MeasureBatch) hands each finished group to the store at once, and a
// stop request keeps the groups not yet started from starting: a stopped or killed sweep keeps
// what it finished.
TEST_F(MatcherPlantTest, BatchesReachTheStoreAsTheyFinishAndStopBetweenGroups) {
  // Records, and asks the plant to stop at the first one.
  class StoppingStore : public MapStore {
   public:
    explicit StoppingStore(std::atomic<bool>* stop) : stop_(stop) {}
    void Record(int frame, const std::vector<double>& snapped, const PlantMeasurement& m,
                double seconds) override {
      MapStore::Record(frame, snapped, m, seconds);
      stop_->store(true);
    }

   private:
    std::atomic<bool>* stop_;
  };
  auto matcher = MatcherRegistry::Instance().Create("fast-bm");
  std::vector<Actuator> acts = {Actuator::Parse("blockSize=5:41", matcher->Spec()),
                                Actuator::Parse("uniquenessRatio=0:1", matcher->Spec())};
  MatcherPlant::Options options;
  options.budget.max_evaluations = 1000;
  options.budget.threads = 1;
  MatcherPlant plant(pair_, std::move(matcher), {{"numDisparities", 32}}, std::move(acts),
                     Objective::Parse("density"), options);
  std::atomic<bool> stop{false};
  StoppingStore store(&stop);
  plant.set_measurement_store(&store);
  plant.set_stop_flag(&stop);
  std::vector<std::vector<double>> xs;  // 19 blockSizes x 2 uniqueness values: 19 groups of 2.
  for (int b = 0; b < 19; ++b) {
    for (int u = 0; u <= 1; ++u) xs.push_back({b / 18.0, static_cast<double>(u)});
  }
  EXPECT_THROW(plant.EvaluateBatch(xs), Cancelled);
  EXPECT_EQ(store.size(), 2u) << "one thread: the first group finished and was recorded, no "
                                 "other group started";
}

TEST_F(MatcherPlantTest, RejectsBadConfigurations) {
  EXPECT_THROW(Make({"noSuchParameter=0:5"}, "p8-entropy"), NotFound);
  EXPECT_THROW(Make({"uniquenessRatio=9:3"}, "p8-entropy"), InvalidArgument);
  EXPECT_THROW(Make({"uniquenessRatio=5:5"}, "p8-entropy"), InvalidArgument);
  EXPECT_THROW(Make({"uniquenessRatio=0:500"}, "p8-entropy"), InvalidArgument);
  EXPECT_THROW(Make({"uniquenessRatio", "uniquenessRatio=0:9"}, "p8-entropy"), InvalidArgument);
  EXPECT_THROW(Make({"uniquenessRatio=0:x"}, "p8-entropy"), InvalidArgument);
}

// The lattice a controller sees is the ActuatorSpace's, exactly what snapping gives (the generic
// Plant::LatticeValues finds it by snapping samples).
TEST_F(MatcherPlantTest, LatticeValuesAreTheActuatorSpaceLattice) {
  MatcherPlant plant = Make(
      {"blockSize=5:21", "numDisparities=16:48", "preFilterType", "uniquenessRatio"}, "p8-entropy");
  for (int i = 0; i < plant.dimension(); ++i) {
    EXPECT_EQ(plant.LatticeValues(i), plant.Plant::LatticeValues(i)) << plant.ActuatorName(i);
    EXPECT_EQ(plant.LatticeValues(i), plant.space().AxisLattice(i));
  }
  EXPECT_EQ(plant.LatticeValues(0).size(), 9u);
  EXPECT_EQ(plant.space().GridSize(), 9 * 3 * 2 * 101);
}

// A sweep's plant: axes with a step or a single value, only the recorded metrics (an objective
// without terms), a fixed evaluation ROI.
TEST_F(MatcherPlantTest, GridAxesRecordedMetricsAndRoi) {
  auto matcher = MatcherRegistry::Instance().Create("opencv-bm");
  const ParameterSpec& spec = matcher->Spec();
  std::vector<Actuator> axes = {
      ActuatorSpace::Parse("uniquenessRatio=0:30:10", spec, ActuatorForm::kGrid),
      ActuatorSpace::Parse("blockSize=9:9", spec, ActuatorForm::kGrid)};
  MatcherPlant::Options options;
  options.budget.max_evaluations = 10;
  options.extra_metrics = {"density", "gt-bad-2"};
  options.roi = cv::Rect(40, 10, 100, 90);
  const ParameterSet fixed = {{"numDisparities", 32}};
  MatcherPlant plant(pair_, matcher->Clone(), fixed, axes, Objective(), options);
  EXPECT_THAT(plant.metric_names(), ElementsAre("density", "gt-bad-2"));
  EXPECT_THAT(plant.space().AxisValues(0), ElementsAre(0, 10, 20, 30));
  EXPECT_EQ(plant.LatticeStep(1), 1.0);
  const std::vector<double> x = plant.space().ToNormalized({20, 9});
  EXPECT_THAT(x, ElementsAre(2.0 / 3.0, 0.0));
  const Evaluation e = plant.Evaluate({0.6, 0.4});  // 18 snaps to 20; blockSize stays 9.
  EXPECT_EQ(e.actuators.at("uniquenessRatio"), 20.0);
  EXPECT_EQ(e.actuators.at("blockSize"), 9.0);
  EXPECT_EQ(e.cost.value, 0.0);
  EXPECT_TRUE(e.failure.empty());
  // The metrics are those of the matcher's map over the ROI.
  ParameterSet params = spec.Complete(fixed);
  params["uniquenessRatio"] = 20;
  params["blockSize"] = 9;
  Disparity d = matcher->Compute(pair_, params);
  d.roi = options.roi;
  const Observation observation(pair_, std::move(d), std::nullopt,
                                MatchSource{matcher.get(), params});
  const auto expected = EvaluateMetrics(observation, {"density", "gt-bad-2"});
  EXPECT_EQ(e.metrics.at("density").value, expected[0].value.value);
  EXPECT_EQ(e.metrics.at("gt-bad-2").value, expected[1].value.value);
  options.roi = cv::Rect();
  MatcherPlant whole(pair_, matcher->Clone(), fixed, axes, Objective(), options);
  EXPECT_NE(whole.Evaluate({0.6, 0.4}).metrics.at("density").value, e.metrics.at("density").value);
}

TEST(MatcherPlantGroundTruthTest, GroundTruthMetricsNeedGroundTruth) {
  StereoPair pair = LoadScene("synthetic:width=160,height=120");
  pair.ground_truth.reset();
  auto matcher = MatcherRegistry::Instance().Create("opencv-bm");
  std::vector<Actuator> acts{Actuator::Parse("uniquenessRatio=0:50", matcher->Spec())};
  try {
    MatcherPlant plant(pair, std::move(matcher), {{"numDisparities", 32}}, acts,
                       Objective::Parse("gt-bad-2"), {});
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("needs ground truth"));
  }
}

TEST(MatcherPlantSgbmTest, PointsBreakingARuleGetTheDegenerateCost) {
  const StereoPair pair = LoadScene("synthetic:width=160,height=120");
  auto matcher = MatcherRegistry::Instance().Create("opencv-sgbm");
  std::vector<Actuator> acts{Actuator::Parse("P1=0:2000", matcher->Spec())};
  MatcherPlant plant(pair, std::move(matcher), {{"numDisparities", 32}, {"P2", 1000}}, acts,
                     Objective::Parse("p8-entropy"), {});
  const Evaluation bad = plant.Evaluate({0.75});  // P1 = 1500 > P2 = 1000
  EXPECT_TRUE(bad.cost.degenerate);
  EXPECT_EQ(bad.cost.value, Objective::kDegenerateCost);
  EXPECT_THAT(bad.cost.note, HasSubstr("P2"));
  EXPECT_EQ(bad.cost.note, "invalid parameters: " + bad.failure);
  EXPECT_FALSE(bad.metrics.at("p8-entropy").defined());
  const Evaluation good = plant.Evaluate({0.25});  // P1 = 500 < P2
  EXPECT_FALSE(good.cost.degenerate);
  EXPECT_TRUE(good.failure.empty());
}

// A matcher that fails (as OpenCV may) above a uniqueness ratio of 50.
class FailingMatcher : public Matcher {
 public:
  explicit FailingMatcher(std::unique_ptr<Matcher> inner) : inner_(std::move(inner)) {}
  const ParameterSpec& Spec() const override { return inner_->Spec(); }
  Disparity Compute(const StereoPair& pair, const ParameterSet& params) override {
    if (params.at("uniquenessRatio") > 50) throw ComputeError("the matcher failed");
    return inner_->Compute(pair, params);
  }
  std::unique_ptr<Matcher> Clone() const override {
    return std::make_unique<FailingMatcher>(inner_->Clone());
  }

 private:
  std::unique_ptr<Matcher> inner_;
};

TEST(MatcherPlantFailureTest, FailuresEndTheEvaluationUnlessRecorded) {
  const StereoPair pair = LoadScene("synthetic:width=160,height=120");
  const auto matcher =
      std::make_unique<FailingMatcher>(MatcherRegistry::Instance().Create("opencv-bm"));
  const std::vector<Actuator> acts{Actuator::Parse("uniquenessRatio=0:100", matcher->Spec())};
  MatcherPlant::Options options;
  MatcherPlant strict(pair, matcher->Clone(), {{"numDisparities", 32}}, acts,
                      Objective::Parse("density"), options);
  EXPECT_FALSE(strict.Evaluate({0.2}).cost.degenerate);
  EXPECT_THROW(strict.Evaluate({0.8}), ComputeError);
  options.record_failures = true;
  MatcherPlant lenient(pair, matcher->Clone(), {{"numDisparities", 32}}, acts,
                       Objective::Parse("density"), options);
  const std::vector<Evaluation> batch = lenient.EvaluateBatch({{0.2}, {0.8}});
  ASSERT_EQ(batch.size(), 2u);
  EXPECT_TRUE(batch[0].failure.empty());
  EXPECT_EQ(batch[1].failure, "the matcher failed");
  EXPECT_TRUE(batch[1].cost.degenerate);
  EXPECT_EQ(batch[1].cost.note, "failed: the matcher failed");
  EXPECT_FALSE(batch[1].metrics.at("density").defined());
}

TEST(MatcherPlantSgbmTest, StartPointBreakingARuleIsRefused) {
  const StereoPair pair = LoadScene("synthetic:width=160,height=120");
  auto matcher = MatcherRegistry::Instance().Create("opencv-sgbm");
  std::vector<Actuator> acts{Actuator::Parse("uniquenessRatio=0:30", matcher->Spec())};
  // P1 fixed above P2: no actuator value can mend it.
  MatcherPlant plant(pair, std::move(matcher), {{"numDisparities", 32}, {"P1", 900}, {"P2", 800}},
                     acts, Objective::Parse("p8-entropy"), {});
  try {
    plant.CheckStartPoint();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("start point of the search is not a legal parameter set"));
    EXPECT_THAT(e.what(), HasSubstr("P2"));
  }
}

}  // namespace
}  // namespace stereoloop
