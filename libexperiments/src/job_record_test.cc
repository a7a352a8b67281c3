// Unit tests of the typed compare job records (job_record.h): exact JSON round trips of every
// kind of record, as written by hand and as the runner writes them, malformed records named by
// file and key; and of the summary rows (report_summary.h) on hand-made records whose numbers are
// worked out by hand below.
#include "stereoloop/experiments/job_record.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "stereoloop/error.h"
#include "stereoloop/experiments/experiment_file.h"
#include "stereoloop/experiments/experiment_matrix.h"
#include "stereoloop/experiments/experiment_runner.h"
#include "stereoloop/experiments/report_summary.h"
#include "test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace stereoloop::experiments {
namespace {

// The record written back from its typed form, as the runner writes files.
std::string RoundTrip(const Json& json) { return DumpJson(JobRecord::FromJson(json).ToJson()); }

const char* kInputsLoop =
    R"({"scene": {"label": "a"}, "matcher": {"label": "bm", "name": "opencv-bm"},
    "actuators": {"label": "u", "list": ["uniquenessRatio=0:30"]},
    "objective": {"label": "mix"}, "controller": {"label": "es"}, "seed": 1, "kind": "loop"})";

Json LoopRecord() {
  return Json::parse(std::string(R"({"id": "loop-0123456789abcdef", "kind": "loop", "inputs": )") +
                     kInputsLoop + R"(,
    "termination": "NO_CONVERGENCE", "message": "budget", "objective_resolved": "p8-entropy",
    "objective_note": "voxel-count >= 10", "evaluations": 3, "calls": 5, "iterations": 2,
    "trace": {"columns": ["uniquenessRatio", "gt-bad-2", "cost"],
              "rows": [[0.0, 12.5, 1.0], [15.0, null, null], [30.0, 1e-300, -0.0]]},
    "cost": 0.1, "best_actuators": {"uniquenessRatio": 15},
    "best": {"parameters": {"numDisparities": 16, "uniquenessRatio": 15},
             "metrics": {"gt-bad-2": 12.0, "p8-entropy": null, "density": 0.30000000000000004},
             "undefined": {"p8-entropy": "nothing segmented"}, "seconds": 0.002},
    "status": "ok", "wall_seconds": 0.25})");
}

TEST(JobRecordTest, EveryKindRoundTripsKeyForKeyWithTheSameNumbers) {
  const Json loop = LoopRecord();
  EXPECT_EQ(RoundTrip(loop), DumpJson(loop));

  Json unusable = loop;
  for (const char* key : {"cost", "best_actuators", "best", "objective_note"}) unusable.erase(key);
  unusable["best"] = nullptr;
  const Json status = unusable["status"], wall = unusable["wall_seconds"];
  unusable.erase("status");  // "best" comes before status and wall_seconds, as written.
  unusable.erase("wall_seconds");
  unusable["status"] = status;
  unusable["wall_seconds"] = wall;
  EXPECT_EQ(RoundTrip(unusable), DumpJson(unusable));
  EXPECT_TRUE(JobRecord::FromJson(unusable).no_usable_point);
  EXPECT_FALSE(JobRecord::FromJson(unusable).best.has_value());

  const Json oracle = Json::parse(R"({"id": "oracle-1", "kind": "oracle",
    "inputs": {"scene": {"label": "a"}, "matcher": {"label": "bm"},
               "actuators": {"label": "u", "list": ["uniquenessRatio=0:30"]}, "metric": "gt-bad-2"},
    "grid_points": 2, "best_cost": 3.5, "best_actuators": {"uniquenessRatio": 5},
    "best": {"parameters": {"uniquenessRatio": 5}, "metrics": {"gt-bad-2": 3.5},
             "undefined": {}, "seconds": 0.001},
    "grid": {"columns": ["uniquenessRatio", "cost"], "rows": [[0.0, 4.0], [5.0, 3.5]]},
    "evaluations": 2, "status": "ok", "wall_seconds": 1.0})");
  EXPECT_EQ(RoundTrip(oracle), DumpJson(oracle));

  const Json baseline = Json::parse(R"({"id": "baseline-1", "kind": "baseline",
    "inputs": {"scene": {"label": "a"}, "matcher": {"label": "bm"}, "ros": true},
    "fixed": {"numDisparities": 16},
    "baselines": {"opencv-default": {"parameters": {"blockSize": 21}, "metrics": {"gt-bad-2": 20.0},
                                     "undefined": {}, "seconds": 0.001},
                  "ros-default": {"parameters": {"blockSize": 3}, "invalid": "blockSize must be >= 5"}},
    "status": "ok", "wall_seconds": 0.5})");
  EXPECT_EQ(RoundTrip(baseline), DumpJson(baseline));
  const JobRecord b = JobRecord::FromJson(baseline);
  ASSERT_NE(b.Baseline("ros-default"), nullptr);
  EXPECT_FALSE(b.Baseline("ros-default")->IsEvaluated());
  EXPECT_EQ(b.Baseline("opencv-default")->metrics.Get("gt-bad-2"), 20.0);
  EXPECT_EQ(b.Baseline("none"), nullptr);

  // A failed job keeps what was set before the failure, in the order it was set.
  Json failed = loop;
  for (const char* key : {"trace", "cost", "best_actuators", "best", "status", "wall_seconds"}) {
    failed.erase(key);
  }
  failed["status"] = "error";
  failed["error"] = "killed";
  failed["wall_seconds"] = 0.5;
  EXPECT_EQ(RoundTrip(failed), DumpJson(failed));
  EXPECT_FALSE(JobRecord::FromJson(failed).ok);
  EXPECT_EQ(JobRecord::FromJson(failed).error, "killed");
}

