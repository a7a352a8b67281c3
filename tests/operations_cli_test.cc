// End-to-end tests of what a run promises its operator (docs/reliability.md):
//  - locked output folders: a second run into a folder in use fails at once naming the holder,
//    and a folder a killed run left locked is taken over with a note;
//  - clean stops: SIGINT / SIGTERM end sweep, tune, track and compare with 130 / 143, a whole
//    journal, no result file and no temporary, and the same command resumes;
//  - write errors: a file that cannot be written mid-run (RLIMIT_FSIZE with SIGXFSZ ignored, a
//    folder in the way of a result) is an error naming it, exit 1, with the journal intact.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "loop_cli_test_util.h"
#include "stereoloop/experiments/output_lock.h"
#include "test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

namespace stereoloop::testing {
namespace {

// ---- a CLI run as a child of the test (so that its exit status can be read) ------------------

class Child {
 public:
  // Starts `stereoloop ARGS`, its stdout and stderr into `log`. `file_limit` > 0: RLIMIT_FSIZE
  // [bytes] for the child, with SIGXFSZ ignored, so that a write past it fails with EFBIG.
  Child(const std::string& args, const fs::path& log, rlim_t file_limit = 0) : log_(log) {
    const std::string command = "exec '" + CliPath().string() + "' " + args;
    const std::string log_path = log.string();
    pid_ = ::fork();
    if (pid_ == 0) {  // Only async-signal-safe calls until exec.
      const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0) ::_exit(127);
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
      if (file_limit > 0) {
        ::signal(SIGXFSZ, SIG_IGN);
        const rlimit limit{file_limit, file_limit};
        ::setrlimit(RLIMIT_FSIZE, &limit);
      }
      ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      Wait();
    }
  }

  pid_t pid() const { return pid_; }
  bool Running() {
    if (exited_) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) Exited(status);
    return !exited_;
  }
  void Signal(int signal) const { ::kill(pid_, signal); }
  // The exit code, or 128 + the signal that ended it.
  int Wait() {
    int status = 0;
    while (!exited_ && ::waitpid(pid_, &status, 0) == pid_) Exited(status);
    return code_;
  }
  std::string Output() const { return ReadAll(log_); }

 private:
  void Exited(int status) {
    exited_ = true;
    code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

  fs::path log_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int code_ = -1;
};

// Lines of a file, each with its newline (a torn last line has none).
std::vector<std::string> Lines(const fs::path& path) {
  std::vector<std::string> lines;
  const std::string text = fs::exists(path) ? ReadAll(path) : std::string();
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    lines.push_back(text.substr(start, end == std::string::npos ? end : end - start + 1));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return lines;
}

// A journal is intact when every line is whole (ends with its newline) and parses as a JSON
// object.
::testing::AssertionResult JournalIntact(const fs::path& journal) {
  if (!fs::exists(journal)) return ::testing::AssertionFailure() << journal << " is missing";
  const std::vector<std::string> lines = Lines(journal);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const bool whole = !lines[i].empty() && lines[i].back() == '\n';
    if (!whole || !nlohmann::json::parse(lines[i], nullptr, false).is_object()) {
      return ::testing::AssertionFailure() << journal << " line " << i + 1 << " is torn: "
                                           << lines[i].substr(0, 80);
    }
  }
  return ::testing::AssertionSuccess();
}

// Files a finished run would have written, and temporaries of an atomic write (".NAME.tmp-...").
std::vector<std::string> Leftovers(const fs::path& dir, const std::vector<std::string>& results) {
  std::vector<std::string> found;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.find(".tmp-") != std::string::npos ||
        std::find(results.begin(), results.end(), name) != results.end()) {
      found.push_back(e.path().string());
    }
  }
  return found;
}

// Waits (at most 120 s) until `count()` reaches `at_least` or the child ends; true if it did.
template <typename Count>
bool WaitFor(Child& child, Count count, int at_least) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (count() < at_least && child.Running() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
  return count() >= at_least && child.Running();
}

int JobRecords(const fs::path& jobs) {
  int n = 0;
  if (!fs::exists(jobs)) return 0;
  for (const auto& e : fs::directory_iterator(jobs)) {
    const std::string name = e.path().filename().string();
    n += e.path().extension() == ".json" && name.front() != '.';
  }
  return n;
}

// ---- the runs ---------------------------------------------------------------------------------

