// Degenerate scenes: black, saturated (255), constant mid-grey and textureless (a vertical
// gradient: every row constant) pairs, a textured pair whose disparities all lie outside the
// horopter, and a disparity range wider than the image. Every metric gives a defined value or a
// reason, every objective a finite cost, every controller a finite best cost, and the CLI
// (`match`, `tune` with its default loop and the es/p8 loop, `sweep`) the documented outcome
// (docs/reliability.md, "Degenerate scenes give defined results, never NaN costs").
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "loop_cli_test_util.h"
#include "stereoloop/controller.h"
#include "stereoloop/evaluation.h"
#include "stereoloop/matcher.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/objective.h"
#include "stereoloop/observation.h"
#include "stereoloop/registry.h"
#include "test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace stereoloop::testing {
namespace {

// ---- the scenes ----------------------------------------------------------------------------

constexpr int kWidth = 96, kHeight = 64;
// The search every scene but the wide-range one runs: 16 disparities leave 96 - 15 - 2 * 4 = 73
// columns to match with blockSize 9.
constexpr const char* kSearch = "--set numDisparities=16 --set blockSize=9";
// Beyond the search range (at most 15 px): nothing the matcher finds can lie in it.
constexpr double kFarDminPx = 40.0, kFarDmaxPx = 60.0;

struct SceneCase {
  std::string name;
  cv::Mat left, right;
  // Set for the scene whose disparities all lie outside the horopter.
  std::optional<Horopter> horopter;
  // True when a block matcher (opencv-bm, fast-bm) at the test's default parameters can find no
  // disparity at all (no texture): every metric but density and voxel-count is then undefined.
  // SGBM has no texture threshold and fills such images from its smoothness terms.
  bool textureless = true;
};

cv::Mat Constant(int value) { return cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(value)); }

// Random texture, the right view the left shifted by `shift` px (true disparity `shift`).
std::pair<cv::Mat, cv::Mat> TexturedPair(cv::Size size, int shift) {
  cv::Mat left(size, CV_8UC1);
  cv::RNG rng(7);
  rng.fill(left, cv::RNG::UNIFORM, 0, 256);
  cv::Mat right(size, CV_8UC1, cv::Scalar(0));
  left.colRange(shift, size.width).copyTo(right.colRange(0, size.width - shift));
  left.colRange(0, shift).copyTo(right.colRange(size.width - shift, size.width));
  return {left, right};
}

const std::vector<SceneCase>& Scenes() {
  static const std::vector<SceneCase> scenes = [] {
    std::vector<SceneCase> s;
    s.push_back({"black", Constant(0), Constant(0), std::nullopt, true});
    s.push_back({"saturated", Constant(255), Constant(255), std::nullopt, true});
    s.push_back({"grey", Constant(128), Constant(128), std::nullopt, true});
    cv::Mat gradient(kHeight, kWidth, CV_8UC1);
    for (int y = 0; y < kHeight; ++y) gradient.row(y).setTo(40 + 3 * y);
    s.push_back({"gradient", gradient, gradient.clone(), std::nullopt, true});
    const auto [left, right] = TexturedPair({kWidth, kHeight}, 4);
    s.push_back(
        {"outside-horopter", left, right, Horopter::FromPixels(kFarDminPx, kFarDmaxPx), false});
    return s;
  }();
  return scenes;
}

StereoPair PairOf(const SceneCase& scene) {
  StereoPair pair;
  pair.name = scene.name;
  pair.left = scene.left;
  pair.right = scene.right;
  // A camera, so that voxel-count and the depth-based paths run too.
  Camera camera;
  camera.focal_px = 100.0;
  camera.baseline_m = 0.1;
  camera.cx = kWidth / 2.0;
  camera.cy = kHeight / 2.0;
  pair.camera = camera;
  return pair;
}

// A metric value is either a number that is not NaN (+inf only for p8-entropy, whose value for
// a segmentation without a surrounded pixel it is) or undefined with a reason.
void ExpectDefinedOrReason(const std::string& where, const std::string& metric,
                           const MetricValue& v) {
  if (!v.defined()) {
    EXPECT_FALSE(v.undefined_reason.empty()) << where << " " << metric;
    return;
  }
  EXPECT_FALSE(std::isnan(v.value)) << where << " " << metric << " is NaN without a reason";
  if (metric != "p8-entropy") {
    EXPECT_TRUE(std::isfinite(v.value)) << where << " " << metric << " = " << v.value;
  }
}

