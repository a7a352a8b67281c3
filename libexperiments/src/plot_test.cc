// Every plotting script of plots/ draws once: each runs, through the plot runner the commands
// use, on a small input written here, and must leave a PNG of the figure's pixel size (figsize
// in inches x 110 dpi). matplotlib is a dependency of the test environment (scripts/setup), so a
// missing matplotlib fails these tests rather than skipping them. Also: the runner finds the
// source tree's scripts from the build tree, and a missing or broken script is a reason, not a
// crash.
#include "stereoloop/experiments/plot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "test_util.h"
#include "loop_cli_test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace stereoloop::experiments {
namespace {

void WriteFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

using ::stereoloop::testing::ReadAll;

// One plot of every kind: its input, how it is drawn, and the size it must have.
struct Sample {
  std::string input_name;
  std::string input;
  std::function<std::string(const fs::path& input, const fs::path& png)> draw;
  int width = 0;  // [px]
  int height = 0;
};

constexpr const char* kSweepCsv =
    "uniquenessRatio,blockSize,p8-entropy,gt-density,status\n"
    "0,5,3.1,80.5,ok\n10,5,2.7,70.1,ok\n20,5,,60.2,error\n"
    "0,9,3.3,82.0,ok\n10,9,2.5,75.3,ok\n20,9,2.9,65.0,ok\n";
constexpr const char* kTraceCsv =
    "index,cost,cached,uniquenessRatio\n"
    "0,2.5,0,10\n1,2.1,0,12\n2,1000,0,40\n3,2.1,1,12\n4,1.8,0,14\n5,1.9,0,15\n";
constexpr const char* kTrackCsv =
    "frame,uniquenessRatio,cost,gt-err-2,fixed_uniquenessRatio,fixed_cost,fixed_gt-err-2\n"
    "0,10,2.5,12.0,10,2.5,12.0\n1,12,2.2,11.0,10,2.6,12.5\n"
    "2,14,1000,,10,2.8,13.1\n3,15,2.0,10.2,10,2.9,13.8\n";
// plot_data.json as report.cc writes it: two scenes, three series, one convergence curve and
// two oracle panels (the second without gt-density, which pareto says in the panel).
constexpr const char* kPlotDataJson = R"JSON({
 "title": "demo", "metric": "gt-err-2", "direction": "minimize", "scenes": ["a", "b"],
 "series": [{"label": "opencv-default", "values": {"a": 12.0, "b": 15.0}},
            {"label": "oracle (u)", "values": {"a": 8.0, "b": null}},
            {"label": "es", "values": {"a": 9.0, "b": 11.0}}],
 "convergence": [{"label": "es", "curve": [14.0, 12.0, 10.0, null, 9.0]}],
 "oracles": [
  {"title": "a: u", "actuators": ["uniquenessRatio", "blockSize"],
   "grid": {"columns": ["uniquenessRatio", "blockSize", "gt-err-2", "gt-density"],
            "rows": [[0, 5, 12.0, 80.0], [10, 5, 9.0, 70.0], [20, 5, 8.5, 55.0],
                     [0, 9, 11.0, 85.0], [10, 9, 8.0, 72.0], [20, 9, null, 50.0]]},
   "best_metrics": {"gt-err-2": 8.0, "gt-density": 72.0},
   "picks": [{"label": "es", "actuators": {"uniquenessRatio": 10},
              "metrics": {"gt-err-2": 9.0, "gt-density": 70.0}},
             {"label": "sweep", "actuators": {"uniquenessRatio": 20},
              "metrics": {"gt-err-2": 8.5, "gt-density": 55.0}}],
   "defaults": [{"label": "opencv-default", "parameters": {"uniquenessRatio": 15},
                 "metrics": {"gt-err-2": 12.0, "gt-density": 75.0}},
                {"label": "ros-default", "parameters": {"uniquenessRatio": 15},
                 "metrics": {"gt-err-2": 11.5, "gt-density": 77.0}}]},
  {"title": "b: u", "actuators": ["uniquenessRatio"],
   "grid": {"columns": ["uniquenessRatio", "gt-err-2"], "rows": [[0, 15.0], [10, 11.0]]},
   "best_metrics": {"gt-err-2": 11.0}, "picks": [], "defaults": []}]})JSON";

std::function<std::string(const fs::path&, const fs::path&)> Compare(const std::string& name) {
  return [name](const fs::path& input, const fs::path& png) { return RunPlot(name, input, png); };
}

