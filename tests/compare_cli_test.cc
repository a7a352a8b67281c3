// End-to-end tests of `stereoloop compare`: experiment-file validation, a tiny experiment's
// outputs, resume after an interrupted run, and shard + merge against an unsharded run.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "loop_cli_test_util.h"
#include "test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace stereoloop::testing {
namespace {

// Two small synthetic scenes (exact GT), BM on uniquenessRatio 0..30 (31 lattice values, all on
// the oracle's grid), a GT-free objective that uses lr-consistency and the default one, two
// controllers and a few evaluations: 2 x (1 baseline + 1 oracle + 2 x 2 tuning jobs) = 12 jobs.
constexpr const char* kTinyExperiment = R"(name: tiny
scenes:
  - synthetic:width=128,height=96,seed=1
  - {scene: "synthetic:width=128,height=96,seed=2,noise=3", name: noisy}
matchers:
  - {name: opencv-bm, set: {numDisparities: 16, blockSize: 9}}
actuators:
  - [uniquenessRatio=0:30]
objectives:
  - {expression: "outlier-fraction+lr-consistency", label: mix}
  - default
controllers:
  - es
  - {name: sweep, options: {allow_partial: true}}
budget: 6
seeds: [1]
oracle: {metric: gt-bad-2, max_points: 40}
)";
constexpr int kTinyJobs = 12;

CommandResult Compare(const std::string& args) { return RunCli("compare " + args); }

// The JSON lines of a file, with wall times removed (the only fields that differ between runs).
void StripTimes(nlohmann::json* j) {
  if (j->is_object()) {
    j->erase("wall_seconds");
    j->erase("seconds");
    for (auto& [key, value] : j->items()) StripTimes(&value);
  } else if (j->is_array()) {
    for (auto& value : *j) StripTimes(&value);
  }
}

std::vector<nlohmann::json> ReadLines(const fs::path& path) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(ReadAll(path));
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    lines.push_back(nlohmann::json::parse(line));
    StripTimes(&lines.back());
  }
  return lines;
}

// summary.csv without the wall-time column.
std::vector<std::map<std::string, std::string>> SummaryRows(const fs::path& path) {
  auto rows = ReadCsvTable(path).rows;
  for (auto& row : rows) row.erase("mean_wall_seconds");
  return rows;
}

// The unsharded, uninterrupted run every other test compares with (run once).
const fs::path& ReferenceRun() {
  static const fs::path out = [] {
    const fs::path dir = MakeTempDir("compare-reference");
    const fs::path file = WriteFile(dir, "tiny.yaml", kTinyExperiment);
    const CommandResult r =
        Compare(Quote(file) + " --out " + Quote(dir / "out") + " --jobs 2 --no-plot");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return dir / "out";
  }();
  return out;
}

TEST(CompareCliTest, BadExperimentFilesAreRejectedBeforeAnyJobWithFileKeyAndReason) {
  const fs::path dir = MakeTempDir("compare-bad");
  struct Case {
    std::string what, from, to, key;
  };
  const std::vector<Case> cases = {
      {"unknown top-level key", "budget: 6", "budgett: 6", "budgett: unknown key"},
      {"wrong type", "budget: 6", "budget: many", "budget: expected an integer"},
      {"unknown controller", "  - es\n", "  - nlop\n", "controllers[0]: unknown controller"},
      {"unknown controller option", "allow_partial: true", "allow_parcial: true", "controllers[1]"},
      {"unknown matcher", "name: opencv-bm", "name: opencv-bn", "matchers[0]: unknown matcher"},
      {"unknown parameter", "numDisparities: 16", "numDisparity: 16", "matchers[0]"},
      {"unknown actuator", "[uniquenessRatio=0:30]", "[uniqueness=0:30]", "actuators[0]"},
      {"unknown metric", "outlier-fraction+lr", "outlier-fractions+lr",
       "objectives[0]: --objective 'outlier-fractions+lr-consistency': unknown metric"},
      {"missing scene", "  - synthetic:width=128,height=96,seed=1\n", "  - no/such/folder\n",
       "scenes[0]: 'no/such/folder'"},
      {"bad scene spec", "seed=1\n", "seed=x\n", "scenes[0]"},
      {"unknown key in an entry", "{name: sweep,", "{nam: sweep,",
       "controllers[1].nam: unknown key"},
      {"non-GT oracle metric", "metric: gt-bad-2", "metric: density", "oracle.metric"},
      {"seeds and repeats", "seeds: [1]", "seeds: [1]\nrepeats: 2", "repeats"},
      {"scene set: unknown parameter", "name: noisy}", "name: noisy, set: {numDisparity: 32}}",
       "scenes[1].set: with matcher 'opencv-bm'"},
      {"scene set: bad value", "name: noisy}", "name: noisy, set: {numDisparities: 20}}",
       "scenes[1].set: with matcher 'opencv-bm': numDisparities = 20"},
  };
  for (const auto& c : cases) {
    std::string text = kTinyExperiment;
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.what;
    text.replace(at, c.from.size(), c.to);
    const fs::path file = WriteFile(dir, "bad.yaml", text);
    const fs::path out = dir / "out";
    const CommandResult r = Compare(Quote(file) + " --out " + Quote(out) + " --no-plot");
    EXPECT_EQ(r.exit_code, 2) << c.what << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(file.string() + ": ")) << c.what;
    EXPECT_THAT(r.output, HasSubstr(c.key)) << c.what;
    EXPECT_FALSE(fs::exists(out / "jobs")) << c.what << ": a job ran";
  }
  // Not YAML, no such file, and flag errors.
  const fs::path broken = WriteFile(dir, "broken.yaml", "scenes: [synthetic\n");
  EXPECT_EQ(Compare(Quote(broken) + " --out " + Quote(dir / "o")).exit_code, 2);
  EXPECT_EQ(Compare(Quote(dir / "missing.yaml") + " --out " + Quote(dir / "o")).exit_code, 2);
  const fs::path good = WriteFile(dir, "good.yaml", kTinyExperiment);
  EXPECT_EQ(Compare(Quote(good)).exit_code, 2);  // No --out.
  EXPECT_EQ(Compare(Quote(good) + " --out x --shard 2/2").exit_code, 2);
  EXPECT_EQ(Compare(Quote(good) + " --out x --merge y").exit_code, 2);
}

