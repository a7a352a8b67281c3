#include "stereoloop/objective.h"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "stereoloop/error.h"

namespace stereoloop {
namespace {

using ::testing::HasSubstr;

std::map<std::string, MetricValue> Values(
    std::initializer_list<std::pair<const std::string, double>> v) {
  std::map<std::string, MetricValue> out;
  for (const auto& [k, x] : v) out[k] = MetricValue::Of(x);
  return out;
}

TEST(ObjectiveTest, SingleMetricIsMinimisedInItsNaturalDirection) {
  const Objective entropy = Objective::Parse("p8-entropy");
  EXPECT_DOUBLE_EQ(entropy.Evaluate(Values({{"p8-entropy", 0.25}}), 1000).value, 0.25);
  // density is maximised: its cost is the negated, normalised value.
  const Objective density = Objective::Parse("density");
  EXPECT_DOUBLE_EQ(density.Evaluate(Values({{"density", 80.0}}), 1000).value, -0.8);
}

TEST(ObjectiveTest, WeightedSumNormalisesEachMetric) {
  const Objective o = Objective::Parse("0.7*p8-entropy + 0.3*gt-bad-2");
  ASSERT_EQ(o.terms().size(), 2u);
  EXPECT_DOUBLE_EQ(o.terms()[0].weight, 0.7);
  EXPECT_EQ(o.terms()[1].metric, "gt-bad-2");
  // gt-bad-2 is a percentage: 50 % counts as 0.5.
  const auto cost = o.Evaluate(Values({{"p8-entropy", 1.0}, {"gt-bad-2", 50.0}}), 1000);
  EXPECT_NEAR(cost.value, 0.7 * 1.0 + 0.3 * 0.5, 1e-12);
  EXPECT_EQ(o.ToString(), "0.7*p8-entropy+0.3*gt-bad-2");
  // Point counts are normalised by the ROI's pixel count.
  const Objective v = Objective::Parse("voxel-count");
  EXPECT_DOUBLE_EQ(v.Evaluate(Values({{"voxel-count", 500.0}}), 1000).value, -0.5);
}

TEST(ObjectiveTest, ConstraintPenaltyAppliesOnlyWhenViolated) {
  const Objective o = Objective::Parse("p8-entropy", {"voxel-count>=600"});
  EXPECT_EQ(o.MetricNames(), (std::vector<std::string>{"p8-entropy", "voxel-count"}));
  const auto ok = o.Evaluate(Values({{"p8-entropy", 0.1}, {"voxel-count", 700}}), 1000);
  EXPECT_TRUE(ok.feasible);
  EXPECT_DOUBLE_EQ(ok.value, 0.1);
  const auto bad = o.Evaluate(Values({{"p8-entropy", 0.1}, {"voxel-count", 500}}), 1000);
  EXPECT_FALSE(bad.feasible);
  // Violation 100 points of 1000 pixels = 0.1, times the default penalty weight 10.
  EXPECT_NEAR(bad.value, 0.1 + Objective::kDefaultPenaltyWeight * 0.1, 1e-12);
  EXPECT_THAT(bad.note, HasSubstr("voxel-count>=600"));
  const Objective le = Objective::Parse("density", {"gt-err-2<=5"});
  EXPECT_FALSE(le.Evaluate(Values({{"density", 50}, {"gt-err-2", 7}}), 100).feasible);
}

TEST(ObjectiveTest, ConstraintsRelativeToTheStartAreResolvedFromItsMeasurement) {
  const Constraint c = Constraint::Parse("gt-err-2<=start+0.5");
  EXPECT_TRUE(c.relative_to_start);
  EXPECT_EQ(c.ToString(), "gt-err-2<=start+0.5");
  EXPECT_EQ(Constraint::Parse("voxel-count>=0.5*start").ToString(), "voxel-count>=0.5*start");
  EXPECT_EQ(Constraint::Parse("gt-err-2<=start-1").start_offset, -1.0);
  EXPECT_DOUBLE_EQ(Constraint::Parse("voxel-count>=0.5*start+10").ResolveAtStart(100).bound, 60.0);
  for (const char* bad : {"gt-err-2<=start*2", "gt-err-2<=-1*start", "gt-err-2<=start+x",
                          "gt-err-2<=2start"}) {
    EXPECT_THROW(Constraint::Parse(bad), InvalidArgument) << bad;
  }

  Objective o = Objective::Parse("gt-bad-2", {"gt-err-2<=start", "gt-density>=50"});
  EXPECT_TRUE(o.HasRelativeConstraints());
  const std::map<std::string, MetricValue> at = {{"gt-bad-2", MetricValue::Of(10.0)},
                                                 {"gt-err-2", MetricValue::Of(4.0)},
                                                 {"gt-density", MetricValue::Of(80.0)}};
  EXPECT_THROW(o.Evaluate(at, 100.0), Error);  // Unresolved: refused, never silently unbounded.
  std::vector<std::string> notes;
  o.ResolveRelativeConstraints({{"gt-err-2", MetricValue::Of(3.0)}}, &notes);
  EXPECT_FALSE(o.HasRelativeConstraints());
  ASSERT_EQ(o.constraints().size(), 2u);
  EXPECT_EQ(o.constraints()[0].ToString(), "gt-err-2<=3");
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("at the start point"), std::string::npos) << notes[0];
  EXPECT_FALSE(o.Evaluate(at, 100.0).feasible);  // 4 > 3.