TEST(JobRecordTest, ReadsLabelsAndMetricsUndefinedAsNaN) {
  const JobRecord r = JobRecord::FromJson(LoopRecord());
  EXPECT_EQ(r.kind, JobKind::kLoop);
  EXPECT_EQ(r.labels.scene, "a");
  EXPECT_EQ(r.labels.matcher, "bm");
  EXPECT_EQ(r.labels.actuators, "u");
  EXPECT_EQ(r.labels.actuator_list, std::vector<std::string>{"uniquenessRatio=0:30"});
  EXPECT_EQ(r.labels.objective, "mix");
  EXPECT_EQ(r.labels.controller, "es");
  EXPECT_EQ(*r.labels.seed, 1u);
  EXPECT_EQ(r.BestMetric("gt-bad-2"), 12.0);
  EXPECT_TRUE(std::isnan(r.BestMetric("p8-entropy")));
  EXPECT_TRUE(r.best->metrics.Has("p8-entropy"));
  EXPECT_TRUE(std::isnan(r.BestMetric("no-such-metric")));
  ASSERT_TRUE(r.trace.has_value());
  EXPECT_EQ(r.trace->Column("cost"), 2);
  EXPECT_TRUE(std::isnan(r.trace->rows[1][2]));
  EXPECT_EQ(*r.evaluations, 3);
  EXPECT_EQ(*r.calls, 5);
}

// What FromJson says about a record, "" when it reads.
std::string Problem(const Json& json) {
  try {
    JobRecord::FromJson(json);
    return "";
  } catch (const InvalidArgument& e) {
    return e.what();
  }
}

TEST(JobRecordTest, MalformedRecordsAreRejectedNamingTheKey) {
  Json j = LoopRecord();
  j["inputs"]["scene"].erase("label");
  EXPECT_THAT(Problem(j), HasSubstr("key 'inputs.scene.label': missing"));

  j = LoopRecord();
  j["best"]["metrics"]["gt-bad-2"] = "twelve";
  EXPECT_THAT(Problem(j), HasSubstr("key 'best.metrics.gt-bad-2': expected a number or null"));

  j = LoopRecord();
  j.erase("trace");
  EXPECT_THAT(Problem(j), HasSubstr("key 'trace': missing"));

  j = LoopRecord();
  j["status"] = "done";
  EXPECT_THAT(Problem(j), HasSubstr("key 'status': 'done'"));

  j = LoopRecord();
  j["kind"] = "tune";
  EXPECT_THAT(Problem(j), HasSubstr("key 'kind': 'tune'"));

  j = LoopRecord();
  j["trace"]["rows"][0] = {1.0};
  EXPECT_THAT(Problem(j), HasSubstr("key 'trace.rows': expected rows of 3 values"));

  j = LoopRecord();
  j["best"] = {1, 2};
  EXPECT_THAT(Problem(j), HasSubstr("key 'best': expected an object"));

  EXPECT_THAT(Problem(Json::array()), HasSubstr("not a JSON object"));
}

