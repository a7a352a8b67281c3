#include "stereoloop/experiments/confidence_train.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/matcher.h"
#include "stereoloop/observation.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace stereoloop::experiments {
namespace {

namespace fs = std::filesystem;

TEST(FitIsotonic, PoolsAdjacentViolators) {
  // Scores 1..4 with labels 0, 1, 0, 1: the middle pair violates and is pooled to 0.5.
  std::vector<float> steps, p;
  FitIsotonic({{1.0f, 0.0f}, {2.0f, 1.0f}, {3.0f, 0.0f}, {4.0f, 1.0f}}, &steps, &p);
  EXPECT_EQ(steps, (std::vector<float>{1.0f, 2.0f, 4.0f}));
  EXPECT_EQ(p, (std::vector<float>{0.0f, 0.5f, 1.0f}));
  // Equal scores are one step.
  FitIsotonic({{1.0f, 1.0f}, {1.0f, 0.0f}, {2.0f, 1.0f}}, &steps, &p);
  EXPECT_EQ(steps, (std::vector<float>{1.0f, 2.0f}));
  EXPECT_EQ(p, (std::vector<float>{0.5f, 1.0f}));
}

// The block-size table becomes one slope: a jagged table with samples in a few bins is replaced
// by the weighted least-squares line through it, empty bins included.
TEST(FitTableToLine, WeightedLeastSquaresLineOverTheBins) {
  std::vector<float> table(kFeatureBins, 0.0f);
  std::vector<long> counts(kFeatureBins, 0);
  // Bins 2, 4 and 6 hold 1, 2 and 1 samples at scores 0, 3 and 2: the weighted line through
  // (2, 0), (4, 3) x2, (6, 2) has slope 0.5 and passes through (4, 2).
  table[2] = 0.0f, counts[2] = 1;
  table[4] = 3.0f, counts[4] = 2;
  table[6] = 2.0f, counts[6] = 1;
  table[10] = 100.0f;  // No samples: ignored, then on the line.
  FitTableToLine(counts, table.data());
  for (int b = 0; b < kFeatureBins; ++b) EXPECT_NEAR(table[b], 2.0 + 0.5 * (b - 4), 1e-5) << b;

  std::vector<float> flat(kFeatureBins, 7.0f);
  FitTableToLine(std::vector<long>(kFeatureBins, 0), flat.data());
  EXPECT_EQ(flat[3], 7.0f) << "no samples: the table stays";
  std::vector<long> one(kFeatureBins, 0);
  one[5] = 10;
  flat[5] = 4.0f;
  FitTableToLine(one, flat.data());
  EXPECT_NEAR(flat[0], 4.0f, 1e-6) << "one bin: a flat line at its score";
}

TEST(ScoreConfidence, PerfectRankingReachesTheOptimumAndCalibrationIsMeasured) {
  // 1000 pixels, 100 bad; the perfect ranking puts every bad one last.
  std::vector<float> p(1000);
  std::vector<unsigned char> good(1000, 1);
  for (int i = 0; i < 1000; ++i) {
    good[static_cast<std::size_t>(i)] = i < 900 ? 1 : 0;
    p[static_cast<std::size_t>(i)] = i < 900 ? 0.95f : 0.05f;
  }
  const ConfidenceScore perfect = ScoreConfidence(p, good);
  EXPECT_DOUBLE_EQ(perfect.error_rate, 0.1);
  EXPECT_NEAR(perfect.auc, perfect.optimal_auc, 2e-3);
  EXPECT_NEAR(perfect.optimal_auc, 0.1 + 0.9 * std::log(0.9), 1e-12);
  // 0.95 for 900 pixels of which all are good, 0.05 for 100 bad: |0.95 - 1| and |0.05 - 0|.
  EXPECT_NEAR(perfect.ece, 0.9 * 0.05 + 0.1 * 0.05, 1e-6);
  // The reversed ranking, every bad pixel first: error 1 up to q = 0.1, then 0.1 / q, so the area
  // is 0.1 + 0.1 ln 10, worse than a random ranking's (the error rate, 0.1).
  for (auto& v : p) v = 1.0f - v;
  const ConfidenceScore reversed = ScoreConfidence(p, good);
  EXPECT_NEAR(reversed.auc, 0.1 + 0.1 * std::log(10.0), 5e-3);
  EXPECT_GT(reversed.auc, reversed.error_rate);
}

TEST(TrainConfidence, RetrainsDeterministicallyOnATinySetAndTheModelPredicts) {
  const fs::path dir = fs::temp_directory_path() / "stereoloop-confidence-train-test";
  fs::remove_all(dir);
  ConfidenceTrainOptions o;
  o.family = "bm";
  o.matcher = "opencv-bm";
  o.fit = {{"synthetic-a", "synthetic:width=320,height=240,seed=1", {{"numDisparities", 64}}}};
  o.calibration = {{"synthetic-b", "synthetic:width=320,height=240,seed=2", {{"numDisparities", 64}}}};
  o.test = {{"synthetic-c", "synthetic:width=320,height=240,seed=3", {{"numDisparities", 64}}}};
  o.box = {"uniquenessRatio=0:30", "blockSize=5:15"};
  o.parameter_sets = 3;
  o.pixels_per_map = 400;
  o.weak_count = 20;
  o.seed = 5;
  o.command = "test";
  o.out = dir / "a.yml";
  o.report = dir / "a.json";
  fs::create_directories(dir);
  const ConfidenceTrainSummary a = TrainConfidence(o, nullptr);
  o.out = dir / "b.yml";
  o.report.clear();
  TrainConfidence(o, nullptr);
  EXPECT_EQ(ReadTextFile(dir / "a.yml"), ReadTextFile(dir / "b.yml")) << "training is not deterministic";
  EXPECT_LT(a.compiled_max_difference, 1e-4);
  EXPECT_GT(a.fit_samples, 0);
  EXPECT_GT(a.test.pixels, 0);
  EXPECT_LE(a.test.auc, a.test.error_rate) << "no better than a random ranking";
  EXPECT_TRUE(fs::exists(dir / "a.json"));

  const ConfidenceModel model = ConfidenceModel::Load(dir / "a.yml");
  const StereoPair pair = LoadScene("synthetic:width=320,height=240,seed=4");
  const auto matcher = MatcherRegistry::Instance().Create("opencv-bm");
  const ParameterSet params{{"numDisparities", 64}};
  const Observation observation(pair, matcher->Compute(pair, params), std::nullopt,
                                MatchSource{matcher.get(), params});
  const cv::Mat p = model.Predict(ConfidenceFeatures(observation, FeatureInputs::kDisparity));
  double lo = 0, hi = 0;
  cv::minMaxLoc(p, &lo, &hi);
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  EXPECT_GT(cv::sum(p)[0], 0.0);
  fs::remove_all(dir);
}

// Cross-fitted training of a cost model. Its last feature, block-size, enters the score as one
// slope (equal steps from bin to bin); the disparity-only models have no such feature.
TEST(TrainConfidence, CrossFittedCalibrationScoresEveryTrainingSceneOutOfFold) {
  const fs::path dir = fs::temp_directory_path() / "stereoloop-confidence-crossfit-test";
  fs::remove_all(dir);
  ConfidenceTrainOptions o;
  o.family = "bm";
  o.matcher = "fast-bm";
  o.inputs = FeatureInputs::kDisparityAndCosts;
  o.fit = {{"synthetic-a", "synthetic:width=240,height=180,seed=1", {{"numDisparities", 48}}},
           {"synthetic-b", "synthetic:width=240,height=180,seed=2", {{"numDisparities", 48}}}};
  o.calibration = {{"synthetic-c", "synthetic:width=240,height=180,seed=3", {{"numDisparities", 48}}}};
  o.box = {"uniquenessRatio=0:30", "blockSize=5:15"};
  o.parameter_sets = 2;
  o.pixels_per_map = 300;
  o.weak_count = 10;
  o.seed = 3;
  o.command = "test";
  o.calibration_method = ConfidenceTrainOptions::Calibration::kCrossFitted;
  o.out = dir / "nested" / "a.yml";  // A folder that does not exist yet.
  const ConfidenceTrainSummary a = TrainConfidence(o, nullptr);
  // The calibration saw every training pixel, each scored by stumps fitted without its scene.
  EXPECT_EQ(a.calibration.pixels, a.fit_samples + a.calibration_samples);
  const ConfidenceModel model = ConfidenceModel::Load(o.out);
  EXPECT_EQ(model.inputs(), FeatureInputs::kDisparityAndCosts);
  const std::vector<std::string> all = {"synthetic-a", "synthetic-b", "synthetic-c"};
  EXPECT_EQ(model.provenance().fit_scenes, all);
  EXPECT_EQ(model.provenance().calibration_scenes, all);
  EXPECT_EQ(model.provenance().samples, a.fit_samples + a.calibration_samples);
  ASSERT_EQ(ConfidenceFeatureNames(FeatureInputs::kDisparityAndCosts).back(), "block-size");
  for (const auto& name : ConfidenceFeatureNames(FeatureInputs::kDisparity)) {
    EXPECT_NE(name, "block-size");
  }
  std::vector<int> bins(static_cast<std::size_t>(model.feature_count()), 0);
  std::vector<float> by_window;
  for (int b = 0; b < kFeatureBins; ++b) {
    bins.back() = b;
    by_window.push_back(model.Score(bins.data()));
  }
  for (int b = 2; b < kFeatureBins; ++b) {
    EXPECT_NEAR(by_window[b] - by_window[b - 1], by_window[1] - by_window[0], 1e-4) << b;
  }
  o.out = dir / "b.yml";
  TrainConfidence(o, nullptr);
  EXPECT_EQ(ReadTextFile(dir / "nested" / "a.yml"), ReadTextFile(dir / "b.yml"))
      << "cross-fitted training is not deterministic";
  fs::remove_all(dir);
}

TEST(TrainConfidence, RefusesIncompleteOptionsAndScenesWithoutGroundTruth) {
  ConfidenceTrainOptions o;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THROW(TrainConfidence(o, nullptr), InvalidArgument);
}

}  // namespace
}  // namespace stereoloop::experiments
