#include "stereoloop/confidence_model.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "stereoloop/error.h"
#include "stereoloop/io.h"

namespace stereoloop {
namespace {

namespace fs = std::filesystem;

ConfidenceModel HandMadeModel() {
  const int n = static_cast<int>(ConfidenceFeatureNames(FeatureInputs::kDisparity).size());
  std::vector<float> tables(static_cast<std::size_t>(n * kFeatureBins), 0.0f);
  // Feature 0 (lr-diff): bins above 4 lower the score by 2.
  for (int b = 4; b < kFeatureBins; ++b) tables[static_cast<std::size_t>(b)] = -2.0f;
  ConfidenceModel::Provenance provenance;
  provenance.command = "hand-made";
  provenance.fit_scenes = {"a", "b"};
  provenance.calibration_scenes = {"c"};
  provenance.seed = 7;
  return ConfidenceModel("bm", FeatureInputs::kDisparity, tables, 0.5f, {-1.6f, 0.0f},
                         {0.2f, 0.9f}, provenance);
}

class ConfidenceModelFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("stereoloop-confidence-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Load(path) must throw IoError naming the file and the training command.
  void ExpectRefused(const fs::path& path, const std::string& why) {
    try {
      ConfidenceModel::Load(path);
      FAIL() << "loaded " << path;
    } catch (const IoError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(path.string()), std::string::npos) << message;
      EXPECT_NE(message.find(kConfidenceTrainCommand), std::string::npos) << message;
      EXPECT_NE(message.find(why), std::string::npos) << message;
    }
  }

  fs::path dir_;
};

TEST(ConfidenceModelTest, ScoresAreBiasPlusTablesAndCalibrationIsAStepFunction) {
  const ConfidenceModel model = HandMadeModel();
  std::vector<int> bins(static_cast<std::size_t>(model.feature_count()), 0);
  EXPECT_FLOAT_EQ(model.Score(bins.data()), 0.5f);
  bins[0] = 5;
  EXPECT_FLOAT_EQ(model.Score(bins.data()), -1.5f);
  EXPECT_FLOAT_EQ(model.Calibrate(-1.5f), 0.2f);
  EXPECT_FLOAT_EQ(model.Calibrate(0.5f), 0.9f);
  EXPECT_FLOAT_EQ(model.Calibrate(-100.0f), 0.2f);  // Below the first step: its probability.
  EXPECT_FLOAT_EQ(model.Calibrate(100.0f), 0.9f);
}

TEST(ConfidenceModelTest, RefusesInconsistentTablesAndCalibrations) {
  EXPECT_THROW(ConfidenceModel("bm", FeatureInputs::kDisparity, {1.0f}, 0.0f, {0.0f}, {0.5f}, {}),
               InvalidArgument);
  const int n = static_cast<int>(ConfidenceFeatureNames(FeatureInputs::kDisparity).size());
  const std::vector<float> tables(static_cast<std::size_t>(n * kFeatureBins), 0.0f);
  EXPECT_THROW(ConfidenceModel("bm", FeatureInputs::kDisparity, tables, 0.0f, {0.0f, 1.0f},
                               {0.9f, 0.1f}, {}),
               InvalidArgument);  // Decreasing probabilities.
}

TEST_F(ConfidenceModelFileTest, SaveLoadRoundTrip) {
  const ConfidenceModel model = HandMadeModel();
  const fs::path path = dir_ / "confidence-bm.yml";
  model.Save(path);
  const ConfidenceModel loaded = ConfidenceModel::Load(path);
  EXPECT_EQ(loaded.family(), "bm");
  EXPECT_EQ(loaded.inputs(), FeatureInputs::kDisparity);
  EXPECT_EQ(loaded.provenance().command, "hand-made");
  EXPECT_EQ(loaded.provenance().fit_scenes, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(loaded.provenance().seed, 7);
  std::vector<int> bins(static_cast<std::size_t>(model.feature_count()), 3);
  for (int b : {0, 4, 31}) {
    bins[0] = b;
    EXPECT_FLOAT_EQ(loaded.Score(bins.data()), model.Score(bins.data()));
    EXPECT_FLOAT_EQ(loaded.Calibrate(loaded.Score(bins.data())),
                    model.Calibrate(model.Score(bins.data())));
  }
}

TEST_F(ConfidenceModelFileTest, MissingTruncatedForeignAndVersionMismatchedFilesAreRefused) {
  ExpectRefused(dir_ / "nothing.yml", "no such file");

  const fs::path good = dir_ / "good.yml";
  HandMadeModel().Save(good);
  const std::string text = ReadTextFile(good);

  const fs::path truncated = dir_ / "truncated.yml";
  WriteTextAtomically(truncated, text.substr(0, text.find("tables:") + 20));
  try {
    ConfidenceModel::Load(truncated);
    FAIL() << "loaded a truncated model";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(kConfidenceTrainCommand), std::string::npos);
  }

  const fs::path foreign = dir_ / "foreign.yml";
  WriteTextAtomically(foreign, "%YAML:1.0\n---\nopencv_ml_boost:\n   format: 3\n");
  ExpectRefused(foreign, "not a confidence model");

  const fs::path other_version = dir_ / "v0.yml";
  std::string old = text;
  const std::string key = "feature_version: " + std::to_string(kConfidenceFeatureVersion);
  old.replace(old.find(key), key.size(), "feature_version: 0");
  WriteTextAtomically(other_version, old);
  ExpectRefused(other_version, "feature version 0");

  const fs::path garbage = dir_ / "garbage.yml";
  WriteTextAtomically(garbage, "\x01\x02 this is not YAML {{{");
  try {
    ConfidenceModel::Load(garbage);
    FAIL() << "loaded garbage";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(garbage.string()), std::string::npos);
  }
}

TEST(ConfidenceModelTest, ModelFileNames) {
  EXPECT_EQ(ConfidenceModelFileName("bm", FeatureInputs::kDisparity), "confidence-bm.yml");
  EXPECT_EQ(ConfidenceModelFileName("bm", FeatureInputs::kDisparityAndCosts),
            "confidence-bm-costs.yml");
}

}  // namespace
}  // namespace stereoloop
