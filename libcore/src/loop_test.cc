#include "stereoloop/loop.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "stereoloop/error.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace stereoloop {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

LoopSpec BmSpec() {
  LoopSpec spec;
  spec.matcher = "opencv-bm";
  spec.parameters = {{"numDisparities", 32}};
  spec.budget.max_evaluations = 6;
  return spec;
}

TEST(PresetTest, BuiltInsAreSortedAndFoundByName) {
  std::vector<std::string> names;
  for (const auto& p : Presets()) names.push_back(p.name);
  EXPECT_THAT(names, ElementsAre("bm-expected-error", "bm-online", "bm-recommended", "p8-voxels",
                                 "paper", "sgbm-expected-error"));
  EXPECT_EQ(FindPreset("paper").controller, "es");
  EXPECT_THAT([] { FindPreset("nosuch"); },
              ::testing::ThrowsMessage<NotFound>(HasSubstr("known: bm-expected-error, bm-online, bm-recommended, p8-voxels")));
}

TEST(PresetTest, RecommendedOnlineOnlyForMatchersWithBatchDecisions) {
  Preset p;
  ASSERT_TRUE(RecommendedOnlinePreset("fast-bm", &p));
  EXPECT_EQ(p.name, "bm-online");
  EXPECT_EQ(p.controller, "frame-search");
  EXPECT_FALSE(RecommendedOnlinePreset("opencv-bm", &p));  // No batch decisions.
  // track with no loop part chosen takes it; tune does not.
  LoopSpec online;
  online.matcher = "fast-bm";
  ASSERT_TRUE(ResolvePreset(&online, LoopMode::kOnline, &p));
  EXPECT_EQ(online.preset, "bm-online");
  LoopSpec offline;
  offline.matcher = "fast-bm";
  ASSERT_TRUE(ResolvePreset(&offline, LoopMode::kOffline, &p));
  EXPECT_EQ(offline.preset, "bm-expected-error");
}

TEST(PresetTest, RecommendedOnlyWhereAStudyBacksOne) {
  Preset p;
  ASSERT_TRUE(RecommendedPreset("fast-bm", &p));
  EXPECT_EQ(p.name, "bm-expected-error");
  ASSERT_TRUE(RecommendedPreset("opencv-sgbm", &p));  // Study 6: 8 of 9 test scenes dominated.
  EXPECT_EQ(p.name, "sgbm-expected-error");
  EXPECT_FALSE(RecommendedPreset("some-plugin-matcher", &p));
}

TEST(PresetTest, AddedPresetsAreFoundAndDuplicatesRefused) {
  Preset mine;
  mine.name = "zz-loop-test";
  mine.controller = "sweep";
  mine.actuators = {"uniquenessRatio=0:20"};
  AddPreset(mine);
  EXPECT_EQ(FindPreset("zz-loop-test").controller, "sweep");
  EXPECT_EQ(Presets().back().name, "zz-loop-test");
  EXPECT_THROW(AddPreset(mine), Error);
  Preset nameless;
  EXPECT_THROW(AddPreset(nameless), Error);
}

TEST(LoopSpecTest, IsValidNamesTheBrokenRule) {
  std::string why;
  LoopSpec spec = BmSpec();
  EXPECT_TRUE(spec.IsValid(&why)) << why;
  spec.budget.max_evaluations = 0;
  EXPECT_FALSE(spec.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("must be >= 1"));
  spec = BmSpec();
  spec.actuators = {"uniquenessRatio=0"};
  EXPECT_FALSE(spec.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("expected NAME or NAME=LO:HI"));
  spec = BmSpec();
  spec.constraints = {"voxel-count>>3"};
  EXPECT_FALSE(spec.IsValid(&why));
  spec = BmSpec();
  spec.penalty_weight = 0.0;
  EXPECT_FALSE(spec.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("must be > 0"));
}

TEST(LoopSpecTest, OfflineWithNoLoopPartChosenTakesTheRecommendedPreset) {
  LoopSpec spec = BmSpec();
  Preset preset;
  bool recommended = false;
  ASSERT_TRUE(ResolvePreset(&spec, LoopMode::kOffline, &preset, &recommended));
  EXPECT_TRUE(recommended);
  EXPECT_EQ(spec.preset, "bm-expected-error");
  // Online (track, AdaptiveMatcher) keeps the built-in loop.
  LoopSpec online = BmSpec();
  EXPECT_FALSE(ResolvePreset(&online, LoopMode::kOnline, &preset));
  // One loop part given: no recommendation.
  LoopSpec one = BmSpec();
  one.actuators = {"uniquenessRatio"};
  EXPECT_FALSE(ResolvePreset(&one, LoopMode::kOffline, &preset, &recommended));
  EXPECT_FALSE(recommended);
  // Named: used, not "recommended".
  LoopSpec named = BmSpec();
  named.preset = "paper";
  ASSERT_TRUE(ResolvePreset(&named, LoopMode::kOnline, &preset, &recommended));
  EXPECT_EQ(preset.controller, "es");
  EXPECT_FALSE(recommended);
}