// Parameter sets every matcher is run at: the test's defaults, and the loosest decisions (no
// texture threshold, no uniqueness test), under which a constant image is matched everywhere at
// the first disparity of the search and many metrics see ties and zeros.
// Names the matcher's spec does not know are left out, so every registered matcher runs.
std::vector<ParameterSet> ParameterSets(const std::string& matcher, const ParameterSpec& spec) {
  ParameterSet base = {{"numDisparities", 16}, {"blockSize", 9}};
  if (matcher == "opencv-sgbm") base["blockSize"] = 5;
  ParameterSet loose = base;
  loose["uniquenessRatio"] = 0;
  loose["textureThreshold"] = 0;
  std::vector<ParameterSet> sets = {base, loose};
  for (ParameterSet& set : sets) {
    std::erase_if(set, [&](const auto& entry) { return spec.Find(entry.first) == nullptr; });
  }
  return sets;
}

// Every registered matcher (opencv-bm, fast-bm, opencv-sgbm, and any that registers later).
std::vector<std::string> MatcherNames() { return MatcherRegistry::Instance().Names(); }

// ---- the library: metrics, objective, controllers --------------------------------------------

TEST(DegenerateSceneTest, EveryMetricIsANumberOrUndefinedWithAReason) {
  for (const SceneCase& scene : Scenes()) {
    const StereoPair pair = PairOf(scene);
    for (const std::string& name : MatcherNames()) {
      const auto matcher = MatcherRegistry::Instance().Create(name);
      const std::vector<ParameterSet> sets = ParameterSets(name, matcher->Spec());
      // A texture threshold is what leaves a textureless scene without disparities; SGBM has
      // none and fills such images from its smoothness terms.
      const bool texture_test = matcher->Spec().Find("textureThreshold") != nullptr;
      for (std::size_t k = 0; k < sets.size(); ++k) {
        const std::string where = scene.name + " " + name + " set " + std::to_string(k) + ":";
        Disparity disparity = matcher->Compute(pair, sets[k]);
        const Observation observation(pair, std::move(disparity), scene.horopter,
                                      MatchSource{matcher.get(), sets[k]});
        const std::vector<NamedMetricValue> values = EvaluateApplicableMetrics(observation);
        ASSERT_FALSE(values.empty()) << where;
        std::map<std::string, MetricValue> by_name;
        for (const auto& nv : values) {
          ExpectDefinedOrReason(where, nv.name, nv.value);
          by_name[nv.name] = nv.value;
        }
        ASSERT_TRUE(by_name.count("density") && by_name.count("voxel-count")) << where;
        // Counts and shares of the fixed ROI are always defined; zero is a value.
        EXPECT_TRUE(by_name["density"].defined()) << where;
        EXPECT_TRUE(by_name["voxel-count"].defined()) << where;
        if (k == 0 && scene.textureless && texture_test) {
          // No texture, no disparity: the share metrics have no pixel to count over.
          EXPECT_EQ(by_name["density"].value, 0.0) << where;
          EXPECT_EQ(by_name["voxel-count"].value, 0.0) << where;
          for (const char* m : {"lr-consistency", "outlier-fraction", "photometric-error",
                                "photometric-census", "p8", "p8-entropy"}) {
            ASSERT_TRUE(by_name.count(m)) << where << " " << m;
            EXPECT_FALSE(by_name[m].defined()) << where << " " << m << " = " << by_name[m].value;
          }
        }
        if (scene.horopter) {
          // Disparities exist, none in the band: the segmentation is empty.
          EXPECT_GT(by_name["density"].value, 0.0) << where;
          EXPECT_EQ(by_name["voxel-count"].value, 0.0) << where;
          EXPECT_THAT(by_name["p8-entropy"].undefined_reason, HasSubstr("nothing segmented"))
              << where;
          EXPECT_THAT(by_name["p8"].undefined_reason, HasSubstr("nothing segmented")) << where;
        }
      }
    }
  }
}

struct LoopCase {
  std::string controller;
  std::map<std::string, std::string> options;
  std::string objective;
  std::vector<std::string> constraints;
};

