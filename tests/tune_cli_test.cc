// End-to-end tests of `stereoloop tune`: the files it writes, what they hold, and its errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <string>

#include "loop_cli_test_util.h"
#include "stereoloop/controller.h"
#include "stereoloop/matcher.h"
#include "stereoloop/registry.h"
#include "test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace stereoloop::testing {
namespace {

// Small enough that one match takes a few milliseconds; the synthetic scene has exact GT and a
// camera at any size.
constexpr const char* kSgbm =
    "--matcher opencv-sgbm --set numDisparities=32 --set blockSize=5 --set P1=200 --set P2=800";

CommandResult Tune(const std::string& args, const fs::path& out) {
  return RunCli(std::string("tune ") + kScene + " " + args + " --out " + Quote(out));
}

std::vector<std::string> ParameterNames(const std::string& matcher) {
  std::vector<std::string> names;
  for (const auto& p : MatcherRegistry::Instance().Create(matcher)->Spec().parameters()) {
    names.push_back(p.name);
  }
  return names;
}

// The run every test of the files below shares (a tune costs about a second): the built-in
// defaults (preset p8-voxels: es on uniquenessRatio, p8-entropy with a voxel-count constraint),
// which tune uses for matchers without a recommended preset.
class TuneBmRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    out_ = new fs::path(MakeTempDir("tune-bm"));
    result_ = new CommandResult(Tune(std::string(kBm) + " --preset p8-voxels --budget 12", *out_));
  }
  static void TearDownTestSuite() {
    delete out_;
    delete result_;
  }
  static fs::path* out_;
  static CommandResult* result_;
};
fs::path* TuneBmRun::out_ = nullptr;
CommandResult* TuneBmRun::result_ = nullptr;

TEST_F(TuneBmRun, WritesEveryFile) {
  ASSERT_EQ(result_->exit_code, 0) << result_->output;
  for (const char* name :
       {"result.json", "trace.csv", "convergence.png", "best_opencv.yaml", "best_ros2.yaml",
        "disparity.pfm", "disparity.png", "disparity_color.png", "segmentation.png", "cloud.ply",
        "metrics.json"}) {
    EXPECT_TRUE(fs::exists(*out_ / name)) << name << "\n" << result_->output;
  }
  // The report: the summary line, the best point and the metrics at it.
  EXPECT_THAT(result_->output, HasSubstr("es: "));
  EXPECT_THAT(result_->output, HasSubstr("best:       uniquenessRatio="));
  EXPECT_THAT(result_->output, HasSubstr("gt-bad-2="));
}

