// The bad-input matrix: end to end, every subcommand meets broken files, wrong images, bad
// options and broken config and experiment files. Each case must end with the expected non-zero
// exit code (not a crash, whose code would differ), a message that names the problem, and no
// result file that could pass for a finished run. The inputs are made here, in a fresh folder.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "stereoloop/io.h"
#include "test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace stereoloop::testing {
namespace {

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The inputs every case draws from, made once: a good 96x64 pair and its ground truth, and each
// way a file can be wrong.
const fs::path& Inputs() {
  static const fs::path dir = [] {
    const fs::path d = MakeTempDir("bad-inputs");
    cv::Mat left(64, 96, CV_8UC1), right;
    cv::RNG rng(7);
    rng.fill(left, cv::RNG::UNIFORM, 0, 256);
    right = cv::Mat::zeros(left.size(), CV_8UC1);
    left.colRange(4, 96).copyTo(right.colRange(0, 92));
    cv::imwrite((d / "l.png").string(), left);
    cv::imwrite((d / "r.png").string(), right);
    WriteBytes(d / "empty.png", "");
    WriteBytes(d / "truncated.png", ReadBytes(d / "l.png").substr(0, 120));
    WriteBytes(d / "text.png", "not an image\n");
    cv::Mat taller(80, 96, CV_8UC1, cv::Scalar(9));
    cv::imwrite((d / "taller.png").string(), taller);
    cv::imwrite((d / "one.png").string(), cv::Mat::zeros(1, 1, CV_8UC1));
    const cv::Mat gt(64, 96, CV_32FC1, cv::Scalar(4.0));
    WritePfm(d / "gt.pfm", gt);
    WritePfm(d / "gt_small.pfm", gt(cv::Rect(0, 0, 48, 32)).clone());
    const std::string pfm = ReadBytes(d / "gt.pfm");
    const std::size_t body = pfm.size() - 64 * 96 * 4;  // Header length.
    WriteBytes(d / "gt_truncated.pfm", pfm.substr(0, body + 100));
    WriteBytes(d / "gt_lying.pfm", "Pf\n1000 1000\n-1\n" + pfm.substr(body));
    WriteBytes(d / "gt_huge.pfm", "Pf\n99999999 99999999\n-1\n");
    WriteBytes(d / "gt_magic.pfm", "PX\n96 64\n-1\n" + pfm.substr(body));
    WriteBytes(d / "gt_scale.pfm", "Pf\n96 64\nabc\n" + pfm.substr(body));
    WriteBytes(d / "calib.txt", "cam0=[1 0\n");
    WriteBytes(d / "config_unknown.yaml", "version: 1\nmatcher: opencv-bm\nparamters: {}\n");
    WriteBytes(d / "config_type.yaml",
               "version: 1\nmatcher: opencv-bm\nparameters: {blockSize: large}\n");
    WriteBytes(d / "config_value.yaml",
               "version: 1\nmatcher: opencv-bm\nparameters: {blockSize: 4}\n");
    WriteBytes(d / "config_broken.yaml", "version: 1\nmatcher: [opencv-bm\n");
    WriteBytes(d / "config_empty.yaml", "");
    const std::string experiment =
        "scenes: [synthetic:width=96,height=64]\nmatchers: [opencv-bm]\n"
        "actuators: [uniquenessRatio]\nobjectives: [density]\ncontrollers: [es]\nbudget: 2\n";
    WriteBytes(d / "exp_no_scenes.yaml", experiment.substr(experiment.find("matchers")));
    WriteBytes(d / "exp_scenes_type.yaml",
               "scenes: 3\n" + experiment.substr(experiment.find("matchers")));
    WriteBytes(d / "exp_missing_scene.yaml",
               "scenes: [no/such/scene]\n" + experiment.substr(experiment.find("matchers")));
    WriteBytes(d / "exp_budget.yaml", experiment + "budget: -1\n");
    WriteBytes(d / "exp_empty.yaml", "");
    return d;
  }();
  return dir;
}

// The input's path in single quotes. (Built by appending: GCC 12 warns, wrongly, about
// "'" + std::string&& at -O2, -Wrestrict.)
std::string In(const std::string& name) {
  std::string quoted = "'";
  quoted += (Inputs() / name).string();
  quoted += '\'';
  return quoted;
}

struct Case {
  const char* name;
  std::string args;     // After the subcommand; "--out OUT" is added.
  int exit_code;        // 1: runtime error, 2: usage error.
  const char* message;  // A piece of the message that names the problem.
};
// For test listings: the case's name rather than its bytes.
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

// Result files that would make a folder look like a finished run.
const std::vector<const char*> kResults = {
    "metrics.json", "disparity.pfm", "result.json", "trace.csv",     "best_opencv.yaml",
    "sweep.csv",    "sweep.json",    "track.csv",   "results.jsonl", "summary.md"};

const std::string kBmFlag = " --matcher opencv-bm";
const std::string kPair = " --left " + std::string("@l") + " --right @r";

// "@name" in a case stands for the input file `name`.
std::string Expand(std::string args) {
  for (std::size_t at = args.find('@'); at != std::string::npos; at = args.find('@', at)) {
    std::size_t end = at + 1;
    while (end < args.size() && args[end] != ' ') ++end;
    std::string name = args.substr(at + 1, end - at - 1);
    if (name.find('.') == std::string::npos) name += ".png";
    const std::string path = In(name);
    args.replace(at, end - at, path);
    at += path.size();
  }
  return args;
}

class BadInputMatrix : public ::testing::TestWithParam<Case> {};

TEST_P(BadInputMatrix, FailsWithTheReasonAndLeavesNoResult) {
  const Case& c = GetParam();
  const fs::path out = MakeTempDir("bad-input-out") / "out";
  const CommandResult r = RunCli(Expand(c.args) + " --out '" + out.string() + "'");
  EXPECT_EQ(r.exit_code, c.exit_code) << r.output;
  EXPECT_THAT(r.output, HasSubstr("error")) << r.output;
  EXPECT_THAT(r.output, HasSubstr(c.message)) << r.output;
  for (const char* f : kResults) EXPECT_FALSE(fs::exists(out / f)) << f << "\n" << r.output;
}

std::vector<Case> Cases() {
  const std::string pair = kPair + kBmFlag;
  std::vector<Case> cases = {
      // ---- image files ----
      {"MissingImage", "match --left @missing --right @r" + kBmFlag, 1, "no such file"},
      {"EmptyImage", "match --left @empty --right @r" + kBmFlag, 1, "cannot read"},
      {"TruncatedImage", "match --left @truncated --right @r" + kBmFlag, 1, "damaged"},
      {"TextAsImage", "match --left @text --right @r" + kBmFlag, 1, "not an image"},
      {"PairOfDifferentSizes", "match --left @l --right @taller" + kBmFlag, 1, "equal size"},
      {"OnePixelImages", "match --left @one --right @one" + kBmFlag, 1, "smaller than the image"},
      {"RightWithoutLeft", "match --right @r" + kBmFlag, 2, "--right needs --left"},
      {"SceneAndFiles", "match --scene synthetic" + pair, 2, "not both"},
      // ---- ground truth, masks, calibration ----
      {"GtOfAnotherSize", "match" + pair + " --gt @gt_small.pfm", 1, "same size"},
      {"PfmTruncated", "match" + pair + " --gt @gt_truncated.pfm", 1, "truncated"},
      {"PfmLyingHeader", "match" + pair + " --gt @gt_lying.pfm", 1, "1000x1000"},
      {"PfmHugeHeader", "match" + pair + " --gt @gt_huge.pfm", 1, "out of range"},
      {"PfmBadMagic", "match" + pair + " --gt @gt_magic.pfm", 1, "not a PFM"},
      {"PfmBadScale", "match" + pair + " --gt @gt_scale.pfm", 1, "gt_scale.pfm"},
      {"GtNotAnImage", "match" + pair + " --gt @text --gt-scale 1", 1, "not an image"},
      {"MaskOfAnotherSize", "match" + pair + " --gt @gt.pfm --mask @taller", 1, "same size"},
      {"BrokenCalibration", "match" + pair + " --calib @calib.txt", 1, "calib.txt"},
      {"MetresWithoutCamera", "match" + pair + " --horopter-m 1:2", 1, "camera model"},
      {"GtMetricWithoutGt", "match" + pair + " --metric gt-bad-2", 1, "needs ground truth"},
      // ---- scenes ----
      {"NoSuchSceneFolder", "match --scene /no/such/folder" + kBmFlag, 1, "neither a scene source"},
      {"SceneSpecOutOfDomain", "match --scene synthetic:width=-5" + kBmFlag, 1, "width"},
      {"SceneSpecUnknownKey", "match --scene synthetic:nosuch=1" + kBmFlag, 1, "unknown option"},
      // ---- options ----
      {"UnknownFlag", "match --scene synthetic" + kBmFlag + " --nosuch", 2, "--nosuch"},
      {"UnknownMatcher", "match --scene synthetic --matcher nosuch", 1, "unknown matcher"},
      {"NoMatcher", "match --scene synthetic", 2, "no matcher"},
      {"UnknownParameter", "match --scene synthetic" + kBmFlag + " --set nosuch=1", 1,
       "unknown parameter 'nosuch'"},
      {"MalformedSet", "match --scene synthetic" + kBmFlag + " --set blockSize", 2, "NAME=VALUE"},
      {"ParameterOutOfDomain", "match --scene synthetic" + kBmFlag + " --set blockSize=4", 1,
       "must be odd"},
      {"ParameterNotANumber", "match --scene synthetic" + kBmFlag + " --set blockSize=big", 1,
       "blockSize"},
      {"NumDisparitiesNotMultiple", "match --scene synthetic" + kBmFlag + " --set numDisparities=200",
       1, "multiple of 16"},
      {"HoropterReversed", "match --scene synthetic" + kBmFlag + " --horopter-px 10:5", 2,
       "smaller than the maximum"},
      {"TwoHoropters", "match --scene synthetic" + kBmFlag + " --horopter-px 5:10 --horopter-m 1:2", 2,
       "at most one"},
      {"RoiOutsideTheImage", "match" + pair + " --roi 0,0,200,200", 1, "does not lie inside"},
      {"UnknownMetric", "match --scene synthetic" + kBmFlag + " --metric nosuch", 1,
       "unknown metric 'nosuch'"},
      {"SweepMalformedActuator", "sweep --scene synthetic" + kBmFlag + " --actuator uniquenessRatio=9",
       2, "--actuator"},
      {"SweepReversedBox", "sweep --scene synthetic" + kBmFlag + " --actuator uniquenessRatio=10:5", 1,
       "LO must not exceed HI"},
      {"SweepZeroStep", "sweep --scene synthetic" + kBmFlag + " --actuator uniquenessRatio=0:10:0", 1,
       "STEP must be > 0"},
      {"TuneUnknownController", "tune --scene synthetic" + kBmFlag + " --controller nosuch", 1,
       "unknown controller"},
      {"TuneBudgetZero", "tune --scene synthetic" + kBmFlag + " --budget 0", 2, "--budget"},
      {"TuneMalformedObjective", "tune --scene synthetic" + kBmFlag + " --objective '2*'", 2,
       "--objective"},
      {"TrackOfflineController",
       "track --scene synthetic" + kBmFlag + " --controller nlopt:LN_SBPLX --schedule frames=3", 1,
       "no online mode"},
      {"TrackBadSchedule", "track --scene synthetic" + kBmFlag + " --schedule frames=0", 2, "frames"},
      // ---- config files ----
      {"ConfigMissing", "match --scene synthetic --config @nosuch.yaml", 1, "nosuch.yaml"},
      {"ConfigUnknownKey", "match --scene synthetic --config @config_unknown.yaml", 1, "paramters"},
      {"ConfigWrongType", "match --scene synthetic --config @config_type.yaml", 1, "blockSize"},
      {"ConfigValueOutOfDomain", "match --scene synthetic --config @config_value.yaml", 1,
       "must be odd"},
      {"ConfigNotYaml", "match --scene synthetic --config @config_broken.yaml", 1,
       "config_broken.yaml"},
      {"ConfigEmpty", "match --scene synthetic --config @config_empty.yaml", 1,
       "config_empty.yaml"},
      // ---- experiment files ----
      {"ExperimentWithoutScenes", "compare @exp_no_scenes.yaml", 2, "scenes"},
      {"ExperimentScenesWrongType", "compare @exp_scenes_type.yaml", 2, "scenes"},
      {"ExperimentMissingScene", "compare @exp_missing_scene.yaml", 2, "no/such/scene"},
      {"ExperimentBadBudget", "compare @exp_budget.yaml", 2, "budget"},
      {"ExperimentEmpty", "compare @exp_empty.yaml", 2, "exp_empty.yaml"},
  };
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Cases, BadInputMatrix, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return info.param.name;
                         });

TEST(BadInputMatrixSize, HasAtLeastFortyCases) { EXPECT_GE(Cases().size(), 40u); }

}  // namespace
}  // namespace stereoloop::testing
