#include "stereoloop/config.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "stereoloop/error.h"
#include "stereoloop/matcher.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"
#include "test_util.h"

namespace stereoloop {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// A config with every key set, to values other than the defaults.
RunConfig FullConfig() {
  RunConfig c;
  c.matcher = "opencv-bm";
  const auto matcher = MatcherRegistry::Instance().Create("opencv-bm");
  c.parameters = matcher->Spec().Defaults();
  c.parameters["blockSize"] = 13;
  c.parameters["numDisparities"] = 48;
  c.parameters["uniquenessRatio"] = 7;
  c.parameters["preFilterType"] = 0;
  c.actuators = {{"uniquenessRatio", 0.0, 60.0}, {"blockSize", std::nullopt, std::nullopt}};
  c.objective = "0.7*p8-entropy+0.3*density";
  c.constraints = {"voxel-count>=1423"};
  c.penalty_weight = 4.5;
  c.controller = "es";
  c.controller_options = {{"preset", "paper"}};
  c.max_evaluations = 37;
  c.time_limit_seconds = 2.5;
  c.threads = 1;
  c.seed = 12345678901ULL;
  c.horopter_px = std::make_pair(20.0, 60.25);
  c.camera = Camera{512.5, 0.12, 160.0, 120.0, 0.0};
  c.scene = "synthetic:width=160,height=120";
  c.adaptive.mode = AdaptiveConfig::Mode::kFixed;
  c.adaptive.frame_budget_ms = 12.5;
  c.adaptive.metrics = {"density"};
  return c;
}

TEST(ConfigTest, FormatThenParseGivesTheSameConfig) {
  const RunConfig c = FullConfig();
  const std::string text = FormatConfig(c);
  const RunConfig back = ParseConfig(text, "memory");
  EXPECT_TRUE(back == c) << text;
  // Choices are written by label, so the file reads like the CLI's --set.
  EXPECT_THAT(text, HasSubstr("preFilterType: NORMALIZED_RESPONSE"));

  RunConfig metres = c;
  metres.horopter_px.reset();
  metres.horopter_m = std::make_pair(0.7, 1.5);
  EXPECT_TRUE(ParseConfig(FormatConfig(metres), "memory") == metres);
}

TEST(ConfigTest, WriteThenReadFileRoundTrips) {
  const auto dir = testing::MakeTempDir("config");
  const RunConfig c = FullConfig();
  WriteConfig(c, dir / "run.yaml");
  EXPECT_TRUE(ReadConfig(dir / "run.yaml") == c);
}

TEST(ConfigTest, ReadConfigGivesTheSameDisparity) {
  // Write, read, run: the matcher computes exactly what the written parameters give.
  const auto dir = testing::MakeTempDir("config-run");
  const StereoPair pair = LoadScene("synthetic:width=160,height=120");
  RunConfig c;
  c.matcher = "opencv-sgbm";
  auto matcher = MatcherRegistry::Instance().Create(c.matcher);
  c.parameters = matcher->Spec().Defaults();
  c.parameters["blockSize"] = 7;
  c.parameters["P1"] = 100;
  c.parameters["P2"] = 900;
  c.parameters["uniquenessRatio"] = 12;
  WriteConfig(c, dir / "sgbm.yaml");
  const RunConfig back = ReadConfig(dir / "sgbm.yaml");
  const Disparity a = matcher->Compute(pair, c.parameters);
  const Disparity b = MatcherRegistry::Instance().Create(back.matcher)->Compute(pair,
                                                                                 back.parameters);
  ASSERT_EQ(a.value.size(), b.value.size());
  EXPECT_EQ(cv::countNonZero(a.valid != b.valid), 0);
  cv::Mat same_value = (a.value == b.value) | (a.valid == 0);
  EXPECT_EQ(cv::countNonZero(same_value), a.value.total());
}

TEST(ConfigTest, UnknownKeysAreRejectedWithOriginAndKey) {
  EXPECT_THAT(
      [] { ParseConfig("matcher: opencv-bm\ncontroler: es\n", "run.yaml"); },
      ::testing::ThrowsMessage<IoError>(AllOf(HasSubstr("run.yaml"), HasSubstr("'controler'"),
                                              HasSubstr("controller"))));
  EXPECT_THAT([] { ParseConfig("matcher: opencv-bm\nbudget: {max_evals: 3}\n", "run.yaml"); },
              ::testing::ThrowsMessage<IoError>(HasSubstr("'budget.max_evals'")));
  EXPECT_THAT(
      [] { ParseConfig("matcher: opencv-bm\nparameters: {blockSiz: 9}\n", "run.yaml"); },
      ::testing::ThrowsMessage<NotFound>(
          AllOf(HasSubstr("run.yaml"), HasSubstr("parameters.blockSiz"), HasSubstr("blockSize"))));
}

TEST(ConfigTest, BadValuesAreRejectedWithTheReason) {
  EXPECT_THAT([] { ParseConfig("matcher: opencv-bm\nparameters: {blockSize: 4}\n", "a.yaml"); },
              ::testing::ThrowsMessage<InvalidArgument>(
                  AllOf(HasSubstr("a.yaml"), HasSubstr("parameters.blockSize"),
                        HasSubstr("odd"))));
  EXPECT_THAT([] { ParseConfig("matcher: opencv-bm\nbudget: {max_evaluations: 0}\n", "a.yaml"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("budget.max_evaluations")));
  EXPECT_THAT([] { ParseConfig("matcher: opencv-bm\nseed: x\n", "a.yaml"); },
              ::testing::ThrowsMessage<IoError>(HasSubstr("'seed'")));
  EXPECT_THAT([] { ParseConfig("matcher: opencv-bm\nhoropter: {dmin_px: 9, dmax_px: 3}\n", "a"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("horopter")));
  EXPECT_THAT(
      [] {
        ParseConfig("matcher: opencv-bm\nactuators: [{name: uniquenessRatio, lo: 0, hi: 900}]\n",
                    "a");
      },
      ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("actuators.uniquenessRatio")));
  EXPECT_THAT([] { ParseConfig("matcher: opencv-bm\nobjective: p9-entropy\n", "a"); },
              ::testing::ThrowsMessage<NotFound>(HasSubstr("'objective'")));
  EXPECT_THAT(
      [] { ParseConfig("matcher: opencv-bm\ncontroller: es\ncontroller_options: {gian: 1}\n", "a"); },
      ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("controller_options")));
  EXPECT_THAT([] { ParseConfig("matcher: no-such\n", "a"); },
              ::testing::ThrowsMessage<NotFound>(HasSubstr("'matcher'")));
  EXPECT_THAT([] { ParseConfig("version: 2\nmatcher: opencv-bm\n", "a"); },
              ::testing::ThrowsMessage<IoError>(HasSubstr("version")));
  EXPECT_THAT([] { ParseConfig("adaptive: {mode: sometimes}\nmatcher: opencv-bm\n", "a"); },
              ::testing::ThrowsMessage<IoError>(HasSubstr("adaptive.mode")));
  EXPECT_THAT([] { ParseConfig("- a\n- b\n", "a"); }, ::testing::Throws<IoError>());
  EXPECT_THAT([] { ParseConfig("parameters: {blockSize: 5}\n", "a"); },
              ::testing::ThrowsMessage<IoError>(HasSubstr("matcher")));
}

TEST(ConfigTest, RulesBetweenParametersAreChecked) {
  // SGBM needs P2 > P1.
  EXPECT_THAT([] { ParseConfig("matcher: opencv-sgbm\nparameters: {P1: 900, P2: 100}\n", "s"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("P2")));
}

TEST(ConfigTest, MatcherHintParsesParametersOfAFileWithoutMatcher) {
  const RunConfig c = ParseConfig("parameters: {blockSize: 9}\n", "a", "opencv-bm",
                                  /*check=*/false);
  EXPECT_EQ(c.parameters.at("blockSize"), 9);
  EXPECT_TRUE(c.matcher.empty());
}

}  // namespace
}  // namespace stereoloop
