// End-to-end tests of `stereoloop track`: online adaptation over a sequence beside the open loop.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <string>

#include "loop_cli_test_util.h"
#include "stereoloop/scene.h"
#include "test_util.h"

namespace fs = std::filesystem;
using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::Not;

namespace stereoloop::testing {
namespace {


CommandResult Track(const std::string& args, const fs::path& out) {
  return RunCli("track " + args + " --out " + Quote(out));
}

TEST(TrackCliTest, ScheduleOfSixFramesWritesSixRows) {
  const fs::path out = MakeTempDir("track-six");
  const CommandResult r = Track(
      std::string(kScene) + " " + kBm + " --controller es --schedule frames=6,exposure=1:0.5", out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"track.csv", "track.png", "result.json"}) {
    EXPECT_TRUE(fs::exists(out / name)) << name;
  }
  const CsvTable track = ReadCsvTable(out / "track.csv");
  ASSERT_EQ(track.rows.size(), 6u);
  for (const char* column :
       {"frame", "uniquenessRatio", "p8-entropy", "voxel-count", "gt-bad-2", "cost",
        "fixed_uniquenessRatio", "fixed_p8-entropy", "fixed_gt-bad-2", "fixed_cost"}) {
    EXPECT_THAT(track.header, Contains(std::string(column))) << column;
  }
  for (std::size_t t = 0; t < track.rows.size(); ++t) {
    const auto& row = track.rows[t];
    EXPECT_EQ(row.count("#fields"), 0u) << "row " << t;
    EXPECT_EQ(row.at("frame"), std::to_string(t));
    // The open loop keeps the start parameters (opencv-bm's default uniquenessRatio).
    EXPECT_EQ(row.at("fixed_uniquenessRatio"), "15");
    const int u = std::stoi(row.at("uniquenessRatio"));
    EXPECT_GE(u, 0);
    EXPECT_LE(u, 100);
    EXPECT_FALSE(row.at("gt-bad-2").empty());
  }
  // The exposure falls, so the open loop's images (and its cost) change frame to frame.
  EXPECT_NE(track.rows.front().at("fixed_cost"), track.rows.back().at("fixed_cost"));