// The loops `tune` runs: bm-recommended's objective with NLopt, the paper's p8-entropy with es
// (with the default objective's kind of voxel constraint), and the other controllers on both.
std::vector<LoopCase> Loops() {
  const std::string recommended = "density+2*lr-consistency+2*outlier-fraction";
  std::vector<LoopCase> loops = {
      {"es", {}, "p8-entropy", {"voxel-count>=100"}},
      {"es", {}, recommended, {}},
      {"nlopt:LN_SBPLX", {}, recommended, {}},
      {"nlopt:LN_SBPLX", {}, "p8-entropy", {"voxel-count>=100"}},
      {"sweep", {{"step", "25,10"}}, recommended, {}},
      {"sweep", {{"step", "25,10"}}, "p8-entropy", {}},
      {"ceres-surrogate", {}, recommended, {}},
      {"ceres-surrogate", {}, "p8-entropy", {"voxel-count>=100"}},
      // tune's default controller: its models leave degenerate points out.
      {"bayes", {}, recommended, {}},
      {"bayes", {}, "p8-entropy", {"voxel-count>=100"}},
  };
  return loops;
}

TEST(DegenerateSceneTest, EveryControllerEndsWithFiniteCosts) {
  std::set<std::string> ran;
  for (const SceneCase& scene : Scenes()) {
    const StereoPair pair = PairOf(scene);
    for (const LoopCase& loop : Loops()) {
      if (!ControllerRegistry::Instance().Has(loop.controller)) continue;  // Optional dependency.
      const std::string where = scene.name + " " + loop.controller + " on " + loop.objective + ":";
      const auto matcher = MatcherRegistry::Instance().Create("fast-bm");
      const ParameterSpec& spec = matcher->Spec();
      MatcherPlant::Options options;
      options.budget.max_evaluations = 12;
      options.budget.threads = 1;
      options.horopter = scene.horopter;
      MatcherPlant plant(pair, MatcherRegistry::Instance().Create("fast-bm"),
                         {{"numDisparities", 16}, {"blockSize", 9}},
                         {Actuator::Parse("uniquenessRatio=0:50", spec),
                          Actuator::Parse("textureThreshold=0:20", spec)},
                         Objective::Parse(loop.objective, loop.constraints), options);
      const auto controller = ControllerRegistry::Instance().Create(loop.controller);
      if (!loop.options.empty()) controller->SetOptions(loop.options);
      std::string why;
      ASSERT_TRUE(controller->IsValid(plant, &why)) << where << " " << why;
      const Summary summary = controller->Minimize(plant, MinimizeOptions{});
      ran.insert(loop.controller);
      // A plateau of degenerate costs is a result, not a failure of the controller.
      EXPECT_TRUE(summary.IsSolutionUsable()) << where << " " << summary.BriefReport();
      EXPECT_TRUE(std::isfinite(summary.best_cost)) << where << " " << summary.BriefReport();
      EXPECT_LE(summary.best_cost, Objective::kDegenerateCost) << where;
      ASSERT_FALSE(plant.trace().empty()) << where;
      for (const Evaluation& e : plant.trace()) {
        EXPECT_TRUE(std::isfinite(e.cost.value)) << where << " call " << e.index;
        if (e.cost.degenerate) {
          EXPECT_EQ(e.cost.value, Objective::kDegenerateCost) << where;
          EXPECT_FALSE(e.cost.note.empty()) << where << " call " << e.index;
        }
        for (const auto& [metric, value] : e.metrics) ExpectDefinedOrReason(where, metric, value);
      }
      if (scene.horopter && loop.objective == "p8-entropy") {
        // Nothing is ever in the horopter: every point is degenerate, none is preferred.
        for (const Evaluation& e : plant.trace()) EXPECT_TRUE(e.cost.degenerate) << where;
        EXPECT_EQ(summary.best_cost, Objective::kDegenerateCost) << where;
      }
    }
  }
  // es and sweep are always built; NLopt and Ceres are optional dependencies.
  EXPECT_TRUE(ran.count("es") && ran.count("sweep"));
  std::string names;
  for (const auto& n : ran) names += " " + n;
  std::cout << "controllers run:" << names << "\n";
}

// ---- the CLI: match, tune, sweep on the scenes as image files ----------------------------