// 31 x 14 = 434 points of BM on a 240x180 synthetic pair on two threads: about 2 s.
const std::string kLongSweep =
    "sweep --scene synthetic:width=240,height=180,seed=4 --matcher opencv-bm "
    "--set numDisparities=32 --actuator uniquenessRatio=0:30 --actuator blockSize=5:31 "
    "--metric gt-bad-2 --metric p8-entropy --metric density --threads 2 --no-plot";
constexpr int kLongSweepPoints = 31 * 14;

// es, 60 measurements of about 15 ms.
const std::string kLongTune =
    "tune --scene synthetic:width=320,height=240,seed=3 --matcher opencv-bm "
    "--set numDisparities=32 --actuator uniquenessRatio=0:40 --actuator blockSize=5:25 "
    "--objective outlier-fraction+lr-consistency --controller es --budget 60 --no-plot";

// 60 frames of two BM runs each.
const std::string kLongTrack =
    "track --scene synthetic:width=240,height=180,seed=2 --matcher opencv-bm "
    "--set numDisparities=32 --controller es --schedule frames=60,exposure=1:0.5 --no-plot";
constexpr int kLongTrackFrames = 60;


// ---- locked output folders ----------------------------------------------------------------------

struct LockCase {
  const char* name;
  std::string args;  // Without --out.
};
void PrintTo(const LockCase& c, std::ostream* os) { *os << c.name; }

class OutputLockTest : public ::testing::TestWithParam<LockCase> {};

// The test holds the folder's lock itself (the library's OutputLock, as a run does): the command
// fails at once, exit 1, naming this process, and writes nothing.
TEST_P(OutputLockTest, ARunIntoAFolderInUseFailsAtOnceNamingTheHolder) {
  const fs::path out = MakeTempDir(std::string("lock-busy-") + GetParam().name);
  const std::string args = GetParam().args;
  {
    const experiments::OutputLock held(out, "test");
    const auto start = std::chrono::steady_clock::now();
    const CommandResult r = RunCli(args + " --out " + Quote(out));
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_THAT(r.output, HasSubstr("output folder '" + out.string() + "' is in use by process " +
                                    std::to_string(::getpid()) + " (stereoloop test on "));
    EXPECT_THAT(r.output, HasSubstr("wait for it to end, or give another --out"));
    EXPECT_LT(seconds, 30.0) << "the run waited for the lock";
    // Nothing but the lock file: no journal, no result.
    for (const auto& e : fs::directory_iterator(out)) {
      EXPECT_EQ(e.path().filename(), experiments::OutputLock::kFileName) << e.path();
    }
  }
  // Released: the same command runs, and leaves no lock file behind.
  const CommandResult r = RunCli(args + " --out " + Quote(out));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(out / experiments::OutputLock::kFileName));
}

INSTANTIATE_TEST_SUITE_P(
    Commands, OutputLockTest,
    ::testing::Values(
        LockCase{"match", "match --scene synthetic:width=160,height=120 --matcher opencv-bm "
                          "--set numDisparities=32"},
        LockCase{"sweep", "sweep --scene synthetic:width=160,height=120 --matcher opencv-bm "
                          "--set numDisparities=32 --actuator uniquenessRatio=0:20:10 "
                          "--metric density --no-plot"},
        LockCase{"tune", "tune --scene synthetic:width=160,height=120 --matcher opencv-bm "
                         "--set numDisparities=32 --objective outlier-fraction --controller es "
                         "--budget 4 --no-plot"},
        LockCase{"track", "track --scene synthetic:width=160,height=120 --matcher opencv-bm "
                          "--set numDisparities=32 --controller es --schedule frames=3 "
                          "--no-plot"},
        LockCase{"compare", "compare '" + std::string(STEREOLOOP_SOURCE_DIR) +
                                "/experiments/compare/smoke.yaml' --jobs 1 --no-plot"}),
    [](const ::testing::TestParamInfo<LockCase>& info) { return std::string(info.param.name); });