TEST_F(TuneBmRun, ResultHasEveryKeyAndEveryParameter) {
  ASSERT_EQ(result_->exit_code, 0) << result_->output;
  const auto r = ReadJson(*out_ / "result.json");
  for (const char* key : {"controller", "best", "cost", "metrics", "evaluations", "wall_seconds",
                          "termination", "message", "objective", "constraints", "actuators",
                          "scene", "matcher", "seed", "iterations", "calls"}) {
    EXPECT_TRUE(r.contains(key)) << key;
  }
  EXPECT_EQ(r["controller"], "es");  // The built-in default.
  EXPECT_EQ(r["matcher"], "opencv-bm");
  EXPECT_EQ(r["actuators"].size(), 1u);
  EXPECT_EQ(r["actuators"][0]["name"], "uniquenessRatio");  // The built-in default.
  const std::set<std::string> terminations = {"CONVERGENCE", "NO_CONVERGENCE", "USER_SUCCESS"};
  EXPECT_TRUE(terminations.count(r["termination"].get<std::string>())) << r["termination"];

  // Every parameter of the matcher, the fixed ones with the values given.
  for (const auto& name : ParameterNames("opencv-bm")) {
    EXPECT_TRUE(r["best"].contains(name)) << name;
  }
  EXPECT_EQ(r["best"].size(), ParameterNames("opencv-bm").size());
  EXPECT_EQ(r["best"]["numDisparities"], 32);
  EXPECT_EQ(r["best"]["blockSize"], 11);
  const int u = r["best"]["uniquenessRatio"].get<int>();
  EXPECT_GE(u, 0);
  EXPECT_LE(u, 100);

  // The budget holds; the GT metrics are measured beside the objective's.
  EXPECT_GE(r["evaluations"].get<int>(), 1);
  EXPECT_LE(r["evaluations"].get<int>(), 12);
  EXPECT_GE(r["calls"].get<int>(), r["evaluations"].get<int>());
  EXPECT_TRUE(r["metrics"]["p8-entropy"].is_number());
  EXPECT_TRUE(r["metrics"]["voxel-count"].is_number());
  EXPECT_TRUE(r["metrics"]["gt-bad-2"].is_number());
  EXPECT_TRUE(std::isfinite(r["cost"].get<double>()));
  EXPECT_LT(r["cost"].get<double>(), 1e3);  // Not the degenerate cost.

  // The default objective: p8-entropy with voxel-count >= half the start point's count.
  EXPECT_EQ(r["objective"], "p8-entropy");
  EXPECT_EQ(r["objective_source"], "default");
  ASSERT_EQ(r["constraints"].size(), 1u);
  EXPECT_THAT(r["constraints"][0].get<std::string>(), HasSubstr("voxel-count>="));
  const double start_voxels = r["start_voxel_count"].get<double>();
  EXPECT_GT(start_voxels, 0.0);
  EXPECT_EQ(r["constraints"][0].get<std::string>(),
            "voxel-count>=" + std::to_string(static_cast<long long>(start_voxels / 2)) +
                (std::fmod(start_voxels, 2.0) != 0.0 ? ".5" : ""));
  EXPECT_THAT(r["objective_note"].get<std::string>(), HasSubstr("half the voxel count"));

  // The match outputs are at the best parameters.
  const auto m = ReadJson(*out_ / "metrics.json");
  EXPECT_EQ(m["parameters"], r["best"]);
}

TEST_F(TuneBmRun, TraceHasOneRowPerCall) {
  ASSERT_EQ(result_->exit_code, 0) << result_->output;
  const auto r = ReadJson(*out_ / "result.json");
  const CsvTable trace = ReadCsvTable(*out_ / "trace.csv");
  for (const char* column : {"index", "frame", "uniquenessRatio", "p8-entropy", "voxel-count",
                             "gt-bad-2", "cost", "cached", "seconds"}) {
    EXPECT_THAT(trace.header, ::testing::Contains(std::string(column))) << column;
  }
  ASSERT_EQ(static_cast<int>(trace.rows.size()), r["calls"].get<int>());
  int measured = 0;
  double best = 1e300;
  for (std::size_t i = 0; i < trace.rows.size(); ++i) {
    const auto& row = trace.rows[i];
    EXPECT_EQ(row.count("#fields"), 0u) << "row " << i << " has a wrong field count";
    EXPECT_EQ(row.at("index"), std::to_string(i));
    if (row.at("cached") == "0") ++measured;
    best = std::min(best, std::stod(row.at("cost")));
  }
  EXPECT_EQ(measured, r["evaluations"].get<int>());
  // trace.csv holds 12 significant digits.
  EXPECT_NEAR(best, r["cost"].get<double>(), 1e-11 * std::max(1.0, std::abs(best)));
}

