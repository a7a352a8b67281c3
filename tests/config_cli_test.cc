// End-to-end tests of the configuration file on the command line: `tune` writes
// best_config.yaml; `match --config` and `tune --config` read it, flags over the file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "loop_cli_test_util.h"
#include "stereoloop/config.h"
#include "stereoloop/io.h"
#include "test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace stereoloop::testing {
namespace {

constexpr const char* kLoop =
    "--matcher opencv-bm --set numDisparities=32 --set blockSize=11 --set uniquenessRatio=15 "
    "--actuator uniquenessRatio=0:60 --controller es --option preset=paper --budget 10 "
    "--seed 3 --horopter-px 8:30 --no-plot";

class TunedConfig : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    out_ = new fs::path(MakeTempDir("config-tune"));
    result_ = new CommandResult(
        RunCli(std::string("tune ") + kScene + " " + kLoop + " --out " + Quote(*out_)));
  }
  static void TearDownTestSuite() {
    delete out_;
    delete result_;
  }
  static fs::path* out_;
  static CommandResult* result_;
};
fs::path* TunedConfig::out_ = nullptr;
CommandResult* TunedConfig::result_ = nullptr;

TEST_F(TunedConfig, BestConfigHoldsTheWholeRun) {
  ASSERT_EQ(result_->exit_code, 0) << result_->output;
  const RunConfig c = ReadConfig(*out_ / "best_config.yaml");
  const auto result = ReadJson(*out_ / "result.json");
  EXPECT_EQ(c.matcher, "opencv-bm");
  // Every matcher parameter at the best.
  ASSERT_EQ(c.parameters.size(), result["best"].size());
  for (const auto& [name, value] : c.parameters) {
    const auto& j = result["best"][name];
    if (j.is_number()) {
      EXPECT_EQ(value, j.get<double>()) << name;
    }
  }
  ASSERT_EQ(c.actuators.size(), 1u);
  EXPECT_EQ(c.actuators[0].name, "uniquenessRatio");
  EXPECT_EQ(c.actuators[0].lo, 0.0);
  EXPECT_EQ(c.actuators[0].hi, 60.0);
  EXPECT_EQ(c.objective, "p8-entropy");
  // The default objective's measured constraint is written out, so a rerun needs no probe.
  ASSERT_EQ(c.constraints.size(), 1u);
  EXPECT_THAT(c.constraints[0], HasSubstr("voxel-count>="));
  EXPECT_EQ(c.controller, "es");
  EXPECT_EQ(c.controller_options.at("preset"), "paper");
  EXPECT_EQ(c.max_evaluations, 10);
  EXPECT_EQ(c.seed, 3u);
  ASSERT_TRUE(c.horopter_px);
  EXPECT_EQ(c.horopter_px->first, 8.0);
  EXPECT_EQ(c.horopter_px->second, 30.0);
  EXPECT_TRUE(c.camera);  // The synthetic scene has one.
  EXPECT_EQ(c.scene, "synthetic:width=160,height=120");
}

TEST_F(TunedConfig, MatchWithTheConfigGivesTheSameDisparity) {
  ASSERT_EQ(result_->exit_code, 0) << result_->output;
  const fs::path again = MakeTempDir("config-match");
  // No --scene: the config names it, and its horopter.
  const CommandResult m = RunCli("match --config " + Quote(*out_ / "best_config.yaml") +
                                 " --out " + Quote(again));
  ASSERT_EQ(m.exit_code, 0) << m.output;
  EXPECT_EQ(ReadJson(again / "metrics.json")["parameters"],
            ReadJson(*out_ / "result.json")["best"]);
  const cv::Mat a = ReadPfm(*out_ / "disparity.pfm");
  const cv::Mat b = ReadPfm(again / "disparity.pfm");
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(cv::norm(a != b, cv::NORM_L1), 0.0);
}

TEST_F(TunedConfig, TuneWithTheConfigRepeatsTheRun) {
  ASSERT_EQ(result_->exit_code, 0) << result_->output;
  // Starting from the same point (the config holds the best; --set wins over it), the rerun
  // takes every other setting from the file and ends where the first run ended.
  const fs::path again = MakeTempDir("config-retune");
  const CommandResult t = RunCli("tune --config " + Quote(*out_ / "best_config.yaml") +
                                 " --set uniquenessRatio=15 --no-plot --out " + Quote(again));
  ASSERT_EQ(t.exit_code, 0) << t.output;
  const auto first = ReadJson(*out_ / "result.json");
  const auto second = ReadJson(again / "result.json");
  EXPECT_EQ(second["best"], first["best"]);
  EXPECT_EQ(second["cost"], first["cost"]);
  EXPECT_EQ(second["evaluations"], first["evaluations"]);
  EXPECT_EQ(second["constraints"], first["constraints"]);
  EXPECT_EQ(second["controller_options"], first["controller_options"]);
  EXPECT_THAT(second["objective_source"].get<std::string>(), HasSubstr("--config"));
  // And it writes a config equal to the first one.
  EXPECT_TRUE(ReadConfig(again / "best_config.yaml") == ReadConfig(*out_ / "best_config.yaml"));
}

TEST_F(TunedConfig, FlagsWinOverTheConfig) {
  ASSERT_EQ(result_->exit_code, 0) << result_->output;
  const fs::path again = MakeTempDir("config-flags");
  const CommandResult t = RunCli("tune --config " + Quote(*out_ / "best_config.yaml") +
                                 " --budget 4 --controller sweep --option step=20 --no-plot --out " +
                                 Quote(again));
  ASSERT_EQ(t.exit_code, 0) << t.output;
  const auto r = ReadJson(again / "result.json");
  EXPECT_EQ(r["budget"]["max_evaluations"], 4);
  EXPECT_EQ(r["controller"], "sweep");
  // The file's es options (preset=paper) are not given to another controller.
  EXPECT_EQ(r["controller_options"], nlohmann::json({{"step", "20"}}));
}

TEST(ConfigCliTest, BadConfigIsRejectedWithFileKeyAndReason) {
  const fs::path dir = MakeTempDir("config-bad");
  std::ofstream(dir / "typo.yaml") << "matcher: opencv-bm\nbudgte: {max_evaluations: 3}\n";
  const CommandResult r = RunCli(std::string("tune ") + kScene + " --config " +
                                 Quote(dir / "typo.yaml") + " --out " + Quote(dir / "o1"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("typo.yaml"));
  EXPECT_THAT(r.output, HasSubstr("'budgte'"));
  EXPECT_FALSE(fs::exists(dir / "o1"));

  std::ofstream(dir / "value.yaml") << "matcher: opencv-bm\nparameters: {blockSize: 4}\n";
  const CommandResult v = RunCli(std::string("match ") + kScene + " --config " +
                                 Quote(dir / "value.yaml") + " --out " + Quote(dir / "o2"));
  EXPECT_EQ(v.exit_code, 1) << v.output;
  EXPECT_THAT(v.output, HasSubstr("parameters.blockSize"));
  EXPECT_THAT(v.output, HasSubstr("odd"));
}

}  // namespace
}  // namespace stereoloop::testing