TEST(OutputLockTest, ASecondSweepFailsWhileTheFirstRunsAndAKilledOnesFolderIsTakenOver) {
  const fs::path dir = MakeTempDir("lock-sweep");
  const fs::path out = dir / "out";
  Child first(kLongSweep + " --out " + Quote(out), dir / "first.log");
  ASSERT_TRUE(WaitFor(first, [&] { return JournalRecords(out / "sweep.journal.jsonl"); }, 5))
      << first.Output();
  const CommandResult second = RunCli(kLongSweep + " --out " + Quote(out));
  EXPECT_EQ(second.exit_code, 1) << second.output;
  EXPECT_THAT(second.output, HasSubstr("is in use by process " + std::to_string(first.pid()) +
                                       " (stereoloop sweep on "));
  EXPECT_TRUE(first.Running()) << "the second run disturbed the first";
  // SIGKILL leaves the lock file with its holder's line; the kernel released the lock itself.
  first.Signal(SIGKILL);
  EXPECT_EQ(first.Wait(), 128 + SIGKILL);
  ASSERT_TRUE(fs::exists(out / experiments::OutputLock::kFileName));
  const CommandResult third = RunCli(kLongSweep + " --out " + Quote(out));
  EXPECT_EQ(third.exit_code, 0) << third.output;
  EXPECT_THAT(third.output, HasSubstr("note: took over '" + out.string() + "' from process " +
                                      std::to_string(first.pid()) + " (stereoloop sweep on "));
  EXPECT_THAT(third.output, HasSubstr("which ended without releasing it"));
  EXPECT_THAT(third.output, HasSubstr("resumed:"));
  EXPECT_FALSE(fs::exists(out / experiments::OutputLock::kFileName));
}

// ---- clean stops on SIGINT and SIGTERM ---------------------------------------------------------

// That a resumed run ends with the same results as an uninterrupted one is resume_cli_test.cc's
// (after SIGKILL); these tests check what a stop on request leaves and that the rerun resumes.
TEST(StopSignalTest, SweepStopsOnSigintWithAWholeJournalAndResumes) {
  const fs::path dir = MakeTempDir("stop-sweep");
  const fs::path out = dir / "out";
  const fs::path journal = out / "sweep.journal.jsonl";
  Child run(kLongSweep + " --out " + Quote(out), dir / "run.log");
  ASSERT_TRUE(WaitFor(run, [&] { return JournalRecords(journal); }, 10)) << run.Output();
  run.Signal(SIGINT);
  EXPECT_EQ(run.Wait(), 130) << run.Output();
  const std::string said = run.Output();
  EXPECT_THAT(said, HasSubstr("stereoloop: stopping after the evaluations in progress"));
  EXPECT_THAT(said, HasSubstr("stereoloop: stopped: sweep stopped by SIGINT; "));
  const int kept = JournalRecords(journal);
  EXPECT_THAT(said, HasSubstr(std::to_string(kept) + " of " + std::to_string(kLongSweepPoints) +
                              " points are in " + journal.string() +
                              "; run the same command again to evaluate the other " +
                              std::to_string(kLongSweepPoints - kept)));
  EXPECT_LT(kept, kLongSweepPoints);
  EXPECT_TRUE(JournalIntact(journal));
  EXPECT_THAT(Leftovers(out, {"sweep.csv", "sweep.json", "sweep.png"}), ::testing::IsEmpty());

  const CommandResult rerun = RunCli(kLongSweep + " --out " + Quote(out));
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_THAT(rerun.output, HasSubstr("resumed:  " + std::to_string(kept) + " of " +
                                      std::to_string(kLongSweepPoints) + " points"));
  EXPECT_EQ(JournalRecords(journal), kLongSweepPoints);
  EXPECT_TRUE(fs::exists(out / "sweep.csv"));
}

TEST(StopSignalTest, TuneStopsOnSigtermAndTheRerunReplaysTheJournal) {
  const fs::path dir = MakeTempDir("stop-tune");
  const fs::path out = dir / "out";
  const fs::path journal = out / "tune.journal.jsonl";
  Child run(kLongTune + " --out " + Quote(out), dir / "run.log");
  ASSERT_TRUE(WaitFor(run, [&] { return JournalRecords(journal); }, 8)) << run.Output();
  run.Signal(SIGTERM);
  EXPECT_EQ(run.Wait(), 143) << run.Output();
  const int kept = JournalRecords(journal);
  EXPECT_THAT(run.Output(), HasSubstr("stereoloop: stopped: tune stopped by SIGTERM; " +
                                      std::to_string(kept) + " measurements are in " +
                                      journal.string() + "; run the same command again"));
  EXPECT_TRUE(JournalIntact(journal));
  EXPECT_THAT(Leftovers(out, {"result.json", "trace.csv", "best_config.yaml"}),
              ::testing::IsEmpty());

  const CommandResult rerun = RunCli(kLongTune + " --out " + Quote(out));
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_THAT(rerun.output, HasSubstr("resumed:    " + std::to_string(kept) + " of "));
  EXPECT_EQ(ReadJson(out / "result.json")["evaluations"].get<int>(), JournalRecords(journal));
}

