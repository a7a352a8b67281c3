// Reading warm starts (warm_start.h) and the CSV reader beneath it.
#include "stereoloop/experiments/warm_start.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "stereoloop/error.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/matcher.h"
#include "stereoloop/registry.h"
#include "test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace stereoloop::experiments {
namespace {

std::vector<Actuator> BmActuators() {
  const auto m = MatcherRegistry::Instance().Create("opencv-bm");
  return {Actuator::Parse("uniquenessRatio=0:50", m->Spec()),
          Actuator::Parse("blockSize=7:35", m->Spec())};
}

fs::path Write(const fs::path& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir / name) << text;
  return dir / name;
}

TEST(CsvTest, ParsesQuotedFieldsAndLineEnds) {
  std::vector<std::vector<std::string>> rows;
  ASSERT_TRUE(ParseCsv("a,b,c\r\n1,\"x, \"\"y\"\"\",\n2,,3\n", &rows));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1], (std::vector<std::string>{"1", "x, \"y\"", ""}));
  EXPECT_EQ(rows[2], (std::vector<std::string>{"2", "", "3"}));
  EXPECT_FALSE(ParseCsv("a,\"open\n", &rows));
  EXPECT_FALSE(ParseCsv("a,\"q\"x\n", &rows));
}

TEST(WarmStartTest, TraceGivesItsLowestCostPointsOnce) {
  const fs::path dir = testing::MakeTempDir("warm-trace");
  const fs::path f = Write(dir, "trace.csv",
                           "index,frame,uniquenessRatio,blockSize,density,cost,feasible\n"
                           "0,0,15,21,60,0.5,1\n"
                           "1,0,5,15,70,0.2,1\n"
                           "2,0,5,15,70,0.2,1\n"  // A memo hit: once.
                           "3,0,0,9,80,0.3,0\n"
                           "4,0,30,31,50,0.9,1\n");
  const WarmStart w = ReadWarmStart(f, "opencv-bm", BmActuators(), 3);
  EXPECT_EQ(w.kind, "trace");
  ASSERT_EQ(w.points.size(), 3u);
  EXPECT_EQ(w.points[0], (ParameterSet{{"uniquenessRatio", 5}, {"blockSize", 15}}));
  EXPECT_EQ(w.points[1], (ParameterSet{{"uniquenessRatio", 0}, {"blockSize", 9}}));
  EXPECT_EQ(w.points[2], (ParameterSet{{"uniquenessRatio", 15}, {"blockSize", 21}}));
  // A CSV without a cost column is a list of points, in its order.
  const WarmStart p = ReadWarmStart(Write(dir, "p.csv", "blockSize,uniquenessRatio\n9,1\n11,2\n"),
                                    "opencv-bm", BmActuators(), 10);
  EXPECT_EQ(p.kind, "points");
  ASSERT_EQ(p.points.size(), 2u);
  EXPECT_EQ(p.points[1].at("blockSize"), 11);
  EXPECT_THROW(ReadWarmStart(Write(dir, "n.csv", "blockSize,uniquenessRatio\n9,x\n"), "opencv-bm",
                             BmActuators(), 10),
               IoError);
  try {
    ReadWarmStart(Write(dir, "m.csv", "uniquenessRatio,cost\n1,0.5\n"), "opencv-bm",
                  BmActuators(), 10);
    FAIL() << "a table without an actuator's column";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("has no column 'blockSize'"));
  }
}

TEST(WarmStartTest, TraceBesideAResultOfAnotherMatcherIsRefused) {
  const fs::path dir = testing::MakeTempDir("warm-trace-matcher");
  const fs::path f = Write(dir, "trace.csv", "index,uniquenessRatio,blockSize,cost\n0,5,9,0.1\n");
  Write(dir, "result.json", R"({"matcher": "opencv-sgbm", "cost": 0.1})");
  try {
    ReadWarmStart(f, "opencv-bm", BmActuators(), 3);
    FAIL() << "a trace of another matcher";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("tuned matcher 'opencv-sgbm', but this run tunes 'opencv-bm'"));
  }
  EXPECT_EQ(ReadWarmStart(f, "opencv-sgbm", BmActuators(), 3).points.size(), 1u);
}

TEST(WarmStartTest, JsonListsAndTheirMatcher) {
  const fs::path dir = testing::MakeTempDir("warm-json");
  const WarmStart w = ReadWarmStart(
      Write(dir, "a.json", R"([{"uniquenessRatio": 3, "blockSize": 9}, {"uniquenessRatio": 4, "blockSize": 11}])"),
      "opencv-bm", BmActuators(), 10);
  EXPECT_EQ(w.kind, "points");
  EXPECT_EQ(w.points.size(), 2u);
  const fs::path other = Write(
      dir, "b.json", R"({"matcher": "opencv-sgbm", "points": [{"uniquenessRatio": 3, "blockSize": 9}]})");
  EXPECT_THROW(ReadWarmStart(other, "opencv-bm", BmActuators(), 10), InvalidArgument);
  // A parameter of the matcher that is not an actuator: another actuator set.
  const fs::path wider = Write(
      dir, "c.json", R"([{"uniquenessRatio": 3, "blockSize": 9, "textureThreshold": 4}])");
  EXPECT_THROW(ReadWarmStart(wider, "opencv-bm", BmActuators(), 10), InvalidArgument);
  EXPECT_THROW(ReadWarmStart(Write(dir, "d.json", "[]"), "opencv-bm", BmActuators(), 10),
               InvalidArgument);
  EXPECT_THROW(ReadWarmStart(Write(dir, "e.json", R"({"x": 1})"), "opencv-bm", BmActuators(), 10),
               IoError);
  EXPECT_THROW(ReadWarmStart(Write(dir, "f.txt", "1,2"), "opencv-bm", BmActuators(), 10), IoError);
}

TEST(WarmStartTest, ConfigGivesItsParametersAtTheActuators) {
  const fs::path dir = testing::MakeTempDir("warm-config");
  const fs::path f = Write(dir, "best_config.yaml",
                           "version: 1\nmatcher: opencv-bm\nparameters:\n  uniquenessRatio: 7\n"
                           "  blockSize: 13\n  numDisparities: 64\n");
  const WarmStart w = ReadWarmStart(f, "opencv-bm", BmActuators(), 10);
  EXPECT_EQ(w.kind, "config");
  ASSERT_EQ(w.points.size(), 1u);
  EXPECT_EQ(w.points[0], (ParameterSet{{"uniquenessRatio", 7}, {"blockSize", 13}}));
  const fs::path partial = Write(dir, "p.yaml",
                                 "version: 1\nmatcher: opencv-bm\nparameters:\n  blockSize: 13\n");
  EXPECT_THROW(ReadWarmStart(partial, "opencv-bm", BmActuators(), 10), InvalidArgument);
}

}  // namespace
}  // namespace stereoloop::experiments
