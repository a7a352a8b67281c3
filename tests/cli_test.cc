// End-to-end tests of the stereoloop binary: every subcommand, its output files and its errors.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereoloop/io.h"
#include "loop_cli_test_util.h"
#include "test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

namespace stereoloop::testing {
namespace {

// Small enough that a match takes a few milliseconds; the synthetic scene keeps its exact GT and
// camera at any size.
// A search range and block that fit a 160 px wide image.

std::string Quote(const fs::path& p) {
  std::string quoted = "'";
  quoted += p.string();
  quoted += "'";
  return quoted;
}

nlohmann::json ReadJson(const fs::path& path) { return nlohmann::json::parse(ReadAll(path)); }

std::vector<std::vector<std::string>> ReadCsv(const fs::path& path) {
  // The tests' CSVs have quoted fields only in the last (status) column.
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(ReadAll(path));
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::size_t start = 0;
    while (true) {
      if (start < line.size() && line[start] == '"') {
        fields.push_back(line.substr(start));
        break;
      }
      const auto comma = line.find(',', start);
      fields.push_back(line.substr(start, comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    rows.push_back(fields);
  }
  return rows;
}

CommandResult RunCliWithEnv(const std::string& env, const std::string& args) {
  return Run(env + " '" + CliPath().string() + "' " + args);
}

// A textured pair (random blocks, the right view shifted by `shift` px) written as PNGs.
void WritePair(const fs::path& dir, cv::Size left_size, cv::Size right_size, int type,
               int shift = 4) {
  cv::Mat base(std::max(left_size.height, right_size.height) / 4 + 1,
               (std::max(left_size.width, right_size.width) + shift) / 4 + 1, CV_8UC1);
  cv::randu(base, 0, 256);
  cv::Mat big;
  cv::resize(base, big, cv::Size(), 4, 4, cv::INTER_NEAREST);
  auto convert = [&](const cv::Mat& grey) {
    cv::Mat out;
    if (CV_MAT_CN(type) == 3) {
      // Distinct channels, so the loader must really convert colour to grey.
      std::vector<cv::Mat> ch = {grey, 255 - grey, grey / 2};
      cv::merge(ch, out);
    } else {
      out = grey;
    }
    if (CV_MAT_DEPTH(type) == CV_16U) out.convertTo(out, CV_MAKETYPE(CV_16U, out.channels()), 257);
    return out;
  };
  cv::imwrite((dir / "left.png").string(),
              convert(big(cv::Rect(shift, 0, left_size.width, left_size.height))));
  cv::imwrite((dir / "right.png").string(),
              convert(big(cv::Rect(0, 0, right_size.width, right_size.height))));
}

std::string FilesScene(const fs::path& dir) {
  return "--left " + Quote(dir / "left.png") + " --right " + Quote(dir / "right.png");
}

// ---- plugins ----------------------------------------------------------------------------------

TEST(CliPluginsTest, ListsEveryBuiltIn) {
  const CommandResult r = RunCli("plugins");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name :
       {"opencv-bm", "opencv-sgbm", "p8-entropy", "voxel-count", "density", "gt-bad-2", "gt-epe",
        "gt-d1", "synthetic", "files", "kitti", "middeval3", "middlebury2003", "middlebury2006",
        "blockSize", "uniquenessRatio", "must be odd, 5..255"}) {
    EXPECT_THAT(r.output, HasSubstr(name));
  }
}

TEST(CliPluginsTest, JsonHasEachMatchersParameters) {
  const CommandResult r = RunCli("plugins --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  ASSERT_TRUE(j["matchers"].is_array());
  std::set<std::string> matchers, metrics, scenes;
  for (const auto& m : j["matchers"]) {
    matchers.insert(m["name"].get<std::string>());
    EXPECT_EQ(m["origin"], "built-in");
    ASSERT_FALSE(m["parameters"].empty()) << m["name"];
    for (const auto& p : m["parameters"]) {
      for (const char* key : {"name", "kind", "lo", "hi", "step", "default", "choices", "help",
                              "domain"}) {
        EXPECT_TRUE(p.contains(key)) << m["name"] << " parameter lacks " << key;
      }
      EXPECT_LE(p["lo"].get<double>(), p["default"].get<double>()) << p["name"];
      EXPECT_GE(p["hi"].get<double>(), p["default"].get<double>()) << p["name"];
    }
    if (m["name"] == "opencv-bm") {
      const auto it = std::find_if(m["parameters"].begin(), m["parameters"].end(),
                                   [](const auto& p) { return p["name"] == "blockSize"; });
      ASSERT_NE(it, m["parameters"].end());
      EXPECT_EQ((*it)["kind"], "odd");
      EXPECT_EQ((*it)["lo"], 5);
      EXPECT_EQ((*it)["hi"], 255);
    }
  }
  for (const auto& m : j["metrics"]) {
    metrics.insert(m["name"].get<std::string>());
    EXPECT_TRUE(m["direction"] == "minimize" || m["direction"] == "maximize") << m["name"];
    EXPECT_TRUE(m["unit"].is_string());
    if (m["name"] == "gt-bad-2") {
      EXPECT_TRUE(m["needs_ground_truth"].get<bool>());
    }
    if (m["name"] == "p8-entropy") {
      EXPECT_FALSE(m["needs_ground_truth"].get<bool>());
      EXPECT_EQ(m["direction"], "minimize");
    }
  }
  for (const auto& s : j["scenes"]) scenes.insert(s["name"].get<std::string>());
  EXPECT_TRUE(matchers.count("opencv-bm") && matchers.count("opencv-sgbm"));
  for (const char* m : {"p8-entropy", "voxel-count", "density", "gt-bad-2", "gt-epe"}) {
    EXPECT_TRUE(metrics.count(m)) << m;
  }
  EXPECT_TRUE(scenes.count("synthetic") && scenes.count("files"));
}

// ---- match ------------------------------------------------------------------------------------

// A matcher without costs gets the disparity-only model, and the report says so.
TEST(CliMatchTest, AMatcherWithoutCostsGetsTheDisparityOnlyModel) {
  const fs::path out = MakeTempDir("cli-match-sgbm");
  const CommandResult r = RunCli(std::string("match ") + kScene +
                                 " --matcher opencv-sgbm --set numDisparities=32 --out " +
                                 Quote(out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("confidence: confidence-sgbm.yml (disparity-only features: "
                                  "opencv-sgbm exposes no matching costs)"));
  EXPECT_EQ(ReadJson(out / "metrics.json")["confidence_model"]["file"], "confidence-sgbm.yml");
}

TEST(CliMatchTest, WritesEveryFileWithSaneMetrics) {
  const fs::path out = MakeTempDir("cli-match");
  const CommandResult r = RunCli(std::string("match ") + kScene + " " + kBm + " --out " +
                                 Quote(out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("horopter: "));
  EXPECT_THAT(r.output, HasSubstr("scene default"));
  for (const char* f : {"disparity.pfm", "disparity.png", "disparity_color.png",
                        "segmentation.png", "confidence.png", "cloud.ply", "metrics.json"}) {
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  }
  // Nothing else, in particular no temporary left by the atomic writes.
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 7);
  // opencv-bm's costs come from its twin fast-bm: the report names the cost model.
  EXPECT_THAT(r.output, HasSubstr("confidence: confidence-bm-costs.yml (disparity and "
                                  "matching-cost features)"));
  // The segmentation is binary and has the image's size.
  const cv::Mat seg = cv::imread((out / "segmentation.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(seg.type(), CV_8UC1);
  EXPECT_EQ(seg.size(), cv::Size(160, 120));
  EXPECT_EQ(static_cast<std::size_t>(cv::countNonZero(seg == 255) + cv::countNonZero(seg == 0)),
            seg.total());
  EXPECT_GT(cv::countNonZero(seg), 0);

  const nlohmann::json j = ReadJson(out / "metrics.json");
  EXPECT_EQ(j["scene"], "synthetic:width=160,height=120");
  EXPECT_EQ(j["matcher"], "opencv-bm");
  EXPECT_EQ(j["parameters"]["numDisparities"], 32);
  EXPECT_EQ(j["parameters"]["blockSize"], 11);
  EXPECT_EQ(j["parameters"]["uniquenessRatio"], 15);  // A default.
  EXPECT_EQ(j["image_size"], nlohmann::json({160, 120}));
  EXPECT_EQ(j["roi"], nlohmann::json({0, 0, 160, 120}));
  ASSERT_TRUE(j["horopter"].is_object());
  EXPECT_LT(j["horopter"]["dmin_px"].get<double>(), j["horopter"]["dmax_px"].get<double>());
  EXPECT_GE(j["seconds"].get<double>(), 0.0);
  const auto& m = j["metrics"];
  for (const char* pct : {"gt-bad-2", "gt-bad-1", "density", "gt-density"}) {
    ASSERT_TRUE(m[pct].is_number()) << pct << ": " << j.dump();
    EXPECT_GE(m[pct].get<double>(), 0.0) << pct;
    EXPECT_LE(m[pct].get<double>(), 100.0) << pct;
  }
  // A finer threshold counts at least as many bad pixels.
  EXPECT_GE(m["gt-bad-1"].get<double>(), m["gt-bad-2"].get<double>());
  EXPECT_GE(m["gt-epe"].get<double>(), 0.0);
  EXPECT_GE(m["p8-entropy"].get<double>(), 0.0);
  EXPECT_GT(m["voxel-count"].get<double>(), 0.0);
  // Block matching on this textured scene fills a fair share of the image, with few errors.
  EXPECT_GT(m["density"].get<double>(), 20.0);
  EXPECT_LT(m["gt-err-2"].get<double>(), 20.0);

  // disparity.png reads back as 256·d wherever the PFM has a disparity in (0, 256) px.
  const cv::Mat png = cv::imread((out / "disparity.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat pfm = ReadPfm(out / "disparity.pfm");
  ASSERT_EQ(png.type(), CV_16UC1);
  ASSERT_EQ(png.size(), cv::Size(160, 120));
  ASSERT_EQ(pfm.size(), png.size());
  int finite = 0, positive = 0;
  for (int y = 0; y < png.rows; ++y) {
    for (int x = 0; x < png.cols; ++x) {
      const float d = pfm.at<float>(y, x);
      const int stored = png.at<std::uint16_t>(y, x);
      ASSERT_TRUE(std::isfinite(d) || (std::isinf(d) && d > 0)) << x << "," << y << ": " << d;
      if (std::isinf(d)) {
        EXPECT_EQ(stored, 0) << x << "," << y;
        continue;
      }
      ++finite;
      if (d > 0.0f) {
        EXPECT_NEAR(stored / 256.0, d, 0.5 / 256.0 + 1e-6) << x << "," << y;
        ++positive;
      }
    }
  }
  // The PFM has a number exactly where the matcher found a disparity (the ROI is the image).
  EXPECT_EQ(finite, j["valid_pixels"].get<int>());
  EXPECT_GT(positive, 1000);
  // Density is valid pixels over the ROI, the same count as the PFM's finite pixels.
  EXPECT_NEAR(m["density"].get<double>(), 100.0 * j["valid_pixels"].get<double>() / (160 * 120),
              1e-9);

  const std::string ply = ReadAll(out / "cloud.ply");
  EXPECT_EQ(ply.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_THAT(ply, HasSubstr("element vertex " + std::to_string(j["cloud_points"].get<long>()) +
                             "\n"));
}

TEST(CliMatchTest, HoropterFlagLimitsTheCloud) {
  const fs::path all = MakeTempDir("cli-cloud-all");
  const fs::path band = MakeTempDir("cli-cloud-band");
  const std::string base = std::string("match ") + kScene + " " + kBm;
  const CommandResult r1 = RunCli(base + " --out " + Quote(all));
  const CommandResult r2 = RunCli(base + " --horopter-px 10:16 --out " + Quote(band));
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  const nlohmann::json j1 = ReadJson(all / "metrics.json");
  const nlohmann::json j2 = ReadJson(band / "metrics.json");
  EXPECT_EQ(j2["horopter"]["source"], "--horopter-px");
  EXPECT_EQ(j2["horopter"]["dmin_px"], 10.0);
  EXPECT_GT(j2["cloud_points"].get<long>(), 0);
  EXPECT_LT(j2["cloud_points"].get<long>(), j1["cloud_points"].get<long>());
}

TEST(CliMatchTest, RoiIsReportedAndBoundsDensity) {
  const fs::path out = MakeTempDir("cli-roi");
  const CommandResult r = RunCli(std::string("match ") + kScene + " " + kBm +
                                 " --roi 60,20,80,60 --metric density --out " + Quote(out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = ReadJson(out / "metrics.json");
  EXPECT_EQ(j["roi"], nlohmann::json({60, 20, 80, 60}));
  ASSERT_EQ(j["metrics"].size(), 1u);
  EXPECT_NEAR(j["metrics"]["density"].get<double>(),
              100.0 * j["valid_pixels"].get<double>() / (80 * 60), 1e-9);
}

TEST(CliMatchTest, ConfigFileThenSetInOrder) {
  const fs::path dir = MakeTempDir("cli-config");
  // A file exactly as OpenCV writes it (Algorithm::save wraps the keys in a named node).
  cv::StereoBM::create(32, 13)->save((dir / "bm.yml").string());
  const CommandResult r = RunCli(std::string("match ") + kScene + " --config " +
                                 Quote(dir / "bm.yml") +
                                 " --set uniquenessRatio=3 --set uniquenessRatio=7 --out " +
                                 Quote(dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = ReadJson(dir / "out" / "metrics.json");
  EXPECT_EQ(j["matcher"], "opencv-bm");  // From the file's name tag StereoMatcher.BM.
  EXPECT_EQ(j["parameters"]["numDisparities"], 32);
  EXPECT_EQ(j["parameters"]["blockSize"], 13);
  EXPECT_EQ(j["parameters"]["uniquenessRatio"], 7);  // The later --set wins.

  std::ofstream(dir / "mine.yml") << "matcher: opencv-bm\nparameters:\n  numDisparities: 16\n"
                                     "  blockSize: 9\n  preFilterType: NORMALIZED_RESPONSE\n";
  const CommandResult r2 = RunCli(std::string("match ") + kScene + " --config " +
                                  Quote(dir / "mine.yml") + " --out " + Quote(dir / "out2"));
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  const nlohmann::json j2 = ReadJson(dir / "out2" / "metrics.json");
  EXPECT_EQ(j2["parameters"]["blockSize"], 9);
  EXPECT_EQ(j2["parameters"]["preFilterType"], 0);

  std::ofstream(dir / "bad.yml") << "matcher: opencv-bm\nparameters:\n  blockSiz: 9\n";
  const CommandResult r3 = RunCli(std::string("match ") + kScene + " --config " +
                                  Quote(dir / "bad.yml") + " --out " + Quote(dir / "out3"));
  EXPECT_NE(r3.exit_code, 0);
  EXPECT_THAT(r3.output, HasSubstr("bad.yml"));
  EXPECT_THAT(r3.output, HasSubstr("'blockSiz'"));
}

// ---- sweep ------------------------------------------------------------------------------------

TEST(CliSweepTest, WritesCsvWithHeaderAndOneRowPerPoint) {
  const fs::path out = MakeTempDir("cli-sweep");
  const CommandResult r = RunCli(std::string("sweep ") + kScene + " " + kBm +
                                 " --actuator uniquenessRatio=0:30:10 --no-plot --out " +
                                 Quote(out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rows = ReadCsv(out / "sweep.csv");
  ASSERT_EQ(rows.size(), 5u);  // Header and 4 points.
  const auto& header = rows[0];
  EXPECT_EQ(header.front(), "uniquenessRatio");
  EXPECT_EQ(header.back(), "status");
  // Every applicable metric by default, among them GT and GT-free ones.
  EXPECT_THAT(header, ::testing::Contains("gt-bad-2"));
  EXPECT_THAT(header, ::testing::Contains("p8-entropy"));
  const std::vector<std::string> values = {"0", "10", "20", "30"};
  for (std::size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), header.size());
    EXPECT_EQ(rows[i][0], values[i - 1]);
    EXPECT_EQ(rows[i].back(), "ok");
  }
  // A stricter uniqueness test keeps fewer pixels.
  const auto density = std::find(header.begin(), header.end(), "density") - header.begin();
  EXPECT_GT(std::stod(rows[1][density]), std::stod(rows[4][density]));

  const nlohmann::json j = ReadJson(out / "sweep.json");
  EXPECT_EQ(j["points"], 4);
  EXPECT_EQ(j["actuators"][0]["values"], nlohmann::json({0, 10, 20, 30}));
  EXPECT_EQ(j["fixed_parameters"]["blockSize"], 11);
  EXPECT_FALSE(j["fixed_parameters"].contains("uniquenessRatio"));
  // The best density is the largest in the CSV, at uniquenessRatio 0.
  EXPECT_EQ(j["best"]["density"]["direction"], "maximize");
  EXPECT_EQ(j["best"]["density"]["parameters"]["uniquenessRatio"], 0);
  EXPECT_NEAR(j["best"]["density"]["value"].get<double>(), std::stod(rows[1][density]), 1e-6);
}

TEST(CliSweepTest, ParallelEqualsSerial) {
  const fs::path serial = MakeTempDir("cli-sweep-1");
  const fs::path parallel = MakeTempDir("cli-sweep-2");
  const std::string base = std::string("sweep ") + kScene + " " + kBm +
                           " --actuator uniquenessRatio=0:30:10 --actuator textureThreshold=0:40:20"
                           " --metric gt-bad-2 --metric p8-entropy --metric density --no-plot";
  const CommandResult r1 = RunCli(base + " --threads 1 --out " + Quote(serial));
  const CommandResult r2 = RunCli(base + " --threads 2 --out " + Quote(parallel));
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  const std::string csv = ReadAll(serial / "sweep.csv");
  EXPECT_EQ(csv, ReadAll(parallel / "sweep.csv"));
  const auto rows = ReadCsv(serial / "sweep.csv");
  ASSERT_EQ(rows.size(), 13u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"uniquenessRatio", "textureThreshold", "gt-bad-2",
                                               "p8-entropy", "density", "status"}));
  // Grid order: the first actuator varies slowest.
  EXPECT_EQ(rows[1][0], "0");
  EXPECT_EQ(rows[1][1], "0");
  EXPECT_EQ(rows[2][1], "20");
  EXPECT_EQ(rows[4][0], "10");
}

TEST(CliSweepTest, PointsBreakingARuleAreRowsNotCrashes) {
  const fs::path out = MakeTempDir("cli-sweep-rule");
  // numDisparities 160 leaves no valid column in a 160 px wide image.
  const CommandResult r = RunCli(std::string("sweep ") + kScene +
                                 " --matcher opencv-bm --set blockSize=11"
                                 " --actuator numDisparities=16:160:144 --metric density"
                                 " --no-plot --out " + Quote(out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rows = ReadCsv(out / "sweep.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][2], "ok");
  EXPECT_EQ(rows[2][0], "160");
  EXPECT_EQ(rows[2][1], "");  // Empty metric cell.
  EXPECT_THAT(rows[2][2], HasSubstr("error"));
  EXPECT_THAT(rows[2][2], HasSubstr("numDisparities"));
  EXPECT_EQ(ReadJson(out / "sweep.json")["failed_points"], 1);
}

TEST(CliMatchTest, SimdLevelComesFromTheEnvironmentAndABadOneIsAnError) {
  const fs::path out = MakeTempDir("cli-simd");
  const std::string args = std::string("match ") + kScene + " " + kBm + " --out ";
  CommandResult r = RunCliWithEnv("STEREOLOOP_SIMD=baseline", args + Quote(out / "baseline"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCliWithEnv("STEREOLOOP_SIMD=avx512", args + Quote(out / "bad"));
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("STEREOLOOP_SIMD='avx512'"));
  EXPECT_THAT(r.output, HasSubstr("baseline or avx2"));
  // The same metrics whatever the level (the kernels agree bit for bit).
  r = RunCli(args + Quote(out / "best"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(ReadJson(out / "baseline" / "metrics.json")["metrics"],
            ReadJson(out / "best" / "metrics.json")["metrics"]);
}

TEST(CliSweepTest, PlotIsOptionalAndItsAbsenceOnlyWarns) {
  const fs::path out = MakeTempDir("cli-sweep-plot");
  const std::string args = std::string("sweep ") + kScene + " " + kBm +
                           " --actuator uniquenessRatio=0:20:10 --metric density --out ";
  const CommandResult r = RunCliWithEnv("STEREOLOOP_PYTHON=/nonexistent/python3",
                                        args + Quote(out / "a"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("warning: no sweep.png"));
  EXPECT_THAT(r.output, HasSubstr("/nonexistent/python3"));
  EXPECT_TRUE(fs::is_regular_file(out / "a" / "sweep.csv"));
  EXPECT_FALSE(fs::exists(out / "a" / "sweep.png"));
  // sweep.csv, sweep.json and the journal of finished points (sweep.journal.jsonl).
  EXPECT_EQ(std::distance(fs::directory_iterator(out / "a"), fs::directory_iterator()), 3);
  EXPECT_TRUE(fs::is_regular_file(out / "a" / "sweep.journal.jsonl"));

  // With the system interpreter the PNG appears, unless matplotlib is missing, which is said.
  const CommandResult r2 = RunCli(args + Quote(out / "b"));
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  if (fs::exists(out / "b" / "sweep.png")) {
    const cv::Mat png = cv::imread((out / "b" / "sweep.png").string());
    EXPECT_GT(png.cols, 100);
    EXPECT_THAT(r2.output, Not(HasSubstr("warning")));
  } else {
    EXPECT_THAT(r2.output, HasSubstr("matplotlib"));
  }
}

// ---- bad input --------------------------------------------------------------------------------

struct Failure {
  int exit_code;
  std::string output;
};

Failure ExpectFailure(const std::string& args) {
  const CommandResult r = RunCli(args);
  EXPECT_NE(r.exit_code, 0) << args << "\n" << r.output;
  EXPECT_THAT(r.output, HasSubstr("stereoloop"));
  EXPECT_THAT(r.output, HasSubstr("error"));
  // Neither a crash nor an uncaught exception.
  EXPECT_LT(r.exit_code, 128) << r.output;
  EXPECT_THAT(r.output, Not(HasSubstr("terminate called")));
  return {r.exit_code, r.output};
}

TEST(CliErrorsTest, MissingFile) {
  const fs::path out = MakeTempDir("cli-err");
  const Failure f = ExpectFailure("match --left /nonexistent/left.png --right /nonexistent/r.png " +
                                  std::string(kBm) + " --out " + Quote(out));
  EXPECT_EQ(f.exit_code, 1);
  EXPECT_THAT(f.output, HasSubstr("/nonexistent/left.png"));
}

TEST(CliErrorsTest, LeftRightSizeMismatch) {
  const fs::path dir = MakeTempDir("cli-size");
  WritePair(dir, {64, 48}, {80, 48}, CV_8UC1);
  const Failure f = ExpectFailure("match " + FilesScene(dir) + " " + kBm + " --out " +
                                  Quote(dir / "out"));
  EXPECT_THAT(f.output, HasSubstr("64x48"));
  EXPECT_THAT(f.output, HasSubstr("80x48"));
}

TEST(CliErrorsTest, ColourAnd16BitInputAreConvertedWithANote) {
  for (const int type : {CV_8UC3, CV_16UC1}) {
    const fs::path dir = MakeTempDir("cli-convert");
    WritePair(dir, {96, 64}, {96, 64}, type);
    const CommandResult r = RunCli("match " + FilesScene(dir) +
                                   " --matcher opencv-bm --set numDisparities=16 --set blockSize=9"
                                   " --out " + Quote(dir / "out"));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("note: converted"));
    EXPECT_THAT(r.output, HasSubstr(type == CV_16UC1 ? "16-bit" : "colour"));
    // No camera: no cloud, and the report says why.
    EXPECT_FALSE(fs::exists(dir / "out" / "cloud.ply"));
    EXPECT_THAT(r.output, HasSubstr("no cloud.ply"));
    EXPECT_TRUE(fs::exists(dir / "out" / "metrics.json"));
  }
}

TEST(CliErrorsTest, ImageSmallerThanTheBlock) {
  const fs::path dir = MakeTempDir("cli-tiny");
  WritePair(dir, {8, 8}, {8, 8}, CV_8UC1, 1);
  const Failure f = ExpectFailure("match " + FilesScene(dir) +
                                  " --matcher opencv-bm --set numDisparities=16 --set blockSize=21"
                                  " --out " + Quote(dir / "out"));
  EXPECT_EQ(f.exit_code, 1);
  EXPECT_THAT(f.output, HasSubstr("blockSize"));
}

TEST(CliErrorsTest, ParameterOutsideItsDomain) {
  const fs::path out = MakeTempDir("cli-err");
  const Failure f = ExpectFailure(std::string("match ") + kScene +
                                  " --matcher opencv-bm --set blockSize=4 --out " + Quote(out));
  EXPECT_THAT(f.output, HasSubstr("blockSize = 4: must be odd, 5..255"));
}

TEST(CliErrorsTest, UnknownNamesListTheKnownOnes) {
  const fs::path out = MakeTempDir("cli-err");
  const std::string o = " --out " + Quote(out);
  Failure f = ExpectFailure(std::string("match ") + kScene + " --matcher no-such-matcher" + o);
  EXPECT_THAT(f.output, HasSubstr("unknown matcher 'no-such-matcher'"));
  EXPECT_THAT(f.output, HasSubstr("opencv-bm"));
  f = ExpectFailure(std::string("match ") + kScene + " " + kBm + " --metric no-such-metric" + o);
  EXPECT_THAT(f.output, HasSubstr("unknown metric 'no-such-metric'"));
  EXPECT_THAT(f.output, HasSubstr("p8-entropy"));
  f = ExpectFailure(std::string("match ") + kScene + " " + kBm + " --set blokSize=5" + o);
  EXPECT_THAT(f.output, HasSubstr("blokSize"));
  EXPECT_THAT(f.output, HasSubstr("uniquenessRatio"));
  f = ExpectFailure(std::string("match --scene no-such-scene ") + kBm + o);
  EXPECT_THAT(f.output, HasSubstr("no-such-scene"));
  EXPECT_THAT(f.output, HasSubstr("synthetic"));
  f = ExpectFailure("no-such-command");
  EXPECT_EQ(f.exit_code, 2);
  EXPECT_THAT(f.output, HasSubstr("sweep"));
}

TEST(CliErrorsTest, MetricHoropterNeedsACamera) {
  const fs::path dir = MakeTempDir("cli-nocam");
  WritePair(dir, {96, 64}, {96, 64}, CV_8UC1);
  const Failure f = ExpectFailure("match " + FilesScene(dir) +
                                  " --matcher opencv-bm --set numDisparities=16 --set blockSize=9"
                                  " --horopter-m 1:2 --out " + Quote(dir / "out"));
  EXPECT_THAT(f.output, HasSubstr("--horopter-m"));
  EXPECT_THAT(f.output, HasSubstr("camera"));
}

TEST(CliErrorsTest, MalformedFlagsAreUsageErrors) {
  const fs::path out = MakeTempDir("cli-usage");
  const std::string o = " --out " + Quote(out);
  Failure f = ExpectFailure(std::string("match ") + kScene + " --matcher opencv-bm --set blockSize" + o);
  EXPECT_EQ(f.exit_code, 2);
  EXPECT_THAT(f.output, HasSubstr("NAME=VALUE"));
  f = ExpectFailure(std::string("match ") + kScene + " --matcher opencv-bm --set blockSize=abc" + o);
  EXPECT_THAT(f.output, HasSubstr("abc"));
  EXPECT_THAT(f.output, HasSubstr("blockSize"));
  f = ExpectFailure(std::string("match ") + kScene + " " + kBm + " --no-such-flag" + o);
  EXPECT_EQ(f.exit_code, 2);
  EXPECT_THAT(f.output, HasSubstr("--no-such-flag"));
  f = ExpectFailure("match --right x.png " + std::string(kBm) + o);
  EXPECT_EQ(f.exit_code, 2);
  EXPECT_THAT(f.output, HasSubstr("--left"));
  f = ExpectFailure(std::string("match ") + kScene + " --left a.png --right b.png " + kBm + o);
  EXPECT_EQ(f.exit_code, 2);
  f = ExpectFailure(std::string("match ") + kScene + " " + kBm +
                    " --horopter-px 1:5 --horopter-m 1:2" + o);
  EXPECT_EQ(f.exit_code, 2);
  EXPECT_THAT(f.output, HasSubstr("at most one"));
  f = ExpectFailure(std::string("match ") + kScene + " " + kBm + " --roi 0,0,500,50" + o);
  EXPECT_THAT(f.output, HasSubstr("--roi"));
}

TEST(CliErrorsTest, MalformedActuators) {
  const fs::path out = MakeTempDir("cli-act");
  const std::string base = std::string("sweep ") + kScene + " " + kBm + " --no-plot --out " +
                           Quote(out) + " --actuator ";
  Failure f = ExpectFailure(base + "uniquenessRatio=5");
  EXPECT_EQ(f.exit_code, 2);
  EXPECT_THAT(f.output, HasSubstr("LO:HI"));
  f = ExpectFailure(base + "uniquenessRatio=9:3");
  EXPECT_THAT(f.output, HasSubstr("LO must not exceed HI"));
  f = ExpectFailure(base + "uniquenessRatio=0:9:0");
  EXPECT_THAT(f.output, HasSubstr("STEP must be > 0"));
  f = ExpectFailure(base + "noSuchParameter=0:9");
  EXPECT_THAT(f.output, HasSubstr("noSuchParameter"));
  EXPECT_THAT(f.output, HasSubstr("uniquenessRatio"));
  f = ExpectFailure(base + "blockSize=3:9");
  EXPECT_THAT(f.output, HasSubstr("must be odd, 5..255"));
  f = ExpectFailure(base + "blockSize=5:9 --actuator blockSize=5:11");
  EXPECT_THAT(f.output, HasSubstr("twice"));
  f = ExpectFailure(base + "uniquenessRatio=0:100 --actuator textureThreshold=0:10000");
  EXPECT_THAT(f.output, HasSubstr("coarser"));
}

TEST(CliErrorsTest, UnwritableOutputFolder) {
  const fs::path dir = MakeTempDir("cli-out");
  std::ofstream(dir / "file") << "x";
  for (const fs::path& out : {fs::path("/proc/stereoloop-x"), dir / "file" / "sub"}) {
    const Failure f = ExpectFailure(std::string("match ") + kScene + " " + kBm + " --out " +
                                    Quote(out));
    EXPECT_THAT(f.output, HasSubstr(out.string()));
    EXPECT_THAT(f.output, HasSubstr("output folder"));
  }
}

// ---- external plugins -------------------------------------------------------------------------

TEST(CliPluginModuleTest, ToyMetricIsListedAndReported) {
  const std::string env = "STEREOLOOP_PLUGIN_PATH=" + Quote(ToyPluginDir());
  const CommandResult r = RunCliWithEnv(env, "plugins");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("toy-valid-count"));
  EXPECT_THAT(r.output, HasSubstr((ToyPluginDir() / "stereoloop_toy_metric.so").string()));

  const fs::path out = MakeTempDir("cli-toy");
  const CommandResult m = RunCliWithEnv(env, std::string("match ") + kScene + " " + kBm +
                                                 " --out " + Quote(out));
  ASSERT_EQ(m.exit_code, 0) << m.output;
  const nlohmann::json j = ReadJson(out / "metrics.json");
  ASSERT_TRUE(j["metrics"].contains("toy-valid-count")) << j.dump();
  // The toy counts valid ROI pixels, which metrics.json also reports.
  EXPECT_EQ(j["metrics"]["toy-valid-count"].get<double>(), j["valid_pixels"].get<double>());
}

TEST(CliPluginModuleTest, BadPluginPathIsAClearError) {
  const fs::path dir = MakeTempDir("cli-badplugin");
  // A shared library that is no plugin module (the core library itself), and a file that is not
  // a shared library at all.
  const fs::path core = CliPath().parent_path().parent_path() / "lib" / "libstereoloop.so";
  ASSERT_TRUE(fs::exists(core)) << core;
  fs::create_directories(dir / "notplugin");
  fs::create_symlink(core, dir / "notplugin" / "libnotplugin.so");
  fs::create_directories(dir / "garbage");
  std::ofstream(dir / "garbage" / "broken.so") << "not an ELF file";

  CommandResult r = RunCliWithEnv("STEREOLOOP_PLUGIN_PATH=" + Quote(dir / "notplugin"), "plugins");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("not a stereoloop plugin module"));

  r = RunCliWithEnv("STEREOLOOP_PLUGIN_PATH=" + Quote(dir / "garbage"), "plugins");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("broken.so"));

  r = RunCliWithEnv("STEREOLOOP_PLUGIN_PATH=" + Quote(dir / "missing"), "plugins");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr((dir / "missing").string()));
  EXPECT_THAT(r.output, HasSubstr("not a folder"));
}

}  // namespace
}  // namespace stereoloop::testing