TEST(StopSignalTest, TrackStopsOnSigintAndTheRerunReplaysTheFramesItHad) {
  const fs::path dir = MakeTempDir("stop-track");
  const fs::path out = dir / "out";
  const fs::path journal = out / "track.journal.jsonl";
  Child run(kLongTrack + " --out " + Quote(out), dir / "run.log");
  ASSERT_TRUE(WaitFor(run, [&] { return JournalRecords(journal); }, 5)) << run.Output();
  run.Signal(SIGINT);
  EXPECT_EQ(run.Wait(), 130) << run.Output();
  EXPECT_THAT(run.Output(), HasSubstr("stereoloop: stopped: track stopped by SIGINT; "));
  EXPECT_THAT(run.Output(), HasSubstr(" of " + std::to_string(kLongTrackFrames) + " frames are in " +
                                      journal.string()));
  EXPECT_TRUE(JournalIntact(journal));
  EXPECT_TRUE(JournalIntact(out / "track.open-loop.journal.jsonl"));
  EXPECT_LT(JournalRecords(journal), kLongTrackFrames);
  EXPECT_THAT(Leftovers(out, {"result.json", "track.csv"}), ::testing::IsEmpty());

  const CommandResult rerun = RunCli(kLongTrack + " --out " + Quote(out));
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_THAT(rerun.output, HasSubstr("resume:     "));
  EXPECT_EQ(JournalRecords(journal), kLongTrackFrames);
  EXPECT_EQ(ReadCsvTable(out / "track.csv").rows.size(), static_cast<std::size_t>(kLongTrackFrames));
}

TEST(StopSignalTest, CompareStopsOnSigtermKeepingTheFinishedJobs) {
  const fs::path dir = MakeTempDir("stop-compare");
  const fs::path file = WriteFile(dir, "slow.yaml", kSlowExperiment);
  const fs::path out = dir / "out";
  const std::string compare = "compare " + Quote(file) + " --jobs 1 --no-plot --out " + Quote(out);
  Child run(compare, dir / "run.log");
  ASSERT_TRUE(WaitFor(run, [&] { return JobRecords(out / "jobs"); }, 3)) << run.Output();
  run.Signal(SIGTERM);
  EXPECT_EQ(run.Wait(), 143) << run.Output();
  const int kept = JobRecords(out / "jobs");
  EXPECT_THAT(run.Output(), HasSubstr("stereoloop: stopped: compare stopped by SIGTERM; " +
                                      std::to_string(kept) + " of "));
  EXPECT_THAT(Leftovers(out, {"results.jsonl", "summary.md", "summary.csv"}),
              ::testing::IsEmpty());
  for (const auto& e : fs::directory_iterator(out / "jobs")) {
    EXPECT_TRUE(nlohmann::json::parse(ReadAll(e.path()), nullptr, false).is_object()) << e.path();
  }
  const CommandResult rerun = RunCli(compare);
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_THAT(rerun.output, HasSubstr("kept " + std::to_string(kept) + " finished earlier"));
}

TEST(StopSignalTest, ASecondSignalStopsAtOnceAndTheJournalIsStillWhole) {
  const fs::path dir = MakeTempDir("stop-twice");
  const fs::path out = dir / "out";
  const fs::path journal = out / "sweep.journal.jsonl";
  Child run(kLongSweep + " --out " + Quote(out), dir / "run.log");
  ASSERT_TRUE(WaitFor(run, [&] { return JournalRecords(journal); }, 10)) << run.Output();
  run.Signal(SIGINT);
  run.Signal(SIGINT);
  const int code = run.Wait();
  // The second signal may come before or after the first is handled: the run ends either way.
  EXPECT_TRUE(code == 130) << code << "\n" << run.Output();
  EXPECT_TRUE(JournalIntact(journal));
  EXPECT_THAT(Leftovers(out, {"sweep.csv", "sweep.json"}), ::testing::IsEmpty());
}

// ---- write errors ---------------------------------------------------------------------------------