TEST(JobRecordTest, ReadingAFileNamesItWhenTornOrMalformed) {
  const fs::path dir = testing::MakeTempDir("job-record");
  std::ofstream(dir / "torn.json") << DumpJson(LoopRecord()).substr(0, 100);
  try {
    ReadJobRecordFile(dir / "torn.json");
    ADD_FAILURE() << "a torn record was read";
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr((dir / "torn.json").string()));
    EXPECT_THAT(e.what(), HasSubstr("not valid JSON"));
  }
  Json j = LoopRecord();
  j.erase("id");
  std::ofstream(dir / "no-id.json") << DumpJson(j);
  try {
    ReadJobRecordFile(dir / "no-id.json");
    ADD_FAILURE() << "a record without an id was read";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr((dir / "no-id.json").string()));
    EXPECT_THAT(e.what(), HasSubstr("key 'id': missing"));
  }
  EXPECT_THROW(ReadJobRecordFile(dir / "missing.json"), IoError);
  std::ofstream(dir / "good.json") << DumpJson(LoopRecord());
  EXPECT_EQ(DumpJson(ReadJobRecordFile(dir / "good.json").ToJson()), DumpJson(LoopRecord()));
}

// Records as the runner makes them (every kind, real traces and grids) read back unchanged.
TEST(JobRecordTest, RunnerRecordsRoundTripExactly) {
  const fs::path dir = testing::MakeTempDir("job-record-run");
  std::ofstream(dir / "e.yaml") << R"(name: rt
scenes:
  - synthetic:width=96,height=64,seed=1
matchers: [{name: opencv-bm, set: {numDisparities: 16, blockSize: 9}}]
actuators: [[uniquenessRatio=0:10]]
objectives: [default]
controllers: [es]
budget: 3
oracle: {metric: gt-bad-2, max_points: 4}
)";
  const Experiment experiment = ParseExperimentFile(dir / "e.yaml");
  const auto scenes = LoadExperimentScenes(experiment);
  const std::vector<JobSpec> jobs = ExpandJobs(experiment, {true});
  ASSERT_EQ(jobs.size(), 3u);
  for (const auto& job : jobs) {
    const JobRecord record = RunJob(job, scenes.begin()->second);
    EXPECT_TRUE(record.ok) << record.error;
    const std::string text = DumpJson(record.ToJson());
    EXPECT_EQ(RoundTrip(Json::parse(text)), text) << job.kind;
  }
}

// ---- Summary rows -----------------------------------------------------------------------------

// An evaluation with gt-bad-2 (the report metric, lower is better), gt-density and gt-err-2.
EvaluationRecord Eval(double bad2, double density, double err2) {
  EvaluationRecord e;
  e.metrics.values = {{"gt-bad-2", bad2}, {"gt-density", density}, {"gt-err-2", err2}};
  return e;
}

JobRecord Baseline(const std::string& scene, std::optional<EvaluationRecord> opencv,
                   std::optional<EvaluationRecord> ros) {
  JobRecord r;
  r.kind = JobKind::kBaseline;
  r.id = "baseline-" + scene;
  r.labels.scene = scene;
  r.labels.matcher = "bm";
  r.ok = true;
  r.baselines.emplace();
  if (opencv) r.baselines->emplace_back("opencv-default", *opencv);
  if (ros) r.baselines->emplace_back("ros-default", *ros);
  return r;
}