struct SceneFiles {
  fs::path dir;
  std::string flags;  // --left/--right and the horopter, if any.
};

SceneFiles WriteScene(const SceneCase& scene, const std::string& tag) {
  SceneFiles files;
  files.dir = MakeTempDir("degenerate-" + scene.name + "-" + tag);
  cv::imwrite((files.dir / "left.png").string(), scene.left);
  cv::imwrite((files.dir / "right.png").string(), scene.right);
  files.flags =
      "--left " + Quote(files.dir / "left.png") + " --right " + Quote(files.dir / "right.png");
  if (scene.horopter) {
    files.flags += " --horopter-px " + std::to_string(static_cast<int>(kFarDminPx)) + ":" +
                   std::to_string(static_cast<int>(kFarDmaxPx));
  }
  return files;
}

// The metric names of `match`'s metrics.json (an undefined one is null there).
std::set<std::string> MetricNames(const nlohmann::json& j) {
  std::set<std::string> names;
  for (const auto& [k, v] : j["metrics"].items()) names.insert(k);
  return names;
}

// A NaN printed as a number (or given as the reason "nan": a metric that computed NaN).
bool MentionsNan(const std::string& text) {
  static const std::regex nan("(^|[^A-Za-z])nan([^A-Za-z]|$)", std::regex::icase);
  return std::regex_search(text, nan);
}

TEST(DegenerateSceneCliTest, MatchReportsEveryMetricAsANumberOrAReason) {
  for (const std::string matcher : {"opencv-bm", "fast-bm"}) {
    // The metrics a textured pair reports: a degenerate pair must report the same ones.
    const SceneCase textured{"textured", TexturedPair({kWidth, kHeight}, 4).first,
                             TexturedPair({kWidth, kHeight}, 4).second, std::nullopt, false};
    const SceneFiles ref = WriteScene(textured, matcher);
    const CommandResult r0 = RunCli("match " + ref.flags + " --matcher " + matcher + " " + kSearch +
                                    " --out " + Quote(ref.dir / "out"));
    ASSERT_EQ(r0.exit_code, 0) << r0.output;
    const std::set<std::string> expected = MetricNames(ReadJson(ref.dir / "out" / "metrics.json"));
    ASSERT_GE(expected.size(), 8u);
    // fast-bm keeps its costs, so "every applicable metric" includes its uniqueness margin.
    EXPECT_EQ(expected.count("uniqueness-margin"), matcher == "fast-bm" ? 1u : 0u);

    for (const SceneCase& scene : Scenes()) {
      const std::string where = scene.name + " " + matcher + ":";
      const SceneFiles files = WriteScene(scene, "match-" + matcher);
      const CommandResult r = RunCli("match " + files.flags + " --matcher " + matcher + " " +
                                     kSearch + " --out " + Quote(files.dir / "out"));
      ASSERT_EQ(r.exit_code, 0) << where << r.output;
      const std::string text = ReadAll(files.dir / "out" / "metrics.json");
      EXPECT_FALSE(MentionsNan(text)) << where << text;
      const auto j = nlohmann::json::parse(text);
      EXPECT_EQ(MetricNames(j), expected) << where << text;
      // A number, or null with the reason in "undefined"; nothing else.
      for (const auto& [name, value] : j["metrics"].items()) {
        if (value.is_null()) {
          ASSERT_TRUE(j["undefined"].contains(name)) << where << name;
          continue;
        }
        ASSERT_TRUE(value.is_number()) << where << name;
        EXPECT_TRUE(std::isfinite(value.get<double>())) << where << name;
        EXPECT_FALSE(j["undefined"].contains(name)) << where << name;
      }
      for (const auto& [name, reason] : j["undefined"].items()) {
        EXPECT_TRUE(j["metrics"][name].is_null()) << where << name;
        ASSERT_TRUE(reason.is_string()) << where << name;
        EXPECT_FALSE(reason.get<std::string>().empty()) << where << name;
      }
      // The report prints each undefined metric with its reason, never a bare "nan".
      EXPECT_FALSE(MentionsNan(r.output)) << where << r.output;
      if (scene.textureless) {
        EXPECT_EQ(j["metrics"]["density"], 0.0) << where;
        EXPECT_TRUE(j["undefined"].contains("p8-entropy")) << where;
      }
      if (scene.horopter) {
        EXPECT_THAT(j["undefined"].value("p8-entropy", ""), HasSubstr("nothing segmented"))
            << where;
        EXPECT_EQ(j["metrics"]["voxel-count"], 0) << where;
      }
    }
  }
}

