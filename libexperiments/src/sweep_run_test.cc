// The sweep engine through its library API: SweepOptions::IsValid's messages, and a tiny sweep on
// the synthetic scene (its files, one row per grid point, the best point per metric, resuming).
#include "stereoloop/experiments/sweep_run.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "stereoloop/error.h"
#include "test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

namespace stereoloop::experiments {
namespace {

// A 3 x 2 grid on a small synthetic scene: quick enough for a unit test.
SweepOptions TinySweep(const fs::path& out) {
  SweepOptions options;
  options.scene.scene = "synthetic:width=160,height=120";
  options.matcher.matcher = "opencv-bm";
  options.matcher.set = {"numDisparities=32"};
  options.actuators = {"uniquenessRatio=0:20:10", "textureThreshold=0:10:10"};
  options.metrics = {"p8-entropy", "density"};
  options.out = out.string();
  options.threads = 2;
  options.no_plot = true;
  return options;
}

std::string Why(const SweepOptions& options) {
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  return error;
}

// sweep.csv as rows of cells (no quoting: the test's cells have no commas).
std::vector<std::vector<std::string>> ReadCsv(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

TEST(SweepOptionsTest, IsValidNamesTheViolatedConstraint) {
  const SweepOptions valid = TinySweep("out");
  std::string error;
  EXPECT_TRUE(valid.IsValid(&error)) << error;

  SweepOptions o = valid;
  o.actuators.clear();
  EXPECT_EQ(Why(o), "give at least one --actuator NAME=LO:HI[:STEP], e.g. uniquenessRatio=0:30:5");
  o = valid;
  o.out.clear();
  EXPECT_EQ(Why(o), "--out DIR is required (the folder the results go to)");
  o = valid;
  o.threads = -1;
  EXPECT_EQ(Why(o), "--threads -1: must be >= 1 (or 0 for all cores)");
  o = valid;
  o.actuators.push_back("blockSize=5-9");
  EXPECT_THAT(Why(o), StartsWith("--actuator 'blockSize=5-9'"));
  o = valid;
  o.scene.scene.clear();
  EXPECT_THAT(Why(o), StartsWith("no scene"));
  o = valid;
  o.matcher.matcher.clear();
  EXPECT_THAT(Why(o), StartsWith("no matcher"));
  o = valid;
  o.threads = 0;  // All cores.
  EXPECT_TRUE(o.IsValid(nullptr));
}

TEST(SweepRunTest, TinySweepWritesEveryPointAndTheBestOfEachColumn) {
  const fs::path out = testing::MakeTempDir("sweep-run");
  int plans = 0, resumes = 0;
  SweepCallbacks callbacks;
  callbacks.on_plan = [&](const SweepPlan& plan) {
    ++plans;
    EXPECT_EQ(plan.points, 6);
    ASSERT_EQ(plan.axes.size(), 2u);
    EXPECT_EQ(plan.axes[0].name, "uniquenessRatio");
    EXPECT_EQ(plan.axes[0].values, 3);
    EXPECT_EQ(plan.axes[1].values, 2);
    EXPECT_EQ(plan.threads, 2);
    EXPECT_EQ(plan.image_size, cv::Size(160, 120));
  };
  callbacks.on_resume = [&](const SweepResume& resume) {
    ++resumes;
    EXPECT_EQ(resume.resumed, 0);
    EXPECT_EQ(resume.to_evaluate, 6);
  };
  const SweepSummary summary = RunAndWriteSweep(TinySweep(out), callbacks);
  EXPECT_EQ(plans, 1);
  EXPECT_EQ(resumes, 1);
  EXPECT_EQ(summary.points, 6);
  EXPECT_EQ(summary.evaluated, 6);
  EXPECT_EQ(summary.resumed, 0);
  EXPECT_EQ(summary.failed, 0);
  EXPECT_TRUE(summary.warnings.empty());
  EXPECT_EQ(summary.written, (std::vector<std::string>{"sweep.csv", "sweep.json"}));
  for (const char* file : {"sweep.csv", "sweep.json", "sweep.journal.jsonl"}) {
    EXPECT_TRUE(fs::exists(out / file)) << file;
  }
  EXPECT_FALSE(fs::exists(out / "sweep.png"));

  const auto rows = ReadCsv(out / "sweep.csv");
  ASSERT_EQ(rows.size(), 1u + 6u);  // The header, then one row per grid point.
  EXPECT_EQ(rows[0], (std::vector<std::string>{"uniquenessRatio", "textureThreshold", "p8-entropy",
                                               "density", "status"}));
  ASSERT_EQ(summary.best.size(), 2u);
  for (std::size_t k = 0; k < summary.best.size(); ++k) {
    const SweepBest& best = summary.best[k];
    EXPECT_EQ(best.metric, rows[0][2 + k]);
    ASSERT_TRUE(best.found) << best.metric;
    std::vector<double> column;
    for (std::size_t r = 1; r < rows.size(); ++r) column.push_back(std::stod(rows[r][2 + k]));
    const double expected = best.direction == Direction::kMaximize
                                ? *std::max_element(column.begin(), column.end())
                                : *std::min_element(column.begin(), column.end());
    EXPECT_NEAR(best.value, expected, 1e-9 * std::max(1.0, std::abs(expected))) << best.metric;
    ASSERT_GE(best.row, 1);
    ASSERT_LT(best.row, static_cast<long>(rows.size()));
    EXPECT_DOUBLE_EQ(std::stod(rows[best.row][2 + k]), expected);
    ASSERT_EQ(best.point.size(), 2u);
    EXPECT_EQ(std::stod(rows[best.row][0]), best.point[0]);
    EXPECT_EQ(std::stod(rows[best.row][1]), best.point[1]);
    EXPECT_THAT(best.parameters, StartsWith("uniquenessRatio=" + rows[best.row][0] + " "));
  }
  EXPECT_EQ(summary.best[0].direction, Direction::kMinimize);  // p8-entropy.
  EXPECT_EQ(summary.best[1].direction, Direction::kMaximize);  // density.

  // The same sweep again: every point comes from the journal, the files are the same.
  const SweepSummary again = RunAndWriteSweep(TinySweep(out));
  EXPECT_EQ(again.resumed, 6);
  EXPECT_EQ(again.evaluated, 0);
  EXPECT_EQ(ReadCsv(out / "sweep.csv"), rows);
  fs::remove_all(out);
}

TEST(SweepRunTest, AParameterSweptTwiceIsAnError) {
  const fs::path out = testing::MakeTempDir("sweep-run-twice");
  SweepOptions options = TinySweep(out);
  options.actuators = {"uniquenessRatio=0:20:10", "uniquenessRatio=0:10"};
  try {
    RunAndWriteSweep(options);
    ADD_FAILURE() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("--actuator uniquenessRatio is given twice"));
  }
  fs::remove_all(out);
}

}  // namespace
}  // namespace stereoloop::experiments