// Sizes: matplotlib's figsize x 110 dpi, truncated to whole pixels.
const std::map<std::string, Sample>& Samples() {
  static const std::map<std::string, Sample> samples = {
      {"sweep",
       {"sweep.csv", kSweepCsv,
        [](const fs::path& input, const fs::path& png) {
          SweepPlotRequest r;
          r.csv = input;
          r.png = png;
          r.actuator_count = 2;
          // "absent" is no column: two panels of 4.8 x 3.6 in.
          r.metrics = {{"p8-entropy", "bits", Direction::kMinimize},
                       {"gt-density", "%", Direction::kMaximize},
                       {"absent", "", Direction::kMinimize}};
          r.title = "-demo: a \"quoted\" title";
          return PlotSweep(r);
        },
        1056, 396}},
      {"convergence",
       {"trace.csv", kTraceCsv,
        [](const fs::path& input, const fs::path& png) {
          ConvergencePlotRequest r;
          r.csv = input;
          r.png = png;
          r.title = "tune: demo";
          return PlotConvergence(r);
        },
        825, 462}},
      {"track",
       {"track.csv", kTrackCsv,
        [](const fs::path& input, const fs::path& png) {
          TrackPlotRequest r;
          r.csv = input;
          r.png = png;
          r.actuators = {"uniquenessRatio"};
          r.gt_metric = "gt-err-2";
          r.title = "track: demo";
          return PlotTrack(r);  // Three panels of 7.5 x 2.4 in.
        },
        825, 791}},
      {"compare_per_scene",
       {"plot_data.json", kPlotDataJson, Compare("compare_per_scene"), 660, 528}},
      {"compare_convergence",
       {"plot_data.json", kPlotDataJson, Compare("compare_convergence"), 825, 528}},
      {"compare_io_curves",
       {"plot_data.json", kPlotDataJson, Compare("compare_io_curves"), 1144, 462}},
      {"compare_pareto", {"plot_data.json", kPlotDataJson, Compare("compare_pareto"), 1144, 462}},
  };
  return samples;
}

std::vector<std::string> SampleNames() {
  std::vector<std::string> names;
  for (const auto& [name, sample] : Samples()) names.push_back(name);
  return names;
}

TEST(PlotScriptsTest, BuildTreeRunsTheSourceTreeScripts) {
  EXPECT_EQ(fs::canonical(PlotsFolder()), fs::canonical(fs::path(STEREOLOOP_SOURCE_DIR) / "plots"));
}

// A new script in plots/ needs a sample here, so that it is drawn once by the suite.
TEST(PlotScriptsTest, EveryScriptHasASample) { EXPECT_EQ(PlotNames(), SampleNames()); }

class PlotScriptTest : public ::testing::TestWithParam<std::string> {};

TEST_P(PlotScriptTest, DrawsAPngOfTheFigureSize) {
  const Sample& sample = Samples().at(GetParam());
  const fs::path dir = stereoloop::testing::MakeTempDir("plot-" + GetParam());
  WriteFile(dir / sample.input_name, sample.input);
  const fs::path png = dir / (GetParam() + ".png");

  const std::string why = sample.draw(dir / sample.input_name, png);
  ASSERT_EQ(why, "") << "plots/" << GetParam() << ".py";
  const std::string bytes = ReadAll(png);
  EXPECT_GT(bytes.size(), 8000u);
  ASSERT_GE(bytes.size(), 24u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(bytes.substr(12, 4), "IHDR");
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, sample.width);
  EXPECT_EQ(image.rows, sample.height);
  // Only the PNG and the input: the temporary was moved onto it.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
}

INSTANTIATE_TEST_SUITE_P(AllScripts, PlotScriptTest, ::testing::ValuesIn(SampleNames()),
                         [](const auto& info) { return info.param; });

// Sets an environment variable for one test (each test is its own process under ctest).
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old_) {
      ::setenv(name_, old_->c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(PlotScriptsTest, AMissingScriptIsAReason) {
  const fs::path dir = stereoloop::testing::MakeTempDir("plot-missing");
  WriteFile(dir / "trace.csv", kTraceCsv);
  const ScopedEnv env("STEREOLOOP_PLOTS", (dir / "nowhere").string());
  EXPECT_EQ(PlotsFolder(), dir / "nowhere");
  EXPECT_TRUE(PlotNames().empty());
  const std::string why = PlotConvergence({dir / "trace.csv", dir / "c.png", "t", 1e3});
  EXPECT_THAT(why, HasSubstr("no plotting script"));
  EXPECT_THAT(why, HasSubstr((dir / "nowhere" / "convergence.py").string()));
  EXPECT_THAT(why, HasSubstr("STEREOLOOP_PLOTS"));
  EXPECT_FALSE(fs::exists(dir / "c.png"));
}

TEST(PlotScriptsTest, ABrokenScriptIsAReasonWithItsOutput) {
  const fs::path dir = stereoloop::testing::MakeTempDir("plot-broken");
  WriteFile(dir / "data.csv", "x\n");
  WriteFile(dir / "broken.py",
            "import sys\nsys.stderr.write('cannot draw ' + sys.argv[-2])\n"
            "sys.exit(5)\n");
  const ScopedEnv env("STEREOLOOP_PLOTS", dir.string());
  EXPECT_EQ(PlotNames(), std::vector<std::string>{"broken"});
  const std::string why = RunPlot("broken", dir / "data.csv", dir / "b.png", {"--title=t"});
  EXPECT_THAT(why, HasSubstr("the plotting script failed"));
  EXPECT_THAT(why, HasSubstr("cannot draw " + (dir / "data.csv").string()));
  EXPECT_FALSE(fs::exists(dir / "b.png"));
}

TEST(PlotScriptsTest, BadArgumentsAreAReason) {
  const fs::path dir = stereoloop::testing::MakeTempDir("plot-arguments");
  WriteFile(dir / "trace.csv", kTraceCsv);
  const std::string why = RunPlot("convergence", dir / "trace.csv", dir / "c.png", {"--bogus=1"});
  EXPECT_THAT(why, HasSubstr("unrecognized arguments: --bogus=1"));
  EXPECT_FALSE(fs::exists(dir / "c.png"));
}

}  // namespace
}  // namespace stereoloop::experiments
