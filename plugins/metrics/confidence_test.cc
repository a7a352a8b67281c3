// The learned confidence on real matchers: the shipped models load and predict, the metrics
// agree with their definitions, and the confidence separates right pixels from wrong ones on a
// scene no model was trained on (the synthetic one).
#include <gtest/gtest.h>

#include <memory>
#include <opencv2/core.hpp>

#include "metrics/metric_test_util.h"
#include "stereoloop/confidence_features.h"
#include "stereoloop/confidence_model.h"
#include "stereoloop/matcher.h"
#include "stereoloop/observation.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace stereoloop::metrics {
namespace {

using testing::Evaluate;

const StereoPair& Synthetic() {
  static const StereoPair pair = LoadScene("synthetic");
  return pair;
}

struct MatchedRun {
  std::unique_ptr<Matcher> matcher;
  ParameterSet params;
  std::unique_ptr<Observation> observation;
};

MatchedRun Match(const std::string& matcher_name, ParameterSet params = {}) {
  MatchedRun r;
  r.matcher = MatcherRegistry::Instance().Create(matcher_name);
  r.matcher->SetCostRightView(true);  // fast-bm's cost model, as the loops use it.
  r.params = std::move(params);
  r.observation = std::make_unique<Observation>(
      Synthetic(), r.matcher->Compute(Synthetic(), r.params), std::nullopt,
      MatchSource{r.matcher.get(), r.params});
  return r;
}

TEST(ShippedConfidenceModels, LoadWithTheirProvenance) {
  for (const auto& [family, inputs] :
       {std::pair{"bm", FeatureInputs::kDisparity}, std::pair{"bm", FeatureInputs::kDisparityAndCosts},
        std::pair{"sgbm", FeatureInputs::kDisparity}}) {
    SCOPED_TRACE(ConfidenceModelFileName(family, inputs));
    const auto model = FindConfidenceModel(family, inputs);
    EXPECT_EQ(model->family(), family);
    EXPECT_EQ(model->inputs(), inputs);
    EXPECT_EQ(model->provenance().command.rfind(kConfidenceTrainCommand, 0), 0u)
        << model->provenance().command;
    EXPECT_FALSE(model->provenance().fit_scenes.empty());
    EXPECT_FALSE(model->provenance().calibration_scenes.empty());
    EXPECT_GT(model->provenance().samples, 0);
  }
}

class ConfidenceOnMatchers : public ::testing::TestWithParam<const char*> {};

TEST_P(ConfidenceOnMatchers, MapAndMetricsFollowTheirDefinitions) {
  const MatchedRun r = Match(GetParam(), {{"numDisparities", 64}});
  const Observation& o = *r.observation;
  const ConfidenceMap& c = o.Confidence();
  ASSERT_EQ(c.probability.type(), CV_32FC1);
  ASSERT_EQ(c.probability.size(), Synthetic().size());
  double lo = 0, hi = 0;
  cv::minMaxLoc(c.probability, &lo, &hi);
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  cv::Mat outside;
  cv::bitwise_not(o.ValidMask(), outside);
  const cv::Mat nonzero = c.probability != 0.0f;
  EXPECT_EQ(cv::countNonZero(nonzero & outside), 0) << "confidence off the valid pixels";
  // BM's costs (fast-bm's own, opencv-bm's from its twin fast-bm) select the cost model;
  // opencv-sgbm, which keeps none, the disparity-only one.
  EXPECT_EQ(c.inputs, std::string(GetParam()) == "opencv-sgbm" ? FeatureInputs::kDisparity
                                                               : FeatureInputs::kDisparityAndCosts);

  const double density = Evaluate("density", o).value;
  const double mean = Evaluate("confidence", o).value;
  const double bad = Evaluate("predicted-bad-2", o).value;
  const double err = Evaluate("predicted-err-2", o).value;
  EXPECT_NEAR(err, 100.0 * (1.0 - mean), 1e-6);
  EXPECT_NEAR(bad, 100.0 - density * mean, 1e-6);  // Missing pixels count as bad.
  EXPECT_GE(bad, 100.0 - density);
  // The wrong share of the ROI is the returned share times their error rate.
  EXPECT_NEAR(Evaluate("predicted-wrong-2", o).value, density * err / 100.0, 1e-6);
}

TEST_P(ConfidenceOnMatchers, SeparatesRightPixelsFromWrongOnes) {
  // A small block and no uniqueness test leave plenty of wrong pixels to tell apart.
  const MatchedRun r = Match(GetParam(), {{"numDisparities", 64}, {"blockSize", 5}, {"uniquenessRatio", 0}});
  const Observation& o = *r.observation;
  const cv::Mat& p = o.Confidence().probability;
  const cv::Mat& gt = Synthetic().ground_truth->disparity;
  const cv::Mat& mask = o.GroundTruthMask();
  const cv::Mat& valid = o.ValidMask();
  const cv::Mat& d = o.disparity().value;
  double good_sum = 0, bad_sum = 0;
  long good = 0, bad = 0;
  for (int y = 0; y < p.rows; ++y) {
    for (int x = 0; x < p.cols; ++x) {
      if (!valid.at<uchar>(y, x) || !mask.at<uchar>(y, x)) continue;
      if (std::abs(d.at<float>(y, x) - gt.at<float>(y, x)) <= 2.0f) {
        good_sum += p.at<float>(y, x);
        ++good;
      } else {
        bad_sum += p.at<float>(y, x);
        ++bad;
      }
    }
  }
  ASSERT_GT(good, 1000);
  ASSERT_GT(bad, 100);
  EXPECT_GT(good_sum / good, bad_sum / bad + 0.1)
      << "mean confidence of right pixels " << good_sum / good << ", of wrong ones "
      << bad_sum / bad;
}

INSTANTIATE_TEST_SUITE_P(Matchers, ConfidenceOnMatchers,
                         ::testing::Values("opencv-bm", "fast-bm", "opencv-sgbm"));

// A matcher without a confidence family (a plugin nobody trained a model for).
class UntrainedMatcher : public Matcher {
 public:
  const ParameterSpec& Spec() const override { return spec_; }
  Disparity Compute(const StereoPair& pair, const ParameterSet&) override {
    return testing::ConstantDisparity(pair.size(), 4.0f);
  }
  std::unique_ptr<Matcher> Clone() const override { return std::make_unique<UntrainedMatcher>(); }