TEST(DegenerateSceneCliTest, TuneDefaultAndP8LoopsEndWithFiniteCosts) {
  // The default loop (bm-expected-error: bayes on the learned confidence's expected errors) and the
  // paper's loop (es on p8-entropy, voxel-count constraint).
  const std::vector<std::pair<std::string, std::string>> loops = {
      {"default", ""}, {"p8-voxels", "--preset p8-voxels"}};
  for (const SceneCase& scene : Scenes()) {
    for (const auto& [loop, flags] : loops) {
      const std::string where = scene.name + " " + loop + ":";
      const SceneFiles files = WriteScene(scene, "tune-" + loop);
      const fs::path out = files.dir / "out";
      const CommandResult r = RunCli("tune " + files.flags + " --matcher fast-bm " + kSearch + " " +
                                     flags + " --budget 10 --no-plot --out " + Quote(out));
      ASSERT_EQ(r.exit_code, 0) << where << r.output;
      const std::string result_text = ReadAll(out / "result.json");
      EXPECT_FALSE(MentionsNan(result_text)) << where << result_text;
      const auto j = nlohmann::json::parse(result_text);
      ASSERT_TRUE(j["cost"].is_number()) << where << result_text;
      EXPECT_TRUE(std::isfinite(j["cost"].get<double>())) << where;
      const std::string trace_text = ReadAll(out / "trace.csv");
      EXPECT_FALSE(MentionsNan(trace_text)) << where << trace_text;
      const CsvTable trace = ReadCsvTable(out / "trace.csv");
      ASSERT_FALSE(trace.rows.empty()) << where;
      bool all_degenerate = true;
      for (const auto& row : trace.rows) {
        EXPECT_FALSE(row.count("#fields")) << where;
        const double cost = std::stod(row.at("cost"));
        EXPECT_TRUE(std::isfinite(cost)) << where << row.at("cost");
        EXPECT_LE(cost, Objective::kDegenerateCost) << where;
        if (cost == Objective::kDegenerateCost) {
          EXPECT_FALSE(row.at("note").empty()) << where;  // Why the point is degenerate.
        } else {
          all_degenerate = false;
        }
      }
      if (all_degenerate) {
        EXPECT_THAT(r.output, HasSubstr("every point the controller evaluated is degenerate"))
            << where;
      }
      if (scene.horopter && loop == "p8-voxels") {
        // Nothing can enter the horopter: every point is degenerate and tune says so.
        EXPECT_TRUE(all_degenerate) << where << trace_text;
        EXPECT_THAT(r.output, HasSubstr("every point the controller evaluated is degenerate"));
      }
    }
  }
}

TEST(DegenerateSceneCliTest, SweepMarksUndefinedPointsInTheStatusColumn) {
  for (const SceneCase& scene : Scenes()) {
    const std::string where = scene.name + ":";
    const SceneFiles files = WriteScene(scene, "sweep");
    const fs::path out = files.dir / "out";
    const CommandResult r = RunCli("sweep " + files.flags + " --matcher fast-bm " + kSearch +
                                   " --actuator uniquenessRatio=0:30:15 --actuator "
                                   "textureThreshold=0:10:10 --threads 1 --no-plot --out " +
                                   Quote(out));
    ASSERT_EQ(r.exit_code, 0) << where << r.output;
    const std::string text = ReadAll(out / "sweep.csv");
    EXPECT_FALSE(MentionsNan(text)) << where << text;
    const CsvTable table = ReadCsvTable(out / "sweep.csv");
    ASSERT_EQ(table.rows.size(), 6u) << where;
    const std::vector<std::string> metrics(table.header.begin() + 2, table.header.end() - 1);
    ASSERT_GE(metrics.size(), 8u) << where;
    int undefined_rows = 0;
    for (const auto& row : table.rows) {
      EXPECT_FALSE(row.count("#fields")) << where;
      const std::string& status = row.at("status");
      std::vector<std::string> empty;
      for (const auto& m : metrics) {
        if (row.at(m).empty()) {
          empty.push_back(m);
        } else {
          EXPECT_TRUE(std::isfinite(std::stod(row.at(m)))) << where << m;
        }
      }
      if (empty.empty()) {
        EXPECT_EQ(status, "ok") << where;
        continue;
      }
      ++undefined_rows;
      ASSERT_EQ(status.rfind("undefined: ", 0), 0u) << where << status;
      // Each empty cell is named in the status, with its reason in parentheses.
      for (const auto& m : empty) EXPECT_THAT(status, HasSubstr(m + " (")) << where;
    }
    // Each of these scenes has metrics without a pixel to count over at some point.
    EXPECT_GT(undefined_rows, 0) << where << text;
    const auto j = ReadJson(out / "sweep.json");
    EXPECT_EQ(j["failed_points"], 0) << where;
    // The best point per metric is a number or null, never NaN.
    for (const auto& [name, best] : j["best"].items()) {
      if (best.is_null()) continue;
      EXPECT_TRUE(std::isfinite(best["value"].get<double>())) << where << name;
    }
  }
}