TEST(CompareCliTest, ShippedExampleIsValid) {
  const fs::path example = fs::path(STEREOLOOP_SOURCE_DIR) / "experiments/compare/example.yaml";
  DataPath("middlebury2001_2003/teddy");  // The example's real scene; fails loudly if missing.
  const fs::path out = MakeTempDir("compare-example") / "out";
  const CommandResult r = stereoloop::testing::Run("STEREOLOOP_DATA=" + Quote(DataDir()) + " " +
                                                   Quote(CliPath()) + " compare " + Quote(example) +
                                                   " --out " + Quote(out) + " --dry-run");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // 3 scenes x (1 baseline + 2 oracles + 2 actuator sets x 2 objectives x 3 controllers).
  EXPECT_THAT(r.output, HasSubstr("valid; 45 jobs (3 baselines, 6 oracles, 36 tuning)"));
  EXPECT_FALSE(fs::exists(out));
}

// A scene's `set` (its disparity range, say) applies over the matcher's in every job on it.
TEST(CompareCliTest, SceneSetAppliesToEveryJobOnThatSceneOnly) {
  const fs::path dir = MakeTempDir("compare-scene-set");
  const fs::path file = WriteFile(dir, "set.yaml", R"(name: scene-set
scenes:
  - synthetic:width=128,height=96,seed=1
  - {scene: "synthetic:width=128,height=96,seed=2", name: wide, set: {numDisparities: 32}}
matchers:
  - {name: fast-bm, set: {numDisparities: 16, blockSize: 9}}
actuators:
  - [uniquenessRatio=0:30]
objectives:
  - density
controllers:
  - es
budget: 3
oracle: {enabled: false}
baselines: {ros: false}
)");
  const CommandResult r = Compare(Quote(file) + " --out " + Quote(dir / "out") + " --no-plot");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  int seen = 0;
  for (const auto& l : ReadLines(dir / "out" / "results.jsonl")) {
    ASSERT_EQ(l.at("status"), "ok") << l.dump();
    const bool wide = l.at("inputs").at("scene").at("label") == "wide";
    const auto& parameters = l.at("kind") == "baseline"
                                 ? l.at("baselines").at("opencv-default").at("parameters")
                                 : l.at("best").at("parameters");
    EXPECT_EQ(parameters.at("numDisparities"), wide ? 32 : 16) << l.dump();
    EXPECT_EQ(parameters.at("blockSize"), 9);
    ++seen;
  }
  EXPECT_EQ(seen, 4);  // Per scene: one baseline, one loop.
}