 private:
  ParameterSpec spec_;
};

TEST(ConfidenceMetrics, NeedASourceWithAConfidenceFamily) {
  const StereoPair pair = testing::MakePair(cv::Size(32, 16));
  const auto metric = MetricRegistry::Instance().Create("predicted-bad-2");
  std::string why;
  const Observation no_source(pair, testing::ConstantDisparity(pair.size(), 2.0f));
  EXPECT_FALSE(metric->Applicable(no_source, &why));
  EXPECT_NE(why.find("matcher"), std::string::npos) << why;
  UntrainedMatcher untrained;
  const Observation untrained_source(pair, testing::ConstantDisparity(pair.size(), 2.0f),
                                     std::nullopt, MatchSource{&untrained, {}});
  EXPECT_FALSE(metric->Applicable(untrained_source, &why));
  EXPECT_NE(why.find("no confidence model family"), std::string::npos) << why;
}

// Predict (rows of features, four pixels at a time, the per-map block-size looked up once) gives
// the shipped cost model's Calibrate(Score(bins)) of every valid pixel bit for bit, at two
// window sizes.
TEST(ConfidenceModel, PredictEqualsTheScoreOfEveryPixel) {
  const StereoPair pair = LoadScene("synthetic:width=203,height=151,seed=2");
  const auto model = FindConfidenceModel("bm", FeatureInputs::kDisparityAndCosts);
  ASSERT_TRUE(ConfidenceFeatureDefinitions(FeatureInputs::kDisparityAndCosts).back().per_map);
  for (int block : {9, 21}) {
    const auto matcher = MatcherRegistry::Instance().Create("fast-bm");
    matcher->SetCostRightView(true);
    const ParameterSet params = {{"numDisparities", 32}, {"blockSize", block}};
    const Observation o(pair, matcher->Compute(pair, params), std::nullopt,
                        MatchSource{matcher.get(), params});
    const ConfidenceFeatures features(o, FeatureInputs::kDisparityAndCosts);
    const cv::Mat p = model->Predict(features);
    // Every pixel's bins from the streamed rows (which equal Values(x, y): the features test).
    const auto& definitions = features.definitions();
    const int n = features.count();
    cv::Mat bins(p.rows, p.cols * n, CV_32S);
    features.ForEachRow([&](const FeatureRow& row) {
      int* b = bins.ptr<int>(row.y);
      for (int x = 0; x < row.width; ++x) {
        for (int j = 0; j < n; ++j) {
          b[x * n + j] = FeatureBin(definitions[static_cast<std::size_t>(j)],
                                    row.values[static_cast<std::size_t>(j)][x]);
        }
      }
    });
    int checked = 0;
    for (int y = 0; y < p.rows; ++y) {
      for (int x = 0; x < p.cols; ++x) {
        if (!features.valid().at<uchar>(y, x)) {
          EXPECT_EQ(p.at<float>(y, x), 0.0f);
          continue;
        }
        ASSERT_EQ(p.at<float>(y, x), model->Calibrate(model->Score(bins.ptr<int>(y) + x * n)))
            << "(" << x << ", " << y << ") at blockSize " << block;
        ++checked;
      }
    }
    EXPECT_GT(checked, p.rows * p.cols / 4);
  }
}

}  // namespace
}  // namespace stereoloop::metrics