TEST_F(TuneBmRun, OpenCvYamlLoadsBackToTheBestParameters) {
  ASSERT_EQ(result_->exit_code, 0) << result_->output;
  const auto best = ReadJson(*out_ / "result.json")["best"];
  const cv::Ptr<cv::StereoBM> bm =
      cv::Algorithm::load<cv::StereoBM>((*out_ / "best_opencv.yaml").string());
  ASSERT_FALSE(bm.empty());
  EXPECT_EQ(bm->getMinDisparity(), best["minDisparity"].get<int>());
  EXPECT_EQ(bm->getNumDisparities(), best["numDisparities"].get<int>());
  EXPECT_EQ(bm->getBlockSize(), best["blockSize"].get<int>());
  EXPECT_EQ(bm->getSpeckleWindowSize(), best["speckleWindowSize"].get<int>());
  EXPECT_EQ(bm->getSpeckleRange(), best["speckleRange"].get<int>());
  EXPECT_EQ(bm->getDisp12MaxDiff(), best["disp12MaxDiff"].get<int>());
  EXPECT_EQ(bm->getPreFilterType(), best["preFilterType"].get<int>());
  EXPECT_EQ(bm->getPreFilterSize(), best["preFilterSize"].get<int>());
  EXPECT_EQ(bm->getPreFilterCap(), best["preFilterCap"].get<int>());
  EXPECT_EQ(bm->getTextureThreshold(), best["textureThreshold"].get<int>());
  EXPECT_EQ(bm->getUniquenessRatio(), best["uniquenessRatio"].get<int>());

  // And `match --config` reads it to the same parameters.
  const fs::path again = MakeTempDir("tune-config");
  const CommandResult m = RunCli(std::string("match ") + kScene + " --config " +
                                 Quote(*out_ / "best_opencv.yaml") + " --out " + Quote(again));
  ASSERT_EQ(m.exit_code, 0) << m.output;
  EXPECT_EQ(ReadJson(again / "metrics.json")["parameters"], best);
}

TEST_F(TuneBmRun, Ros2YamlHasTheNodesNamesAndTypes) {
  ASSERT_EQ(result_->exit_code, 0) << result_->output;
  const auto best = ReadJson(*out_ / "result.json")["best"];
  const YAML::Node root = YAML::LoadFile((*out_ / "best_ros2.yaml").string());
  const YAML::Node p = root["disparity_node"]["ros__parameters"];
  ASSERT_TRUE(p.IsMap());
  // A double must be written as one (ROS 2 refuses 15 for a parameter declared double).
  ASSERT_TRUE(p["uniqueness_ratio"]);
  EXPECT_THAT(p["uniqueness_ratio"].Scalar(), HasSubstr("."));
  EXPECT_EQ(p["uniqueness_ratio"].as<double>(), best["uniquenessRatio"].get<double>());
  EXPECT_EQ(p["stereo_algorithm"].Scalar(), "0");
  EXPECT_EQ(p["correlation_window_size"].Scalar(), "11");
  EXPECT_EQ(p["disparity_range"].Scalar(), "32");
  EXPECT_EQ(p["texture_threshold"].as<int>(), best["textureThreshold"].get<int>());
  for (const char* integer :
       {"prefilter_size", "prefilter_cap", "min_disparity", "speckle_size", "speckle_range"}) {
    ASSERT_TRUE(p[integer]) << integer;
    EXPECT_EQ(p[integer].Scalar().find('.'), std::string::npos) << integer;
  }
}