TEST(CompareCliTest, TinyExperimentWritesRecordsResultsAndSummaries) {
  const fs::path& out = ReferenceRun();
  for (const char* f :
       {"results.jsonl", "summary.md", "summary.csv", "experiment.json", "experiment.yaml"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  EXPECT_FALSE(fs::exists(out / "per_scene.png"));  // --no-plot.
  const auto lines = ReadLines(out / "results.jsonl");
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kTinyJobs));
  std::map<std::string, int> kinds;
  std::map<std::string, nlohmann::json> baseline, oracle;
  for (const auto& l : lines) {
    ++kinds[l.at("kind")];
    EXPECT_EQ(l.at("status"), "ok") << l.dump();
    const std::string scene = l.at("inputs").at("scene").at("label");
    if (l.at("kind") == "baseline") baseline[scene] = l;
    if (l.at("kind") == "oracle") oracle[scene] = l;
  }
  EXPECT_EQ(kinds["baseline"], 2);
  EXPECT_EQ(kinds["oracle"], 2);
  EXPECT_EQ(kinds["loop"], 8);
  ASSERT_EQ(baseline.size(), 2u);
  ASSERT_TRUE(baseline.count("noisy"));

  // Baselines keep the experiment's fixed values; ROS's defaults differ from OpenCV's.
  const auto& b = baseline.at("noisy").at("baselines");
  EXPECT_EQ(b.at("opencv-default").at("parameters").at("numDisparities"), 16);
  EXPECT_EQ(b.at("opencv-default").at("parameters").at("blockSize"), 9);
  EXPECT_EQ(b.at("ros-default").at("parameters").at("uniquenessRatio"), 15);
  EXPECT_EQ(b.at("ros-default").at("parameters").at("speckleWindowSize"), 100);
  EXPECT_EQ(b.at("ros-default").at("parameters").at("numDisparities"), 16);
  EXPECT_TRUE(b.at("opencv-default").at("metrics").contains("gt-bad-2"));
  EXPECT_TRUE(b.at("opencv-default").at("metrics").contains("lr-consistency"));

  // The oracle sweeps every uniquenessRatio value and its best is the grid's minimum.
  for (const auto& [scene, o] : oracle) {
    EXPECT_EQ(o.at("grid_points"), 31) << scene;
    EXPECT_EQ(o.at("evaluations"), 31) << scene;
    const double best = o.at("gt");
    EXPECT_DOUBLE_EQ(best, o.at("best").at("metrics").at("gt-bad-2").get<double>());
  }
  for (const auto& l : lines) {
    if (l.at("kind") != "loop") continue;
    const std::string scene = l.at("inputs").at("scene").at("label");
    EXPECT_LE(l.at("evaluations").get<int>(), 6);
    EXPECT_TRUE(l.contains("termination"));
    ASSERT_FALSE(l.at("best").is_null()) << l.dump();
    const auto& metrics = l.at("best").at("metrics");
    for (const char* m : {"gt-bad-2", "gt-density", "lr-consistency", "photometric-error",
                          "photometric-census", "outlier-fraction", "p8-entropy"}) {
      EXPECT_TRUE(metrics.contains(m)) << m;
    }
    const double gt = l.at("gt");
    EXPECT_DOUBLE_EQ(gt, metrics.at("gt-bad-2").get<double>());
    // vs default: the same scene's baseline value, improvement = default - result (minimised).
    const double def =
        baseline.at(scene).at("baselines").at("opencv-default").at("metrics").at("gt-bad-2");
    EXPECT_DOUBLE_EQ(l.at("vs_default").at("opencv-default").at("value").get<double>(), def);
    EXPECT_NEAR(l.at("vs_default").at("opencv-default").at("improvement").get<double>(), def - gt,
                1e-9);
    // The oracle saw every point of this search space: nothing beats it.
    EXPECT_DOUBLE_EQ(l.at("oracle").get<double>(), oracle.at(scene).at("gt").get<double>());
    EXPECT_GE(l.at("gap_to_oracle").get<double>(), -1e-9);
    EXPECT_FALSE(l.contains("trace"));  // Kept in jobs/, not in results.jsonl.
  }

  // summary.csv: one row per controller x objective, then the baselines and the oracle.
  const auto rows = SummaryRows(out / "summary.csv");
  std::set<std::string> controllers;
  for (const auto& row : rows) {
    EXPECT_FALSE(row.count("#fields")) << "malformed row";
    controllers.insert(row.at("controller"));
    if (row.at("objective").empty()) continue;
    EXPECT_EQ(row.at("jobs"), "2");
    EXPECT_EQ(row.at("metric"), "gt-bad-2");
    const double win = std::stod(row.at("win_rate_vs_opencv"));
    EXPECT_GE(win, 0.0);
    EXPECT_LE(win, 1.0);
    EXPECT_GE(std::stod(row.at("mean_gap_to_oracle")), -1e-9);
    // Denser than OpenCV's default with no more outliers: recount it from the records.
    int denser = 0, compared = 0;
    for (const auto& l : lines) {
      if (l.at("kind") != "loop" ||
          l.at("inputs").at("controller").at("label") != row.at("controller") ||
          l.at("inputs").at("objective").at("label") != row.at("objective")) {
        continue;
      }
      const auto& d = baseline.at(l.at("inputs").at("scene").at("label"))
                          .at("baselines")
                          .at("opencv-default")
                          .at("metrics");
      const auto& m = l.at("best").at("metrics");
      ++compared;
      denser += m.at("gt-density").get<double>() > d.at("gt-density").get<double>() &&
                m.at("gt-err-2").get<double>() <= d.at("gt-err-2").get<double>();
    }
    ASSERT_EQ(compared, 2);
    EXPECT_DOUBLE_EQ(std::stod(row.at("denser_no_more_outliers_vs_opencv")), denser / 2.0);
  }
  EXPECT_EQ(rows.size(), 4u + 3u);
  for (const char* c :
       {"es", "sweep allow_partial=true", "opencv-default", "ros-default", "oracle"}) {
    EXPECT_TRUE(controllers.count(c)) << c;
  }
  const std::string md = ReadAll(out / "summary.md");
  EXPECT_THAT(md, HasSubstr("# tiny"));
  EXPECT_THAT(md, HasSubstr("| noisy |"));
  EXPECT_THAT(md, HasSubstr("12 of 12 jobs"));
}

