// Unit tests of the checkpoint journal (evaluation_journal.h) and its plant side
// (plant_journal.h): exact round trips, a torn last line dropped, another run's journal not
// reused, and a plant resumed from a journal file replaying the recorded run.
#include "stereoloop/experiments/evaluation_journal.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>

#include "stereoloop/experiments/plant_journal.h"
#include "test_util.h"
#include "loop_cli_test_util.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace stereoloop::experiments {
namespace {

using Json = EvaluationJournal::Json;

using ::stereoloop::testing::ReadAll;

int CountLines(const fs::path& path) {
  const std::string text = ReadAll(path);
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

const Json kRun = {{"scene", "synthetic"}, {"grid", {1, 2, 3}}, {"seed", 1}};

Json Record(int i) {
  return {{"index", i},
          {"value", EvaluationJournal::Number(0.1 * i + 1.0 / 3.0)},
          {"tiny", EvaluationJournal::Number(4.9406564584124654e-324)},
          {"nan", EvaluationJournal::Number(std::numeric_limits<double>::quiet_NaN())},
          {"inf", EvaluationJournal::Number(-std::numeric_limits<double>::infinity())}};
}

TEST(EvaluationJournalTest, RecordsRoundTripExactly) {
  const fs::path path = testing::MakeTempDir("journal-roundtrip") / "x.journal.jsonl";
  {
    EvaluationJournal journal(path, "sweep", kRun);
    EXPECT_EQ(journal.start(), EvaluationJournal::Start::kNew);
    EXPECT_TRUE(journal.note().empty());
    for (int i = 0; i < 3; ++i) journal.Append(Record(i));
  }
  EXPECT_EQ(CountLines(path), 4);  // Header and three records.
  EvaluationJournal journal(path, "sweep", kRun);
  EXPECT_EQ(journal.start(), EvaluationJournal::Start::kResumed);
  EXPECT_TRUE(journal.note().empty());
  ASSERT_EQ(journal.records().size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const Json& r = journal.records()[static_cast<std::size_t>(i)];
    EXPECT_EQ(EvaluationJournal::ToDouble(r.at("value")), 0.1 * i + 1.0 / 3.0) << i;
    EXPECT_EQ(EvaluationJournal::ToDouble(r.at("tiny")), 4.9406564584124654e-324);
    EXPECT_TRUE(std::isnan(EvaluationJournal::ToDouble(r.at("nan"))));
    EXPECT_EQ(EvaluationJournal::ToDouble(r.at("inf")), -std::numeric_limits<double>::infinity());
  }
  const MetricValue undefined = MetricValueFromJournal(
      MetricValueToJournal(MetricValue::Undefined("nothing segmented")));
  EXPECT_FALSE(undefined.defined());
  EXPECT_EQ(undefined.undefined_reason, "nothing segmented");
  EXPECT_EQ(MetricValueFromJournal(MetricValueToJournal(MetricValue::Of(2.0 / 7.0))).value,
            2.0 / 7.0);
}

TEST(EvaluationJournalTest, TornLastLineIsDroppedAndAppendsFollowTheValidPrefix) {
  const fs::path path = testing::MakeTempDir("journal-torn") / "x.journal.jsonl";
  {
    EvaluationJournal journal(path, "sweep", kRun);
    for (int i = 0; i < 3; ++i) journal.Append(Record(i));
  }
  // A writer killed in the middle of its last line.
  std::string text = ReadAll(path);
  text.resize(text.size() - 10);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  {
    EvaluationJournal journal(path, "sweep", kRun);
    EXPECT_EQ(journal.start(), EvaluationJournal::Start::kResumed);
    ASSERT_EQ(journal.records().size(), 2u);
    EXPECT_EQ(journal.dropped_lines(), 1);
    EXPECT_THAT(journal.note(), HasSubstr("dropped the last 1 line(s)"));
    journal.Append(Record(7));
  }
  EvaluationJournal journal(path, "sweep", kRun);
  EXPECT_EQ(journal.dropped_lines(), 0);
  ASSERT_EQ(journal.records().size(), 3u);
  EXPECT_EQ(journal.records()[2].at("index"), 7);
}

TEST(EvaluationJournalTest, UnreadableLineEndsTheValidPrefix) {
  const fs::path path = testing::MakeTempDir("journal-garbage") / "x.journal.jsonl";
  {
    EvaluationJournal journal(path, "sweep", kRun);
    journal.Append(Record(0));
  }
  std::ofstream(path, std::ios::binary | std::ios::app)
      << "{\"index\": 1, \"val\n" << Record(2).dump() << "\n";
  {
    EvaluationJournal journal(path, "sweep", kRun);
    ASSERT_EQ(journal.records().size(), 1u);  // Record 2 follows the bad line: ignored too.
    EXPECT_EQ(journal.dropped_lines(), 2);
  }
  EXPECT_EQ(CountLines(path), 2);  // Rewritten to the header and record 0.
  // The caller's check ends the prefix the same way.
  EvaluationJournal checked(path, "sweep", kRun,
                            [](const Json& r) { return r.at("index").get<int>() > 0; });
  EXPECT_TRUE(checked.records().empty());
  EXPECT_EQ(checked.dropped_lines(), 1);
}

TEST(EvaluationJournalTest, AnotherRunsJournalIsNotReused) {
  const fs::path path = testing::MakeTempDir("journal-other") / "x.journal.jsonl";
  std::string first_fingerprint;
  {
    EvaluationJournal journal(path, "sweep", kRun);
    first_fingerprint = journal.fingerprint();
    for (int i = 0; i < 3; ++i) journal.Append(Record(i));
  }
  Json other = kRun;
  other["seed"] = 2;
  {
    EvaluationJournal journal(path, "sweep", other);
    EXPECT_EQ(journal.start(), EvaluationJournal::Start::kReplaced);
    EXPECT_TRUE(journal.records().empty());
    EXPECT_NE(journal.fingerprint(), first_fingerprint);
    EXPECT_THAT(journal.note(), HasSubstr("belongs to another run"));
  }
  EXPECT_EQ(CountLines(path), 1);  // The new header only.
  // The same settings under another command are another run too.
  EvaluationJournal tune(path, "tune", other);
  EXPECT_EQ(tune.start(), EvaluationJournal::Start::kReplaced);
  // A file whose header is torn is replaced, not read.
  const fs::path torn = path.parent_path() / "torn.jsonl";
  std::ofstream(torn, std::ios::binary) << "{\"journal\": \"stereoloop sw";
  EvaluationJournal replaced(torn, "sweep", kRun);
  EXPECT_EQ(replaced.start(), EvaluationJournal::Start::kReplaced);
  EXPECT_THAT(replaced.note(), HasSubstr("no readable header"));
}

// A plant run recording into a journal, cut after 6 measurements (a kill), then resumed through
// the file: the recorded points are replayed, the rest measured, and the trace equals the
// uninterrupted run's.
TEST(PlantJournalTest, ResumedPlantReplaysTheRecordedRun) {
  const fs::path path = testing::MakeTempDir("plant-journal") / "tune.journal.jsonl";
  int measured = 0;
  const auto make = [&] {
    return FunctionPlant(
        {{"a", -10, 10, 1.0, 0}, {"b", -10, 10, 0.5, 0}},
        [&](const std::vector<double>& v) {
          ++measured;
          return v[0] > 8 ? std::numeric_limits<double>::quiet_NaN()
                          : std::pow(v[0] - 3, 2) + std::pow(v[1] + 2, 2) / 3.0;
        },
        PlantBudget{15, 0.0, 0});
  };
  std::vector<std::vector<double>> xs;
  for (int i = 0; i < 30; ++i) xs.push_back({(i % 11) / 10.0, (i % 4) / 3.0});
  FunctionPlant first = make();
  {
    PlantJournal journal(path, "tune", kRun);
    first.set_measurement_store(&journal);
    first.EvaluateBatch(xs);
    EXPECT_EQ(journal.measured(), 15);
  }
  ASSERT_EQ(CountLines(path), 16);
  std::string text = ReadAll(path);
  std::size_t end = 0;
  for (int line = 0; line < 7; ++line) end = text.find('\n', end) + 1;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text.substr(0, end + 5);

  measured = 0;
  FunctionPlant resumed = make();
  PlantJournal journal(path, "tune", kRun);
  EXPECT_EQ(journal.recorded(), 6);
  EXPECT_EQ(journal.journal().dropped_lines(), 1);
  resumed.set_measurement_store(&journal);
  for (const auto& x : xs) {
    if (resumed.Exhausted()) break;
    resumed.Evaluate(x);
  }
  EXPECT_EQ(journal.replayed(), 6);
  EXPECT_EQ(journal.measured(), 9);
  EXPECT_EQ(measured, 9);
  EXPECT_EQ(CountLines(path), 16);
  ASSERT_EQ(resumed.trace().size(), first.trace().size());
  for (std::size_t i = 0; i < first.trace().size(); ++i) {
    const Evaluation& a = first.trace()[i];
    const Evaluation& b = resumed.trace()[i];
    EXPECT_EQ(a.x, b.x) << i;
    EXPECT_EQ(a.cost.value, b.cost.value) << i;
    EXPECT_EQ(a.cost.degenerate, b.cost.degenerate) << i;
    EXPECT_EQ(a.cost.note, b.cost.note) << i;
    EXPECT_EQ(a.cached, b.cached) << i;
    const double va = a.metrics.at("cost").value, vb = b.metrics.at("cost").value;
    EXPECT_TRUE(va == vb || (std::isnan(va) && std::isnan(vb))) << i;
  }
  EXPECT_EQ(resumed.evaluations(), first.evaluations());
  EXPECT_EQ(resumed.best()->index, first.best()->index);
}

}  // namespace
}  // namespace stereoloop::experiments