TEST(TuneCliTest, SgbmExportsRoundTrip) {
  const fs::path out = MakeTempDir("tune-sgbm");
  const CommandResult r = Tune(std::string(kSgbm) +
                                   " --actuator uniquenessRatio=0:30 --actuator P1=100:400 "
                                   "--controller es --budget 8 --no-plot",
                               out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto best = ReadJson(out / "result.json")["best"];
  EXPECT_EQ(best.size(), ParameterNames("opencv-sgbm").size());
  const cv::Ptr<cv::StereoSGBM> sgbm =
      cv::Algorithm::load<cv::StereoSGBM>((out / "best_opencv.yaml").string());
  ASSERT_FALSE(sgbm.empty());
  EXPECT_EQ(sgbm->getMinDisparity(), best["minDisparity"].get<int>());
  EXPECT_EQ(sgbm->getNumDisparities(), best["numDisparities"].get<int>());
  EXPECT_EQ(sgbm->getBlockSize(), best["blockSize"].get<int>());
  EXPECT_EQ(sgbm->getSpeckleWindowSize(), best["speckleWindowSize"].get<int>());
  EXPECT_EQ(sgbm->getSpeckleRange(), best["speckleRange"].get<int>());
  EXPECT_EQ(sgbm->getDisp12MaxDiff(), best["disp12MaxDiff"].get<int>());
  EXPECT_EQ(sgbm->getPreFilterCap(), best["preFilterCap"].get<int>());
  EXPECT_EQ(sgbm->getUniquenessRatio(), best["uniquenessRatio"].get<int>());
  EXPECT_EQ(sgbm->getP1(), best["P1"].get<int>());
  EXPECT_EQ(sgbm->getP2(), best["P2"].get<int>());
  EXPECT_EQ(sgbm->getMode(), best["mode"].get<int>());

  const YAML::Node p =
      YAML::LoadFile((out / "best_ros2.yaml").string())["disparity_node"]["ros__parameters"];
  EXPECT_EQ(p["stereo_algorithm"].Scalar(), "1");
  for (const char* real : {"uniqueness_ratio", "P1", "P2"}) {
    ASSERT_TRUE(p[real]) << real;
    EXPECT_THAT(p[real].Scalar(), HasSubstr(".")) << real;
  }
  EXPECT_EQ(p["P1"].as<double>(), best["P1"].get<double>());
  EXPECT_EQ(p["full_dp"].Scalar(), "false");  // MODE_SGBM.
}

TEST(TuneCliTest, SameSeedSameResult) {
  const fs::path a = MakeTempDir("tune-seed-a");
  const fs::path b = MakeTempDir("tune-seed-b");
  const std::string args = std::string(kBm) + " --budget 10 --seed 7 --no-plot";
  ASSERT_EQ(Tune(args, a).exit_code, 0);
  ASSERT_EQ(Tune(args, b).exit_code, 0);
  const auto ra = ReadJson(a / "result.json");
  const auto rb = ReadJson(b / "result.json");
  EXPECT_EQ(ra["best"], rb["best"]);
  EXPECT_EQ(ra["cost"], rb["cost"]);
  EXPECT_EQ(ra["evaluations"], rb["evaluations"]);
  EXPECT_FALSE(fs::exists(a / "convergence.png"));
}

TEST(TuneCliTest, ExplicitObjectiveAndPreset) {
  // A ground-truth objective (the oracle of the experiments) with a constraint.
  const fs::path out = MakeTempDir("tune-gt");
  CommandResult r = Tune(std::string(kBm) +
                             " --objective 0.5*gt-bad-2+0.5*p8-entropy --constraint 'density>=10' "
                             "--budget 6 --no-plot",
                         out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto j = ReadJson(out / "result.json");
  EXPECT_EQ(j["objective"], "0.5*gt-bad-2+0.5*p8-entropy");
  EXPECT_EQ(j["objective_source"], "--objective");
  EXPECT_EQ(j["constraints"], nlohmann::json::array({"density>=10"}));
  EXPECT_FALSE(j.contains("objective_note"));

  // The paper's set-up under one word; an explicit flag wins over the preset's.
  const fs::path paper = MakeTempDir("tune-paper");
  r = Tune(std::string(kBm) + " --preset paper --budget 6 --no-plot", paper);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  j = ReadJson(paper / "result.json");
  EXPECT_EQ(j["controller"], "es");
  EXPECT_EQ(j["controller_options"]["preset"], "paper");
  EXPECT_EQ(j["objective"], "p8-entropy");
  EXPECT_EQ(j["constraints"].size(), 0u);
  EXPECT_EQ(j["actuators"][0]["hi"], 100);
  r = Tune(std::string(kBm) +
               " --preset paper --actuator uniquenessRatio=5:40 --option gain=0.3 "
               "--budget 4 --no-plot",
           paper);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  j = ReadJson(paper / "result.json");
  EXPECT_EQ(j["actuators"][0]["hi"], 40);
  EXPECT_EQ(j["controller_options"]["preset"], "paper");  // Options merge key by key.
  EXPECT_EQ(j["controller_options"]["gain"], "0.3");
}

// With no --preset, --objective, --controller or --actuator, tune uses the matcher's
// recommended preset (Study 6's): for both block matchers, with its fixed speckleRange under the
// user's --set, and for SGBM; any loop flag gives the built-in defaults.
TEST(TuneCliTest, NoLoopFlagsUseTheMatchersRecommendedPreset) {
  for (const char* matcher : {"opencv-bm", "fast-bm"}) {
    const fs::path out = MakeTempDir("tune-recommended");
    const CommandResult r = Tune(
        std::string("--matcher ") + matcher + " --set numDisparities=32 --budget 8 --no-plot", out);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("preset:     bm-expected-error (recommended for"));
    const auto j = ReadJson(out / "result.json");
    EXPECT_EQ(j["controller"], "bayes") << matcher;
    EXPECT_EQ(j["objective"], "predicted-bad-2");
    // The constraints relative to the start, resolved from its measurement before the search.
    ASSERT_EQ(j["constraints"].size(), 2u);
    EXPECT_THAT(j["constraints"][0].get<std::string>(), HasSubstr("predicted-err-2<="));
    EXPECT_THAT(j["constraints"][1].get<std::string>(), HasSubstr("predicted-wrong-2<="));
    for (const auto& c : j["constraints"]) {
      EXPECT_THAT(c.get<std::string>(), ::testing::Not(HasSubstr("start")));
    }
    EXPECT_EQ(j["objective_source"], "preset bm-expected-error");
    std::vector<std::string> names;
    for (const auto& a : j["actuators"]) names.push_back(a["name"].get<std::string>());
    EXPECT_EQ(names, (std::vector<std::string>{"uniquenessRatio", "blockSize", "textureThreshold",
                                               "speckleWindowSize"}));
    EXPECT_EQ(j["actuators"][0]["hi"], 50);
    EXPECT_EQ(j["best"]["speckleRange"], 4);  // The preset's fixed value.
    EXPECT_TRUE(j["metrics"]["predicted-bad-2"].is_number());
    EXPECT_LE(j["evaluations"].get<int>(), 8);
  }

  // The user's --set wins over the preset's fixed value.
  fs::path out = MakeTempDir("tune-recommended-set");
  CommandResult r = Tune(std::string(kBm) + " --set speckleRange=8 --budget 4 --no-plot", out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(ReadJson(out / "result.json")["best"]["speckleRange"], 8);

  // One loop flag: the built-in defaults fill in the rest (p8 entropy, uniquenessRatio).
  out = MakeTempDir("tune-recommended-off");
  r = Tune(std::string(kBm) + " --controller nlopt:LN_BOBYQA --budget 4 --no-plot", out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, ::testing::Not(HasSubstr("preset:")));
  auto j = ReadJson(out / "result.json");
  EXPECT_EQ(j["objective"], "p8-entropy");
  EXPECT_EQ(j["objective_source"], "default");
  EXPECT_EQ(j["actuators"].size(), 1u);
  EXPECT_EQ(j["best"]["speckleRange"], 0);  // OpenCV's default: no preset applied.

  // SGBM's recommended preset (Study 6) starts from OpenCV's sample parameters, with both of
  // its bounds resolved from the start's measurement.
  out = MakeTempDir("tune-recommended-sgbm");
  r = Tune(std::string(kSgbm) + " --budget 4 --no-plot", out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("preset:     sgbm-expected-error (recommended for"));
  j = ReadJson(out / "result.json");
  EXPECT_EQ(j["controller"], "bayes");
  EXPECT_EQ(j["objective"], "predicted-bad-2");
  EXPECT_EQ(j["objective_source"], "preset sgbm-expected-error");
  ASSERT_EQ(j["constraints"].size(), 2u);
  EXPECT_THAT(j["constraints"][0].get<std::string>(), HasSubstr("predicted-err-2<="));
  EXPECT_THAT(j["constraints"][1].get<std::string>(), HasSubstr("lr-consistency>="));
  EXPECT_EQ(j["start_actuators"]["P2"], 800);
}

TEST(TuneCliTest, PluginsListsControllersWithOptions) {
  const CommandResult text = RunCli("plugins");
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_THAT(text.output, HasSubstr("controllers:"));
  EXPECT_THAT(text.output, HasSubstr("[offline, online]"));
  const CommandResult r = RunCli("plugins --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  std::map<std::string, nlohmann::json> by_name;
  for (const auto& c : j["controllers"]) by_name[c["name"].get<std::string>()] = c;
  for (const auto& entry : ControllerRegistry::Instance().Entries()) {
    ASSERT_TRUE(by_name.count(entry.name)) << entry.name;
    const auto& c = by_name[entry.name];
    EXPECT_EQ(c["help"], entry.help);
    // Online: a step per frame, or a search on each frame.
    const auto controller = entry.factory();
    EXPECT_EQ(c["online"].get<bool>(),
              controller->SupportsOnline() || controller->SearchesEachFrame())
        << entry.name;
    EXPECT_EQ(c["options"].size(), entry.factory()->OptionList().size()) << entry.name;
    for (const auto& o : c["options"]) {
      for (const char* key : {"name", "default", "help"}) EXPECT_TRUE(o[key].is_string());
    }
  }
  ASSERT_TRUE(by_name.count("es"));
  EXPECT_TRUE(by_name["es"]["online"].get<bool>());
}

// ---- bad input: a clear message, a non-zero exit, and no result files ------------------------

struct BadInput {
  const char* name;
  std::string args;
  int exit_code;
  const char* message;  // A piece of the error message.
};

class TuneBadInputTest : public ::testing::TestWithParam<BadInput> {};

TEST_P(TuneBadInputTest, FailsClearlyAndWritesNothing) {
  const BadInput& bad = GetParam();
  const fs::path out = MakeTempDir("tune-bad") / "out";
  const CommandResult r = Tune(std::string(kBm) + " " + bad.args, out);
  EXPECT_EQ(r.exit_code, bad.exit_code) << r.output;
  EXPECT_THAT(r.output, HasSubstr("error"));
  EXPECT_THAT(r.output, HasSubstr(bad.message));
  EXPECT_FALSE(fs::exists(out / "result.json"));
  EXPECT_FALSE(fs::exists(out / "trace.csv"));
  EXPECT_FALSE(fs::exists(out / "best_opencv.yaml"));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, TuneBadInputTest,
    ::testing::Values(
        BadInput{"UnknownController", "--controller nosuch", 1, "unknown controller 'nosuch'"},
        BadInput{"UnknownOption", "--controller es --option nosuch=1", 1, "nosuch"},
        BadInput{"MalformedOption", "--option gain", 2, "expected KEY=VALUE"},
        BadInput{"ActuatorNotAParameter", "--actuator P1", 1, "unknown parameter 'P1'"},
        BadInput{"EmptyBox", "--actuator uniquenessRatio=10:10", 1, "empty"},
        BadInput{"MalformedBox", "--actuator uniquenessRatio=10", 2, "NAME=LO:HI"},
        BadInput{"MalformedObjective", "--objective 0.5*", 2, "--objective"},
        BadInput{"UnknownObjectiveMetric", "--objective nosuch-metric", 1, "nosuch-metric"},
        BadInput{"MalformedConstraint", "--constraint voxel-count", 2, "--constraint"},
        BadInput{"BudgetZero", "--budget 0", 2, "--budget 0"},
        BadInput{"UnknownPreset", "--preset nosuch", 1, "unknown preset 'nosuch'"},
        BadInput{"RoiUnsupported", "--roi 0,0,80,60", 2, "--roi"}),
    [](const ::testing::TestParamInfo<BadInput>& info) { return info.param.name; });

TEST(TuneCliTest, IllegalStartPointIsRefused) {
  // P1 fixed above the fixed P2 breaks SGBM's P2 > P1 rule at every point of a uniqueness
  // search: refused before anything runs, not a run in which every point is degenerate.
  const fs::path out = MakeTempDir("tune-sgbm-rule") / "out";
  const CommandResult r =
      Tune(std::string(kSgbm) + " --set P1=900 --actuator uniquenessRatio=0:30 --no-plot", out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("start point of the search is not a legal parameter set"));
  EXPECT_THAT(r.output, HasSubstr("P2"));
  EXPECT_FALSE(fs::exists(out / "result.json"));
}

// A black pair gives the matcher nothing to match: every point is degenerate. The run still
// ends normally with finite costs (never NaN), and says so.
TEST(TuneCliTest, ADegenerateSceneGivesFiniteCostsAndAWarning) {
  const fs::path dir = MakeTempDir("tune-black");
  cv::imwrite((dir / "black.png").string(), cv::Mat::zeros(64, 96, CV_8UC1));
  const std::string pair =
      "tune --left " + Quote(dir / "black.png") + " --right " + Quote(dir / "black.png") +
      " --matcher opencv-bm --set numDisparities=16 --set blockSize=9 --budget 6 --no-plot ";
  // Study 1's objective needs valid pixels (lr-consistency): every point is degenerate.
  const CommandResult r = RunCli(pair + "--preset bm-recommended --out " + Quote(dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("every point the controller evaluated is degenerate"));
  const auto j = ReadJson(dir / "out" / "result.json");
  ASSERT_TRUE(j["cost"].is_number());
  EXPECT_TRUE(std::isfinite(j["cost"].get<double>()));
  for (const auto& row : ReadCsvTable(dir / "out" / "trace.csv").rows) {
    EXPECT_TRUE(std::isfinite(std::stod(row.at("cost")))) << row.at("cost");
    EXPECT_FALSE(row.at("note").empty());  // Why the point is degenerate.
  }
  // The default loop's predicted-bad-2 is defined (100 %: nothing is right) and its constraint,
  // relative to an undefined start, is dropped with a note: the start is kept, and said so.
  const CommandResult d = RunCli(pair + "--out " + Quote(dir / "out-default"));
  ASSERT_EQ(d.exit_code, 0) << d.output;
  EXPECT_THAT(d.output, HasSubstr("constraint predicted-err-2<=start dropped"));
  EXPECT_THAT(d.output, HasSubstr("kept:       the start parameters"));
  EXPECT_TRUE(ReadJson(dir / "out-default" / "result.json")["kept_start"].get<bool>());
}

TEST(TuneCliTest, GroundTruthObjectiveOnASceneWithoutGroundTruth) {
  // Plain files have no ground truth: a GT objective is refused before anything runs.
  const fs::path dir = MakeTempDir("tune-nogt");
  cv::Mat left(60, 96, CV_8UC1), right;
  cv::randu(left, 0, 256);
  right = left.clone();
  cv::imwrite((dir / "l.png").string(), left);
  cv::imwrite((dir / "r.png").string(), right);
  const CommandResult r =
      RunCli("tune --left " + Quote(dir / "l.png") + " --right " + Quote(dir / "r.png") +
             " --matcher opencv-bm --set numDisparities=16 --set blockSize=5 --objective gt-bad-2 "
             "--out " +
             Quote(dir / "out"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("ground truth"));
  EXPECT_FALSE(fs::exists(dir / "out" / "result.json"));
}

// A warm start from an earlier run's files: its points are measured first, with the start, and
// count against the budget; bayes takes them as its design; every controller starts from the
// best. Files of another matcher or actuator set are refused before anything runs.
TEST(TuneCliTest, WarmStartFromAnEarlierRunsFiles) {
  const fs::path dir = MakeTempDir("tune-warm");
  const std::string loop = std::string(kBm) +
                           " --actuator uniquenessRatio=0:40 --actuator textureThreshold=0:20"
                           " --objective density --controller bayes --budget 12";
  const CommandResult first = Tune(loop, dir / "first");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const nlohmann::json earlier = ReadJson(dir / "first" / "result.json");

  const CommandResult warm = Tune(loop + " --warm-start " + Quote(dir / "first" / "trace.csv") +
                                      " --warm-start-points 3",
                                  dir / "warm");
  ASSERT_EQ(warm.exit_code, 0) << warm.output;
  EXPECT_THAT(warm.output, HasSubstr("warm start: 3 points of"));
  const nlohmann::json result = ReadJson(dir / "warm" / "result.json");
  EXPECT_EQ(result["warm_start"]["kind"], "trace");
  ASSERT_EQ(result["warm_start"]["points"].size(), 3u);
  // The first warm point is the earlier run's best; the best can only be as good or better.
  EXPECT_EQ(result["warm_start"]["points"][0]["uniquenessRatio"],
            earlier["best_actuators"]["uniquenessRatio"]);
  EXPECT_LE(result["cost"].get<double>(), earlier["cost"].get<double>());
  EXPECT_EQ(result["evaluations"], 12);
  EXPECT_GE(result["controller_seconds"].get<double>(), 0.0);
  EXPECT_GT(result["measuring_seconds"].get<double>(), 0.0);

  // best_config.yaml and result.json lend their best point; any controller starts from it.
  for (const char* file : {"best_config.yaml", "result.json"}) {
    SCOPED_TRACE(file);
    const fs::path out = dir / (std::string("from-") + file);
    const CommandResult r =
        Tune(std::string(kBm) +
                 " --actuator uniquenessRatio=0:40 --actuator textureThreshold=0:20 --objective "
                 "density --controller nlopt:LN_SBPLX --budget 6 --warm-start " +
                 Quote(dir / "first" / file),
             out);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("warm start: 1 point of"));
    EXPECT_LE(ReadJson(out / "result.json")["cost"].get<double>(), earlier["cost"].get<double>());
  }

  // Another actuator set, another matcher, an unreadable file: errors that say which.
  const CommandResult other_set =
      Tune(std::string(kBm) + " --actuator uniquenessRatio=0:40 --objective density --budget 4 " +
               "--warm-start " + Quote(dir / "first" / "trace.csv"),
           dir / "bad1");
  EXPECT_EQ(other_set.exit_code, 1) << other_set.output;
  EXPECT_THAT(other_set.output, HasSubstr("textureThreshold, which is not an actuator of this run"));
  const CommandResult other_matcher =
      Tune(std::string(kSgbm) + " --actuator uniquenessRatio=0:40 --actuator textureThreshold=0:20" +
               " --objective density --budget 4 --warm-start " +
               Quote(dir / "first" / "best_config.yaml"),
           dir / "bad2");
  EXPECT_NE(other_matcher.exit_code, 0) << other_matcher.output;
  const CommandResult other_matcher_result =
      Tune(std::string(kSgbm) + " --actuator uniquenessRatio=0:40 --objective density --budget 4" +
               " --warm-start " + Quote(dir / "first" / "result.json"),
           dir / "bad3");
  EXPECT_EQ(other_matcher_result.exit_code, 1) << other_matcher_result.output;
  EXPECT_THAT(other_matcher_result.output,
              HasSubstr("written for matcher 'opencv-bm', but this run tunes 'opencv-sgbm'"));
  std::ofstream(dir / "broken.json") << "[{\"uniquenessRatio\": 3,";
  const CommandResult broken =
      Tune(loop + " --warm-start " + Quote(dir / "broken.json"), dir / "bad4");
  EXPECT_EQ(broken.exit_code, 1) << broken.output;
  EXPECT_THAT(broken.output, HasSubstr("is not valid JSON"));
  const CommandResult missing =
      Tune(loop + " --warm-start " + Quote(dir / "none.csv"), dir / "bad5");
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_THAT(missing.output, HasSubstr("cannot read the file"));
  for (const char* bad : {"bad1", "bad3", "bad4", "bad5"}) {
    EXPECT_FALSE(fs::exists(dir / bad / "result.json")) << bad;
  }
}

}  // namespace
}  // namespace stereoloop::testing