TEST(CompareCliTest, RerunAfterAnInterruptedRunEqualsAnUninterruptedOne) {
  const fs::path dir = MakeTempDir("compare-resume");
  const fs::path file = WriteFile(dir, "tiny.yaml", kTinyExperiment);
  const fs::path out = dir / "out";
  fs::create_directories(out / "jobs");
  // The reference run's records, as a killed run leaves them: some finished, one torn (a
  // non-atomic writer's half file), one failed, the rest never started.
  std::vector<fs::path> records;
  for (const auto& e : fs::directory_iterator(ReferenceRun() / "jobs")) records.push_back(e.path());
  std::sort(records.begin(), records.end());
  ASSERT_EQ(records.size(), static_cast<std::size_t>(kTinyJobs));
  for (std::size_t i = 0; i < 6; ++i)
    fs::copy_file(records[i], out / "jobs" / records[i].filename());
  const std::string torn = ReadAll(records[6]);
  std::ofstream(out / "jobs" / records[6].filename()) << torn.substr(0, torn.size() / 2);
  auto failed = ReadJson(records[7]);
  failed["status"] = "error";
  failed["error"] = "killed";
  std::ofstream(out / "jobs" / records[7].filename()) << failed.dump();

  const CommandResult r = Compare(Quote(file) + " --out " + Quote(out) + " --jobs 2 --no-plot");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("ran:        6 jobs, kept 6 finished earlier"));
  EXPECT_EQ(ReadLines(out / "results.jsonl"), ReadLines(ReferenceRun() / "results.jsonl"));
  EXPECT_EQ(SummaryRows(out / "summary.csv"), SummaryRows(ReferenceRun() / "summary.csv"));

  // A second rerun has nothing left to do.
  const CommandResult again = Compare(Quote(file) + " --out " + Quote(out) + " --no-plot");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_THAT(again.output, HasSubstr("ran:        0 jobs, kept 12 finished earlier"));
}