  const auto j = ReadJson(out / "result.json");
  EXPECT_EQ(j["controller"], "es");
  EXPECT_EQ(j["frames"], 6);
  EXPECT_THAT(j["source"]["schedule"].get<std::string>(), HasSubstr("frames=6"));
  for (const char* key : {"mean_cost", "fixed_mean_cost", "wall_seconds"}) {
    EXPECT_TRUE(j[key].is_number()) << key;
  }
  EXPECT_TRUE(j["mean_metrics"]["gt-bad-2"].is_number());
  EXPECT_TRUE(j["fixed_mean_metrics"]["gt-bad-2"].is_number());
  EXPECT_EQ(j["start_actuators"]["uniquenessRatio"], 15);
  EXPECT_EQ(std::to_string(j["final_actuators"]["uniquenessRatio"].get<int>()),
            track.rows.back().at("uniquenessRatio"));
  EXPECT_EQ(j["final_parameters"]["numDisparities"], 32);
  double sum = 0.0;
  for (const auto& row : track.rows) sum += std::stod(row.at("cost"));
  EXPECT_NEAR(j["mean_cost"].get<double>(), sum / 6.0, 1e-9);
}

TEST(TrackCliTest, FastBmWithNoLoopFlagsSearchesEachFrame) {
  // fast-bm's online preset (bm-online): frame-search on the decision grid of every frame.
  const fs::path out = MakeTempDir("track-online");
  const CommandResult r = Track(std::string(kScene) +
                                    " --matcher fast-bm --set numDisparities=32 "
                                    "--schedule frames=5,exposure=1:0.5",
                                out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("frame-search"));
  const auto j = ReadJson(out / "result.json");
  EXPECT_EQ(j["controller"], "frame-search");
  EXPECT_EQ(j["objective"], "search-predicted-bad-2");
  for (const char* key : {"closed_loop", "open_loop"}) {
    EXPECT_GT(j["ms_per_frame"][key].get<double>(), 0.0) << key;
  }
  const CsvTable track = ReadCsvTable(out / "track.csv");
  ASSERT_EQ(track.rows.size(), 5u);
  for (const auto& row : track.rows) {
    EXPECT_FALSE(row.at("search-predicted-bad-2").empty());
    EXPECT_EQ(row.at("fixed_blockSize"), "21");
  }
}

TEST(TrackCliTest, SequenceFolderOneRowPerFrame) {
  // Three frames of the synthetic pair, darker each time, as <name>L/<name>R files.
  const fs::path dir = MakeTempDir("track-seq");
  const StereoPair base = LoadScene("synthetic:width=160,height=120");
  for (int t = 0; t < 3; ++t) {
    const fs::path frame = dir / ("f" + std::to_string(t));
    fs::create_directories(frame);
    cv::Mat left, right;
    base.left.convertTo(left, -1, 1.0 - 0.2 * t);
    base.right.convertTo(right, -1, 1.0 - 0.2 * t);
    cv::imwrite((frame / "viewL.png").string(), left);
    cv::imwrite((frame / "viewR.png").string(), right);
  }
  const fs::path out = dir / "out";
  const CommandResult r =
      Track("--sequence " + Quote(dir) + " " + kBm + " --horopter-px 9:16 --no-plot", out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CsvTable track = ReadCsvTable(out / "track.csv");
  EXPECT_EQ(track.rows.size(), 3u);
  // Plain files have no ground truth: no GT columns.
  EXPECT_THAT(track.header, Not(Contains(std::string("gt-bad-2"))));
  EXPECT_FALSE(fs::exists(out / "track.png"));
  EXPECT_EQ(ReadJson(out / "result.json")["source"]["sequence"], dir.string());
}

// A sequence whose size changes restarts the adaptation there; a frame that does not load is an
// error naming it, or with --skip-bad-frames left out and reported.
TEST(TrackCliTest, SizeChangesRestartAndBadFramesAreNamedOrSkipped) {
  const fs::path dir = MakeTempDir("track-seq-sizes");
  const StereoPair small = LoadScene("synthetic:width=160,height=120");
  const StereoPair large = LoadScene("synthetic:width=192,height=144");
  const std::vector<std::pair<std::string, const StereoPair*>> frames = {
      {"f0", &small}, {"f1", &small}, {"f2", &large}, {"f3", &large}};
  for (const auto& [name, pair] : frames) {
    fs::create_directories(dir / name);
    cv::imwrite((dir / name / "viewL.png").string(), pair->left);
    cv::imwrite((dir / name / "viewR.png").string(), pair->right);
  }
  const std::string flags = "--sequence " + Quote(dir) + " " + kBm + " --horopter-px 9:16 --no-plot";
  const CommandResult r = Track(flags, dir / "out");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("note: frame 2 ('"));
  EXPECT_THAT(r.output, HasSubstr("192x144, the frame before it 160x120: the adaptation restarts"));
  const auto result = ReadJson(dir / "out" / "result.json");
  EXPECT_EQ(result["restarts"], nlohmann::json::array({2}));
  EXPECT_EQ(ReadCsvTable(dir / "out" / "track.csv").rows.size(), 4u);

  // A frame with an unreadable right view.
  fs::create_directories(dir / "f4");
  cv::imwrite((dir / "f4" / "viewL.png").string(), large.left);
  std::ofstream(dir / "f4" / "viewR.png") << "not a PNG";
  const CommandResult bad = Track(flags, dir / "out-bad");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_THAT(bad.output, HasSubstr("frame 'f4'"));
  EXPECT_FALSE(fs::exists(dir / "out-bad" / "result.json"));
  const CommandResult skip = Track(flags + " --skip-bad-frames", dir / "out-skip");
  ASSERT_EQ(skip.exit_code, 0) << skip.output;
  EXPECT_THAT(skip.output, HasSubstr("--skip-bad-frames: frame 'f4' left out"));
  const auto skipped = ReadJson(dir / "out-skip" / "result.json")["skipped_frames"];
  ASSERT_EQ(skipped.size(), 1u);
  EXPECT_EQ(skipped[0]["frame"], "f4");
  EXPECT_EQ(ReadJson(dir / "out-skip" / "result.json")["frames"], 4);
  // The flag needs a folder.
  const CommandResult no_folder =
      Track(std::string(kScene) + " " + kBm + " --schedule frames=2 --skip-bad-frames", dir / "x");
  EXPECT_EQ(no_folder.exit_code, 2) << no_folder.output;
  EXPECT_THAT(no_folder.output, HasSubstr("--skip-bad-frames goes with --sequence"));
}

TEST(TrackCliTest, OfflineControllerIsRefused) {
  const fs::path out = MakeTempDir("track-offline") / "out";
  const CommandResult r =
      Track(std::string(kScene) + " " + kBm + " --controller sweep --schedule frames=3", out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("no online mode"));
  EXPECT_THAT(r.output, HasSubstr("es"));
  EXPECT_FALSE(fs::exists(out / "track.csv"));
}

TEST(TrackCliTest, BadInputFailsBeforeAnyWork) {
  const fs::path out = MakeTempDir("track-bad") / "out";
  struct Case {
    std::string args;
    int exit_code;
    const char* message;
  };
  const Case cases[] = {
      {std::string(kScene) + " --sequence /nonexistent " + kBm, 2, "not both"},
      {std::string(kScene) + " " + kBm + " --schedule frames=0", 2, "--schedule"},
      {std::string(kScene) + " " + kBm + " --schedule nosuch=1", 2, "nosuch"},
      {std::string("--sequence /nonexistent ") + kBm, 1, "does not exist"},
      {std::string(kScene) + " " + kBm + " --controller nosuch", 1, "unknown controller"},
      {std::string(kScene) + " " + kBm + " --actuator nosuch", 1, "unknown parameter"},
      {std::string(kScene) + " " + kBm + " --budget 5", 2, "--budget"},  // tune only.
  };
  for (const auto& c : cases) {
    const CommandResult r = Track(c.args, out);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message)) << c.args;
    EXPECT_FALSE(fs::exists(out / "result.json")) << c.args;
  }
}

}  // namespace
}  // namespace stereoloop::testing