  // Undefined at the start: the constraint is dropped, with a note.
  Objective u = Objective::Parse("gt-bad-2", {"gt-err-2<=start"});
  notes.clear();
  u.ResolveRelativeConstraints({{"gt-err-2", MetricValue::Undefined("no estimate")}}, &notes);
  EXPECT_TRUE(u.constraints().empty());
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("dropped"), std::string::npos);
}

TEST(ObjectiveTest, DegenerateInputsGetTheFixedBadCost) {
  const Objective o = Objective::Parse("p8-entropy");
  std::map<std::string, MetricValue> empty{{"p8-entropy", MetricValue::Undefined("nothing")}};
  const auto c = o.Evaluate(empty, 100);
  EXPECT_TRUE(c.degenerate);
  EXPECT_EQ(c.value, Objective::kDegenerateCost);
  std::map<std::string, MetricValue> inf{
      {"p8-entropy", MetricValue::Of(std::numeric_limits<double>::infinity())}};
  EXPECT_EQ(o.Evaluate(inf, 100).value, Objective::kDegenerateCost);
  // Any regular cost, however bad, stays below the degenerate one.
  const Objective sum = Objective::Parse("1000*p8-entropy");
  EXPECT_LT(sum.Evaluate(Values({{"p8-entropy", 50}}), 100).value, Objective::kDegenerateCost);
  EXPECT_FALSE(std::isnan(o.Evaluate(empty, 100).value));
}

TEST(ObjectiveTest, MalformedExpressionsAreRejectedWithTheReason) {
  EXPECT_THROW(Objective::Parse(""), InvalidArgument);
  EXPECT_THROW(Objective::Parse("no-such-metric"), NotFound);
  EXPECT_THROW(Objective::Parse("p8-entropy+"), InvalidArgument);
  EXPECT_THROW(Objective::Parse("-1*density"), InvalidArgument);
  EXPECT_THROW(Objective::Parse("abc*density"), InvalidArgument);
  EXPECT_THROW(Objective::Parse("density+density"), InvalidArgument);
  try {
    Objective::Parse("0.5*nope");
    FAIL();
  } catch (const NotFound& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown metric 'nope'"));
    EXPECT_THAT(e.what(), HasSubstr("p8-entropy"));
  }
}

TEST(ObjectiveTest, MalformedConstraintsAreRejected) {
  EXPECT_THROW(Constraint::Parse("voxel-count>20000"), InvalidArgument);
  EXPECT_THROW(Constraint::Parse("voxel-count>=lots"), InvalidArgument);
  EXPECT_THROW(Constraint::Parse(">=5"), InvalidArgument);
  EXPECT_THROW(Constraint::Parse("nope>=5"), NotFound);
  const Constraint c = Constraint::Parse(" voxel-count >= 20000 ");
  EXPECT_EQ(c.metric, "voxel-count");
  EXPECT_EQ(c.bound, 20000);
  EXPECT_EQ(c.ToString(), "voxel-count>=20000");
}

}  // namespace
}  // namespace stereoloop