// A run killed with SIGKILL twice, at different points, then rerun to the end: the records of
// finished jobs are kept, nothing half-written is read as finished, and the final results equal
// an uninterrupted run's. The experiment is slow enough (about 20 jobs of a few tenths of a
// second, one at a time) for the kills to land mid-run.
TEST(CompareCliTest, KilledTwiceAndRerunEqualsAnUninterruptedRun) {
  const fs::path dir = MakeTempDir("compare-sigkill");
  const fs::path file = WriteFile(dir, "slow.yaml", kSlowExperiment);
  const fs::path reference = dir / "reference";
  ASSERT_EQ(Compare(Quote(file) + " --out " + Quote(reference) + " --jobs 1 --no-plot").exit_code,
            0);
  const auto count_records = [](const fs::path& jobs) {
    int n = 0;
    if (!fs::exists(jobs)) return 0;
    // Records only: a killed writer's temporary file (".ID.tmp-....json") is not one.
    for (const auto& e : fs::directory_iterator(jobs)) {
      const std::string name = e.path().filename().string();
      n += e.path().extension() == ".json" && name.front() != '.';
    }
    return n;
  };
  const int total = count_records(reference / "jobs");
  ASSERT_GE(total, 10);

  const fs::path out = dir / "out";
  int killed = 0;
  for (const int after : {2, total / 2}) {
    // Start in the background, wait until `after` records exist, then SIGKILL.
    const CommandResult started =
        stereoloop::testing::Run("'" + CliPath().string() + "' compare " + Quote(file) + " --out " +
                                 Quote(out) + " --jobs 1 --no-plot > /dev/null 2>&1 & echo $!");
    const std::string pid = started.output.substr(0, started.output.find('\n'));
    ASSERT_FALSE(pid.empty());
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (count_records(out / "jobs") < after && std::chrono::steady_clock::now() < deadline &&
           stereoloop::testing::Run("kill -0 " + pid + " 2>/dev/null").exit_code == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (stereoloop::testing::Run("kill -9 " + pid + " 2>/dev/null").exit_code == 0) ++killed;
    while (stereoloop::testing::Run("kill -0 " + pid + " 2>/dev/null").exit_code == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    EXPECT_FALSE(fs::exists(out / "results.jsonl"));  // Written only by a finished run.
  }
  EXPECT_EQ(killed, 2) << "a run ended before its kill: the experiment is too fast for the test";
  const int kept = count_records(out / "jobs");
  EXPECT_GE(kept, 2);
  EXPECT_LT(kept, total);

  const CommandResult r = Compare(Quote(file) + " --out " + Quote(out) + " --jobs 1 --no-plot");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("kept " + std::to_string(kept) + " finished earlier"));
  EXPECT_EQ(ReadLines(out / "results.jsonl"), ReadLines(reference / "results.jsonl"));
  EXPECT_EQ(SummaryRows(out / "summary.csv"), SummaryRows(reference / "summary.csv"));
  EXPECT_EQ(count_records(out / "jobs"), total);
}

TEST(CompareCliTest, ShardsMergedEqualAnUnshardedRun) {
  const fs::path dir = MakeTempDir("compare-shards");
  const fs::path file = WriteFile(dir, "tiny.yaml", kTinyExperiment);
  std::size_t total = 0;
  for (int i = 0; i < 3; ++i) {
    const fs::path shard = dir / ("shard-" + std::to_string(i));
    const CommandResult r = Compare(Quote(file) + " --shard " + std::to_string(i) + "/3 --out " +
                                    Quote(shard) + " --jobs 1 --no-plot --quiet");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto lines = ReadLines(shard / "results.jsonl");
    EXPECT_EQ(lines.size(), static_cast<std::size_t>(kTinyJobs / 3));
    total += lines.size();
  }
  EXPECT_EQ(total, static_cast<std::size_t>(kTinyJobs));
  // A merge with a shard missing says so and fails.
  const CommandResult partial =
      Compare("--merge " + Quote(dir / "shard-0") + " " + Quote(dir / "shard-1") + " --out " +
              Quote(dir / "part") + " --no-plot");
  EXPECT_EQ(partial.exit_code, 1) << partial.output;
  EXPECT_THAT(partial.output, HasSubstr("no record"));

  const CommandResult merged =
      Compare("--merge " + Quote(dir / "shard-0") + " " + Quote(dir / "shard-1") + " " +
              Quote(dir / "shard-2") + " --out " + Quote(dir / "merged") + " --no-plot");
  ASSERT_EQ(merged.exit_code, 0) << merged.output;
  EXPECT_EQ(ReadLines(dir / "merged" / "results.jsonl"),
            ReadLines(ReferenceRun() / "results.jsonl"));
  EXPECT_EQ(SummaryRows(dir / "merged" / "summary.csv"),
            SummaryRows(ReferenceRun() / "summary.csv"));

  // Folders of another experiment are refused.
  std::string other = kTinyExperiment;
  other.replace(other.find("budget: 6"), 9, "budget: 5");
  const fs::path other_file = WriteFile(dir, "other.yaml", other);
  const CommandResult o = Compare(Quote(other_file) + " --shard 0/50 --out " +
                                  Quote(dir / "other") + " --no-plot --quiet");
  ASSERT_EQ(o.exit_code, 0) << o.output;
  const CommandResult mixed = Compare("--merge " + Quote(dir / "shard-0") + " " +
                                      Quote(dir / "other") + " --out " + Quote(dir / "mixed"));
  EXPECT_EQ(mixed.exit_code, 2) << mixed.output;
  EXPECT_THAT(mixed.output, HasSubstr("another experiment"));
}

}  // namespace
}  // namespace stereoloop::testing