JobRecord Oracle(const std::string& scene, double bad2) {
  JobRecord r;
  r.kind = JobKind::kOracle;
  r.id = "oracle-" + scene;
  r.labels.scene = scene;
  r.labels.matcher = "bm";
  r.labels.actuators = "u";
  r.ok = true;
  r.best = Eval(bad2, 0.0, 0.0);
  return r;
}

JobRecord Loop(const std::string& scene, const std::string& controller,
               std::optional<EvaluationRecord> best, int evaluations, double seconds) {
  JobRecord r;
  r.kind = JobKind::kLoop;
  r.id = "loop-" + scene + "-" + std::to_string(evaluations);
  r.labels = {scene, "bm", "u", {}, "obj", controller, 1};
  r.ok = true;
  r.best = std::move(best);
  r.no_usable_point = !r.best;
  r.evaluations = evaluations;
  r.wall_seconds = seconds;
  return r;
}

TEST(SummaryRowsTest, WinLossTieFailureAndMissingBaselineByHand) {
  std::vector<JobRecord> records = {
      // Scene a: both defaults and an oracle; scene b: OpenCV's default and an oracle; scene c:
      // no baseline record and no oracle.
      Baseline("a", Eval(20, 50, 10), Eval(25, 40, 12)),
      Baseline("b", Eval(10, 60, 5), std::nullopt),
      Oracle("a", 12),
      Oracle("b", 8),
      // A win on a (15 < 20 and < 25; denser, fewer outliers), a loss on b (12 > 10; denser
      // but more outliers), a tie on a (20 = 20, so no win; as dense, not denser), and a job on
      // c with nothing to compare with; then a failed job.
      Loop("a", "es", Eval(15, 55, 9), 10, 1.0),
      Loop("b", "es", Eval(12, 70, 6), 20, 2.0),
      Loop("a", "es", Eval(20, 50, 10), 30, 3.0),
      Loop("c", "es", Eval(30, 90, 1), 40, 4.0),
      Loop("b", "es", std::nullopt, 0, 0.0),
      // Another controller whose only job ended without a usable point.
      Loop("a", "sweep", std::nullopt, 5, 0.5),
  };
  records[8].ok = false;
  records[8].no_usable_point = false;
  records[8].error = "killed";

  const std::vector<SummaryRow> rows = SummarizeJobs(records, "gt-bad-2", Direction::kMinimize);
  ASSERT_EQ(rows.size(), 5u);  // es, sweep, then opencv-default, oracle, ros-default.

  const SummaryRow& es = rows[0];
  EXPECT_EQ(es.kind, SummaryRowKind::kTuning);
  EXPECT_EQ(es.controller, "es");
  EXPECT_EQ(es.objective, "obj");
  EXPECT_EQ(es.jobs, 5);
  EXPECT_EQ(es.failed, 1);
  EXPECT_DOUBLE_EQ(es.mean, (15 + 12 + 20 + 30) / 4.0);  // 19.25
  EXPECT_DOUBLE_EQ(es.median, (15 + 20) / 2.0);          // Of 12, 15, 20, 30.
  // vs OpenCV on a, b, a: +5 (win), -2 (loss), 0 (tie); c has no default.
  EXPECT_EQ(es.wins_vs_opencv, 1);
  EXPECT_EQ(es.compared_vs_opencv, 3);
  EXPECT_DOUBLE_EQ(es.win_rate_vs_opencv, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(es.mean_improvement_vs_opencv, (5 - 2 + 0) / 3.0);
  // vs ROS on a twice: 25 - 15 = 10 and 25 - 20 = 5, both wins.
  EXPECT_EQ(es.wins_vs_ros, 2);
  EXPECT_EQ(es.compared_vs_ros, 2);
  EXPECT_DOUBLE_EQ(es.win_rate_vs_ros, 1.0);
  EXPECT_DOUBLE_EQ(es.mean_improvement_vs_ros, 7.5);
  // Gaps to the oracle: 15 - 12, 12 - 8, 20 - 12; none on c.
  EXPECT_DOUBLE_EQ(es.mean_gap_to_oracle, (3 + 4 + 8) / 3.0);
  // Denser without more outliers: only the win on a, of the three with a measured default.
  EXPECT_EQ(es.denser_vs_opencv, 1);
  EXPECT_EQ(es.compared_density, 3);
  EXPECT_DOUBLE_EQ(es.denser_no_more_outliers_vs_opencv, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(es.mean_evaluations, 25.0);  // The failed job's are not counted.
  EXPECT_DOUBLE_EQ(es.mean_wall_seconds, 2.5);

  // No usable point: no value, a loss against every measured default, nothing to average.
  const SummaryRow& sweep = rows[1];
  EXPECT_EQ(sweep.controller, "sweep");
  EXPECT_EQ(sweep.jobs, 1);
  EXPECT_EQ(sweep.failed, 0);
  EXPECT_TRUE(std::isnan(sweep.mean));
  EXPECT_TRUE(std::isnan(sweep.median));
  EXPECT_DOUBLE_EQ(sweep.win_rate_vs_opencv, 0.0);
  EXPECT_EQ(sweep.compared_vs_opencv, 1);
  EXPECT_TRUE(std::isnan(sweep.mean_improvement_vs_opencv));
  EXPECT_DOUBLE_EQ(sweep.win_rate_vs_ros, 0.0);
  EXPECT_TRUE(std::isnan(sweep.mean_gap_to_oracle));
  EXPECT_TRUE(std::isnan(sweep.denser_no_more_outliers_vs_opencv));
  EXPECT_DOUBLE_EQ(sweep.mean_evaluations, 5.0);

  const SummaryRow& opencv = rows[2];
  EXPECT_EQ(opencv.kind, SummaryRowKind::kBaseline);
  EXPECT_EQ(opencv.controller, "opencv-default");
  EXPECT_EQ(opencv.jobs, 2);
  EXPECT_EQ(opencv.scenes, 2);
  EXPECT_DOUBLE_EQ(opencv.mean, 15.0);
  EXPECT_DOUBLE_EQ(opencv.median, 15.0);
  EXPECT_TRUE(std::isnan(opencv.win_rate_vs_opencv));
  const SummaryRow& oracle = rows[3];
  EXPECT_EQ(oracle.kind, SummaryRowKind::kOracle);
  EXPECT_EQ(oracle.controller, "oracle");
  EXPECT_DOUBLE_EQ(oracle.mean, 10.0);
  const SummaryRow& ros = rows[4];
  EXPECT_EQ(ros.controller, "ros-default");
  EXPECT_EQ(ros.jobs, 1);
  EXPECT_DOUBLE_EQ(ros.mean, 25.0);

  // For callers that want dicts: the csv columns by name, null for no value.
  const Json j = sweep.ToJson();
  EXPECT_EQ(j.at("kind"), "tuning");
  EXPECT_EQ(j.at("controller"), "sweep");
  EXPECT_TRUE(j.at("mean").is_null());
  EXPECT_EQ(j.at("win_rate_vs_opencv"), 0.0);
  EXPECT_EQ(j.at("compared_vs_opencv"), 1);
  EXPECT_EQ(rows[2].ToJson().at("kind"), "baseline");
}

TEST(SummaryRowsTest, HigherIsBetterMetricsFlipTheSigns) {
  const std::vector<JobRecord> records = {Baseline("a", Eval(20, 0, 0), std::nullopt),
                                          Oracle("a", 30), Loop("a", "es", Eval(25, 0, 0), 1, 1)};
  const auto rows = SummarizeJobs(records, "gt-bad-2", Direction::kMaximize);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_DOUBLE_EQ(rows[0].win_rate_vs_opencv, 1.0);
  EXPECT_DOUBLE_EQ(rows[0].mean_improvement_vs_opencv, 5.0);
  EXPECT_DOUBLE_EQ(rows[0].mean_gap_to_oracle, 5.0);
}

}  // namespace
}  // namespace stereoloop::experiments