TEST(LoopSpecTest, ParametersAreDefaultsThenPresetThenGiven) {
  const auto matcher = MatcherRegistry::Instance().Create("opencv-bm");
  LoopSpec spec = BmSpec();
  spec.preset = "bm-recommended";  // Fixes speckleRange=4.
  ParameterSet values = LoopParameters(spec, matcher->Spec());
  EXPECT_EQ(values.at("speckleRange"), 4);
  EXPECT_EQ(values.at("numDisparities"), 32);
  EXPECT_EQ(values.size(), matcher->Spec().Defaults().size());
  spec.parameters["speckleRange"] = 2;  // Given explicitly: wins over the preset.
  EXPECT_EQ(LoopParameters(spec, matcher->Spec()).at("speckleRange"), 2);
  spec.parameters["noSuchParameter"] = 1;
  EXPECT_THROW(LoopParameters(spec, matcher->Spec()), NotFound);
}

TEST(LoopSpecTest, PrepareTakesThePresetsPartsUnderTheGivenOnes) {
  LoopSpec spec = BmSpec();
  spec.preset = "paper";
  spec.controller_options = {"gain=0.5"};
  LoopRequest request = PrepareLoop(spec, LoopMode::kOffline);
  EXPECT_EQ(request.controller_name, "es");
  EXPECT_EQ(request.controller_options.at("preset"), "paper");
  EXPECT_EQ(request.controller_options.at("gain"), "0.5");
  EXPECT_THAT(request.actuators, ElementsAre("uniquenessRatio=0:100"));
  ASSERT_TRUE(request.objective);
  EXPECT_EQ(request.objective->ToString(), "p8-entropy");
  EXPECT_EQ(request.objective_source, "preset paper");
  // Another controller drops the preset's options (they are es's).
  spec.controller = "sweep";
  spec.controller_options.clear();
  EXPECT_TRUE(PrepareLoop(spec, LoopMode::kOffline).controller_options.empty());
}

TEST(LoopSpecTest, OnlineNeedsAControllerWithAnOnlineMode) {
  LoopSpec spec = BmSpec();
  spec.controller = "sweep";
  EXPECT_THAT([&] { PrepareLoop(spec, LoopMode::kOnline); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("no online mode")));
  EXPECT_NO_THROW(PrepareLoop(spec, LoopMode::kOffline));
}

TEST(BuildLoopTest, DefaultObjectiveIsConstrainedByTheStartPointsVoxels) {
  const StereoPair pair = LoadScene("synthetic:width=160,height=120");
  LoopSpec spec = BmSpec();
  spec.actuators = {"uniquenessRatio=0:40"};  // A loop part: the built-in objective.
  Preset preset;
  Loop loop = BuildLoop(spec, LoopMode::kOffline, pair, &preset);
  EXPECT_TRUE(preset.name.empty());
  EXPECT_EQ(loop.controller_name, "es");
  EXPECT_EQ(loop.objective_source, "default");
  ASSERT_TRUE(loop.start_voxel_count);
  ASSERT_EQ(loop.objective.constraints().size(), 1u);
  EXPECT_EQ(loop.objective.constraints()[0].metric, "voxel-count");
  const double half = kDefaultVoxelFraction * *loop.start_voxel_count;
  EXPECT_NEAR(loop.objective.constraints()[0].bound, half, 1e-5 * half);
  EXPECT_THAT(loop.objective_note, HasSubstr("measured at the start point"));
  // The synthetic scene has ground truth: every applicable GT metric is recorded.
  EXPECT_THAT(loop.extra_metrics, ::testing::Contains("gt-bad-2"));
  EXPECT_EQ(loop.plant->ToParameters(loop.plant->DefaultPoint()).at("numDisparities"), 32);
}

TEST(BuildLoopTest, TheRecommendedPresetFixesItsParameters) {
  const StereoPair pair = LoadScene("synthetic:width=160,height=120");
  Preset preset;
  Loop loop = BuildLoop(BmSpec(), LoopMode::kOffline, pair, &preset);
  EXPECT_EQ(preset.name, "bm-expected-error");
  EXPECT_EQ(loop.controller_name, "bayes");
  EXPECT_EQ(loop.actuators.size(), 4u);
  EXPECT_EQ(loop.plant->ToParameters(loop.plant->DefaultPoint()).at("speckleRange"), 4);
}

TEST(BuildLoopTest, ConfigKeysBecomeTheSpec) {
  RunConfig config;
  config.matcher = "opencv-bm";
  config.actuators = {{"uniquenessRatio", 0.0, 30.0}};
  config.controller = "sweep";
  config.controller_options = {{"step", "5"}};
  config.max_evaluations = 9;
  config.seed = 7;
  config.horopter_px = std::make_pair(10.0, 40.0);
  const LoopSpec spec = LoopSpecFromConfig(config);
  EXPECT_THAT(spec.actuators, ElementsAre("uniquenessRatio=0:30"));
  EXPECT_THAT(spec.controller_options, ElementsAre("step=5"));
  EXPECT_EQ(spec.budget.max_evaluations, 9);
  EXPECT_EQ(spec.seed, 7u);
  ASSERT_TRUE(spec.horopter);
  EXPECT_EQ(spec.horopter->dmax_px, 40.0);
  config.horopter_px.reset();
  config.horopter_m = std::make_pair(1.0, 2.0);
  EXPECT_THAT([&] { LoopSpecFromConfig(config); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("needs the camera")));
}

}  // namespace
}  // namespace stereoloop