TEST(WriteErrorTest, AJournalThatReachesTheFileSizeLimitStopsTheSweepAndStaysWhole) {
  const fs::path dir = MakeTempDir("fsize-sweep");
  const fs::path out = dir / "out";
  const fs::path journal = out / "sweep.journal.jsonl";
  // About 50 of the 434 records fit in 8 KiB.
  Child run(kLongSweep + " --out " + Quote(out), dir / "run.log", 8192);
  EXPECT_EQ(run.Wait(), 1) << run.Output();
  EXPECT_THAT(run.Output(), HasSubstr("stereoloop: error: cannot append to journal '" +
                                      journal.string() + "': File too large"));
  EXPECT_THAT(run.Output(), HasSubstr("the journal keeps every record before this one"));
  EXPECT_TRUE(JournalIntact(journal));
  const int kept = JournalRecords(journal);
  EXPECT_GT(kept, 0);
  EXPECT_LT(kept, kLongSweepPoints);
  EXPECT_LE(fs::file_size(journal), 8192u);
  EXPECT_THAT(Leftovers(out, {"sweep.csv", "sweep.json"}), ::testing::IsEmpty());
  // With room again, the same command resumes from the whole records.
  const CommandResult rerun = RunCli(kLongSweep + " --out " + Quote(out));
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_THAT(rerun.output, HasSubstr("resumed:  " + std::to_string(kept) + " of "));
  EXPECT_EQ(JournalRecords(journal), kLongSweepPoints);
}

TEST(WriteErrorTest, AResultFileThatCannotBeWrittenIsNamedAndLeavesNoTornFile) {
  const fs::path dir = MakeTempDir("blocked-sweep");
  const fs::path out = dir / "out";
  // A folder where sweep.csv goes: the run's rename onto it fails (as root too, unlike a
  // read-only folder).
  fs::create_directories(out / "sweep.csv" / "in-the-way");
  const std::string sweep =
      "sweep --scene synthetic:width=160,height=120 --matcher opencv-bm --set numDisparities=32 "
      "--actuator uniquenessRatio=0:20:10 --metric density --no-plot --out " + Quote(out);
  const CommandResult r = RunCli(sweep);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("stereoloop: error: cannot move '"));
  EXPECT_THAT(r.output, HasSubstr("onto '" + (out / "sweep.csv").string() + "'"));
  EXPECT_TRUE(JournalIntact(out / "sweep.journal.jsonl"));
  EXPECT_EQ(JournalRecords(out / "sweep.journal.jsonl"), 3);
  EXPECT_THAT(Leftovers(out, {"sweep.json"}), ::testing::IsEmpty());
  fs::remove_all(out / "sweep.csv");
  const CommandResult rerun = RunCli(sweep);
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_THAT(rerun.output, HasSubstr("resumed:  3 of 3 points"));
}

TEST(WriteErrorTest, AReportPastTheFileSizeLimitStopsCompareAndKeepsTheJobRecords) {
  const fs::path dir = MakeTempDir("fsize-compare");
  const fs::path file = WriteFile(dir, "slow.yaml", kSlowExperiment);
  const fs::path out = dir / "out";
  const std::string compare = "compare " + Quote(file) + " --jobs 2 --no-plot --out " + Quote(out);
  // 16 KiB: room for experiment.json and every job record (about 11 KiB at most), not for
  // results.jsonl (about 24 KiB).
  Child run(compare, dir / "run.log", 16384);
  EXPECT_EQ(run.Wait(), 1) << run.Output();
  EXPECT_THAT(run.Output(), HasSubstr("stereoloop: error: cannot write '" +
                                      (out / "results.jsonl").string() + "': File too large"));
  EXPECT_THAT(Leftovers(out, {"results.jsonl", "summary.md", "summary.csv"}),
              ::testing::IsEmpty());
  const int records = JobRecords(out / "jobs");
  EXPECT_GE(records, 10);
  for (const auto& e : fs::directory_iterator(out / "jobs")) {
    EXPECT_TRUE(nlohmann::json::parse(ReadAll(e.path()), nullptr, false).is_object()) << e.path();
  }
  const CommandResult rerun = RunCli(compare);
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_THAT(rerun.output, HasSubstr("ran:        0 jobs, kept " + std::to_string(records) +
                                      " finished earlier"));
  EXPECT_TRUE(fs::exists(out / "results.jsonl"));
}

}  // namespace
}  // namespace stereoloop::testing