// numDisparities 128 on a 64 px wide image: refused before anything runs by match and tune
// (exit 1, naming the parameter and the width it needs); a sweep records the wide points as
// error rows and goes on.
TEST(DegenerateSceneCliTest, DisparityRangeWiderThanTheImage) {
  const auto [left, right] = TexturedPair({64, 48}, 4);
  const SceneCase scene{"wide-range", left, right, std::nullopt, false};
  const SceneFiles files = WriteScene(scene, "wide");
  const std::string wide = " --set numDisparities=128 --set blockSize=9";

  const CommandResult m = RunCli("match " + files.flags + " --matcher fast-bm" + wide + " --out " +
                                 Quote(files.dir / "match"));
  EXPECT_EQ(m.exit_code, 1) << m.output;
  EXPECT_THAT(m.output, HasSubstr("numDisparities"));
  EXPECT_THAT(m.output, HasSubstr("width"));
  EXPECT_FALSE(fs::exists(files.dir / "match" / "metrics.json"));

  for (const std::string loop : {"", " --preset p8-voxels"}) {
    const fs::path out = files.dir / ("tune" + std::to_string(loop.size()));
    const CommandResult t = RunCli("tune " + files.flags + " --matcher fast-bm" + wide + loop +
                                   " --budget 5 --no-plot --out " + Quote(out));
    EXPECT_EQ(t.exit_code, 1) << loop << t.output;
    EXPECT_THAT(t.output, HasSubstr("numDisparities")) << loop;
    EXPECT_THAT(t.output, HasSubstr("width")) << loop;
    EXPECT_FALSE(fs::exists(out / "result.json")) << loop;
  }

  const fs::path out = files.dir / "sweep";
  const CommandResult s = RunCli("sweep " + files.flags +
                                 " --matcher fast-bm --set blockSize=9 "
                                 "--actuator numDisparities=16:128:16 --threads 1 --no-plot "
                                 "--out " +
                                 Quote(out));
  ASSERT_EQ(s.exit_code, 0) << s.output;
  const CsvTable table = ReadCsvTable(out / "sweep.csv");
  ASSERT_EQ(table.rows.size(), 8u);
  int errors = 0;
  for (const auto& row : table.rows) {
    const std::string& status = row.at("status");
    const int nd = std::stoi(row.at("numDisparities"));
    // 64 - (nd - 1) - 2 * 4 columns are left to match: none from numDisparities 64 on.
    const bool fits = 64 - (nd - 1) - 8 > 0;
    if (fits) {
      EXPECT_NE(status.rfind("error", 0), 0u) << nd << " " << status;
      continue;
    }
    ++errors;
    EXPECT_EQ(status.rfind("error: ", 0), 0u) << nd << " " << status;
    EXPECT_THAT(status, HasSubstr("numDisparities")) << nd;
    for (const auto& name : table.header) {
      if (name != "numDisparities" && name != "status") {
        EXPECT_EQ(row.at(name), "") << nd << name;
      }
    }
  }
  EXPECT_EQ(errors, 5);  // 64, 80, 96, 112, 128.
  EXPECT_EQ(ReadJson(out / "sweep.json")["failed_points"], errors);
}

}  // namespace
}  // namespace stereoloop::testing
