// End-to-end tests of resuming `stereoloop sweep` and `stereoloop tune` from their journals
// (sweep.journal.jsonl, tune.journal.jsonl): a run killed with SIGKILL twice at different points,
// then rerun to the end, evaluates only what the killed runs had not finished and writes the same
// results as an uninterrupted run (timing fields aside). Also: another run's journal in the
// folder is not reused, and --fresh starts over.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "loop_cli_test_util.h"
#include "test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

namespace stereoloop::testing {
namespace {

// Starts `stereoloop ARGS` in the background, waits until `journal` holds `after` records, then
// SIGKILLs it and waits until it is gone. False if the run ended before the kill. The polling
// uses kill(2) and a small file read, not a shell per check, to leave the CPU to the run.
bool RunAndKill(const std::string& args, const fs::path& journal, int after) {
  const CommandResult started = Run("'" + CliPath().string() + "' " + args +
                                    " > /dev/null 2>&1 & echo $!");
  const pid_t pid = static_cast<pid_t>(std::atoi(started.output.c_str()));
  EXPECT_GT(pid, 0) << started.output;
  if (pid <= 0) return false;
  // The run is the shell's orphan, reaped by init: kill(pid, 0) fails once it has exited.
  const auto alive = [&] { return ::kill(pid, 0) == 0; };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (JournalRecords(journal) < after && std::chrono::steady_clock::now() < deadline &&
         alive()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
  const bool killed = ::kill(pid, SIGKILL) == 0;
  while (alive()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return killed;
}

// ---- sweep ------------------------------------------------------------------------------------

// 31 x 4 = 124 points of BM on a 240x180 synthetic pair, five metrics (GT, GT-free, the voxel
// count), on two threads (so the journal is appended from two TBB workers at once): about 2 s
// uninterrupted on a loaded 2-core machine.
const std::string kSweep =
    "sweep --scene synthetic:width=240,height=180,seed=4 --matcher opencv-bm "
    "--set numDisparities=32 --actuator uniquenessRatio=0:30 --actuator blockSize=5:11 "
    "--metric gt-bad-2 --metric p8-entropy --metric density --metric photometric-error "
    "--metric voxel-count --threads 2 --no-plot";
constexpr int kSweepPoints = 31 * 4;

// Starts `command` twice and SIGKILLs it, after 1/8 and then 1/2 of `total` journal records
// exist; checks that each kill landed mid-run and left none of `final_files` (a finished run's
// records), and returns the records the journal kept: at least half, not all.
int KillTwice(const std::string& command, const fs::path& journal, int total,
              const std::vector<fs::path>& final_files) {
  int killed = 0;
  for (const int after : {total / 8, total / 2}) {
    killed += RunAndKill(command, journal, after);
    for (const auto& f : final_files) EXPECT_FALSE(fs::exists(f)) << f << " after " << after;
  }
  EXPECT_EQ(killed, 2) << "a run ended before its kill: the run is too fast for the test";
  const int kept = JournalRecords(journal);
  EXPECT_GE(kept, total / 2);
  EXPECT_LT(kept, total);
  return kept;
}

nlohmann::json SweepJsonWithoutTiming(const fs::path& dir) {
  nlohmann::json j = ReadJson(dir / "sweep.json");
  j.erase("seconds");
  return j;
}

TEST(SweepResumeTest, KilledTwiceAndRerunEqualsAnUninterruptedRun) {
  const fs::path dir = MakeTempDir("sweep-resume");
  const fs::path reference = dir / "reference";
  const CommandResult a = RunCli(kSweep + " --out " + Quote(reference));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  EXPECT_THAT(a.output, Not(HasSubstr("resumed:")));
  ASSERT_EQ(JournalRecords(reference / "sweep.journal.jsonl"), kSweepPoints);

  const fs::path out = dir / "out";
  const fs::path journal = out / "sweep.journal.jsonl";
  // sweep.csv and sweep.json are written by a finished run only.
  const int kept = KillTwice(kSweep + " --out " + Quote(out), journal, kSweepPoints,
                             {out / "sweep.json", out / "sweep.csv"});

  const CommandResult r = RunCli(kSweep + " --out " + Quote(out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("resumed:  " + std::to_string(kept) + " of " +
                                  std::to_string(kSweepPoints) + " points"));
  // One record per point: the rerun evaluated only the points the killed runs had not finished.
  EXPECT_EQ(JournalRecords(journal), kSweepPoints);
  EXPECT_EQ(ReadAll(out / "sweep.csv"), ReadAll(reference / "sweep.csv"));
  EXPECT_EQ(SweepJsonWithoutTiming(out), SweepJsonWithoutTiming(reference));

  // A rerun of the finished sweep evaluates nothing and writes the same files.
  const CommandResult again = RunCli(kSweep + " --out " + Quote(out));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_THAT(again.output, HasSubstr("resumed:  " + std::to_string(kSweepPoints) + " of " +
                                      std::to_string(kSweepPoints) + " points"));
  EXPECT_EQ(JournalRecords(journal), kSweepPoints);
  EXPECT_EQ(ReadAll(out / "sweep.csv"), ReadAll(reference / "sweep.csv"));
}

TEST(SweepResumeTest, AnotherRunsJournalIsReplacedAndFreshStartsOver) {
  const fs::path out = MakeTempDir("sweep-other");
  const std::string base =
      "sweep --scene synthetic:width=160,height=120 --matcher opencv-bm --set numDisparities=32 "
      "--metric density --no-plot --out " + Quote(out);
  ASSERT_EQ(RunCli(base + " --actuator uniquenessRatio=0:30:10").exit_code, 0);
  EXPECT_EQ(JournalRecords(out / "sweep.journal.jsonl"), 4);
  // Another grid: the journal and the sweep.json of the first run are not reused.
  const CommandResult r = RunCli(base + " --actuator uniquenessRatio=0:20:10");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("belongs to another run"));
  EXPECT_THAT(r.output, Not(HasSubstr("resumed:")));
  EXPECT_EQ(JournalRecords(out / "sweep.journal.jsonl"), 3);
  EXPECT_EQ(ReadJson(out / "sweep.json")["points"], 3);
  // --fresh ignores a journal of this very run.
  const CommandResult f = RunCli(base + " --actuator uniquenessRatio=0:20:10 --fresh");
  ASSERT_EQ(f.exit_code, 0) << f.output;
  EXPECT_THAT(f.output, Not(HasSubstr("resumed:")));
  EXPECT_THAT(f.output, Not(HasSubstr("another run")));
  EXPECT_EQ(JournalRecords(out / "sweep.journal.jsonl"), 3);
}

// ---- tune -------------------------------------------------------------------------------------

struct TuneCase {
  const char* name;
  std::string args;
};
// For test listings: the case's name rather than its bytes.
void PrintTo(const TuneCase& c, std::ostream* os) { *os << c.name; }

// trace.csv without the seconds column (a replayed measurement keeps the killed run's time).
CsvTable TraceWithoutTiming(const fs::path& dir) {
  CsvTable t = ReadCsvTable(dir / "trace.csv");
  for (auto& row : t.rows) row.erase("seconds");
  return t;
}

nlohmann::json ResultWithoutTiming(const fs::path& dir) {
  nlohmann::json j = ReadJson(dir / "result.json");
  for (const char* key : {"wall_seconds", "measuring_seconds", "controller_seconds"}) j.erase(key);
  return j;
}

class TuneResumeTest : public ::testing::TestWithParam<TuneCase> {};

TEST_P(TuneResumeTest, KilledTwiceAndRerunEqualsAnUninterruptedRun) {
  const std::string tune = GetParam().args + " --no-plot";
  const fs::path dir = MakeTempDir(std::string("tune-resume-") + GetParam().name);
  const fs::path reference = dir / "reference";
  const CommandResult a = RunCli(tune + " --out " + Quote(reference));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const int measured = ReadJson(reference / "result.json")["evaluations"].get<int>();
  ASSERT_GE(measured, 40);
  ASSERT_EQ(JournalRecords(reference / "tune.journal.jsonl"), measured);

  const fs::path out = dir / "out";
  const fs::path journal = out / "tune.journal.jsonl";
  const int kept = KillTwice(tune + " --out " + Quote(out), journal, measured, {out / "result.json"});

  const CommandResult r = RunCli(tune + " --out " + Quote(out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("resumed:    " + std::to_string(kept) + " of " +
                                  std::to_string(measured) + " measurements replayed"));
  EXPECT_THAT(r.output, HasSubstr(std::to_string(measured - kept) + " measured now"));
  EXPECT_EQ(JournalRecords(journal), measured);
  EXPECT_EQ(ResultWithoutTiming(out), ResultWithoutTiming(reference));
  const CsvTable trace = TraceWithoutTiming(out);
  const CsvTable expected = TraceWithoutTiming(reference);
  EXPECT_EQ(trace.header, expected.header);
  ASSERT_EQ(trace.rows.size(), expected.rows.size());
  for (std::size_t i = 0; i < trace.rows.size(); ++i) {
    EXPECT_EQ(trace.rows[i], expected.rows[i]) << "trace row " << i;
  }
  EXPECT_EQ(ReadAll(out / "best_config.yaml"), ReadAll(reference / "best_config.yaml"));
  EXPECT_EQ(ReadAll(out / "best_opencv.yaml"), ReadAll(reference / "best_opencv.yaml"));
}

// Serial evaluations (es moves one point at a time) and parallel batches (the sweep controller
// evaluates each refinement level with EvaluateBatch on two threads; its journal lines come in
// the order the workers finish). BM on a 320x240 synthetic pair: about 15 ms per measurement, so
// about 60 (es) and 90 (sweep) measurements take 1 to 2 s uninterrupted.
INSTANTIATE_TEST_SUITE_P(
    Controllers, TuneResumeTest,
    ::testing::Values(
        TuneCase{"es",
                 "tune --scene synthetic:width=320,height=240,seed=3 --matcher opencv-bm "
                 "--set numDisparities=32 --actuator uniquenessRatio=0:40 "
                 "--actuator blockSize=5:25 --objective outlier-fraction+lr-consistency "
                 "--controller es --budget 60"},
        TuneCase{"sweep",
                 "tune --scene synthetic:width=320,height=240,seed=3 --matcher opencv-bm "
                 "--set numDisparities=32 --actuator uniquenessRatio=0:30 "
                 "--actuator blockSize=5:21 --objective outlier-fraction+lr-consistency "
                 "--controller sweep --option refine=2 --budget 500 --threads 2"},
        // A model of every earlier point: the replayed ones must lead it along the same path.
        TuneCase{"bayes",
                 "tune --scene synthetic:width=320,height=240,seed=3 --matcher opencv-bm "
                 "--set numDisparities=32 --actuator uniquenessRatio=0:40 "
                 "--actuator blockSize=5:25 --objective outlier-fraction+lr-consistency "
                 "--controller bayes --option batch=2 --budget 40 --threads 2"}),
    [](const ::testing::TestParamInfo<TuneCase>& info) { return std::string(info.param.name); });

TEST(TuneJournalTest, AnotherRunsJournalIsReplacedAndFreshStartsOver) {
  const fs::path out = MakeTempDir("tune-other");
  const std::string base =
      "tune --scene synthetic:width=160,height=120 --matcher opencv-bm --set numDisparities=32 "
      "--objective outlier-fraction --controller es --budget 6 --no-plot --out " + Quote(out);
  ASSERT_EQ(RunCli(base + " --seed 1").exit_code, 0);
  const int first = JournalRecords(out / "tune.journal.jsonl");
  EXPECT_EQ(first, ReadJson(out / "result.json")["evaluations"].get<int>());
  // Another seed is another run: nothing replayed.
  const CommandResult r = RunCli(base + " --seed 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("belongs to another run"));
  EXPECT_THAT(r.output, Not(HasSubstr("replayed")));
  EXPECT_EQ(ReadJson(out / "result.json")["seed"], 2);
  // The same run again replays everything; with --fresh it measures everything.
  const CommandResult same = RunCli(base + " --seed 2");
  ASSERT_EQ(same.exit_code, 0) << same.output;
  EXPECT_THAT(same.output, HasSubstr(", 0 measured now"));
  const CommandResult fresh = RunCli(base + " --seed 2 --fresh");
  ASSERT_EQ(fresh.exit_code, 0) << fresh.output;
  EXPECT_THAT(fresh.output, Not(HasSubstr("replayed")));
  EXPECT_EQ(JournalRecords(out / "tune.journal.jsonl"),
            ReadJson(out / "result.json")["evaluations"].get<int>());
}

}  // namespace
}  // namespace stereoloop::testing
