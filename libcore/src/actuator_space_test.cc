#include "stereoloop/actuator_space.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "stereoloop/error.h"

namespace stereoloop {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

Parameter Make(std::string name, ParameterKind kind, double lo, double hi, double def,
               double step = 1.0) {
  Parameter p;
  p.name = std::move(name);
  p.kind = kind;
  p.lo = lo;
  p.hi = hi;
  p.step = step;
  p.default_value = def;
  return p;
}

// opencv-bm's kinds: odd, multiple of 16, integer, choice; and a real one.
ParameterSpec Spec() {
  Parameter filter = Make("preFilterType", ParameterKind::kChoice, 0, 1, 1);
  filter.choices = {{1, "XSOBEL"}, {0, "NORMALIZED_RESPONSE"}};
  Parameter mode = Make("mode", ParameterKind::kChoice, 0, 5, 0);
  mode.choices = {{0, "A"}, {2, "B"}, {5, "C"}};
  return ParameterSpec("toy",
                       {Make("blockSize", ParameterKind::kOdd, 5, 255, 21),
                        Make("numDisparities", ParameterKind::kMultipleOf, 16, 512, 64, 16),
                        Make("uniquenessRatio", ParameterKind::kInteger, 0, 100, 15),
                        Make("textureThreshold", ParameterKind::kInteger, 0, 10000, 10),
                        Make("gain", ParameterKind::kReal, 0.5, 2.0, 1.0), filter, mode},
                       {});
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

ActuatorSpace Space(const std::vector<std::string>& texts, ActuatorForm form) {
  const ParameterSpec spec = Spec();
  std::vector<Actuator> actuators;
  for (const auto& t : texts) actuators.push_back(ActuatorSpace::Parse(t, spec, form));
  return ActuatorSpace(spec, actuators);
}

// ---- parsing ---------------------------------------------------------------------------------

TEST(ActuatorSpaceParse, BoxForm) {
  const ParameterSpec spec = Spec();
  const Actuator whole = Actuator::Parse("uniquenessRatio", spec);
  EXPECT_EQ(whole.lo, 0.0);
  EXPECT_EQ(whole.hi, 100.0);
  EXPECT_EQ(whole.step, 0.0);
  const Actuator box = Actuator::Parse("blockSize=5:21", spec);
  EXPECT_EQ(box.lo, 5.0);
  EXPECT_EQ(box.hi, 21.0);
  // A real parameter is an actuator without a step.
  EXPECT_EQ(Actuator::Parse("gain=0.5:1.5", spec).hi, 1.5);
  EXPECT_EQ(Actuator::Parse("preFilterType=NORMALIZED_RESPONSE:XSOBEL", spec).hi, 1.0);
}

TEST(ActuatorSpaceParse, BoxFormErrors) {
  const ParameterSpec spec = Spec();
  const auto parse = [&](const std::string& t) { return [&, t] { Actuator::Parse(t, spec); }; };
  EXPECT_THROW(parse("nosuch")(), NotFound);
  EXPECT_THAT(Message(parse("nosuch")),
              HasSubstr("unknown parameter 'nosuch' of toy (known: blockSize, numDisparities"));
  EXPECT_THROW(parse("=0:5")(), InvalidArgument);
  EXPECT_EQ(Message(parse("=0:5")),
            "--actuator '=0:5': expected NAME or NAME=LO:HI, e.g. uniquenessRatio=0:60");
  EXPECT_EQ(Message(parse("uniquenessRatio=10")),
            "--actuator 'uniquenessRatio=10': the box must be LO:HI, e.g. "
            "uniquenessRatio=0:100");
  EXPECT_EQ(Message(parse("uniquenessRatio=0:10:2")),
            "--actuator 'uniquenessRatio=0:10:2': the box must be LO:HI, e.g. "
            "uniquenessRatio=0:100");
  EXPECT_THAT(Message(parse("uniquenessRatio=10:10")),
              HasSubstr("the box 10:10 is empty or a single value; give LO < HI (to fix a "
                        "parameter, use --set uniquenessRatio=VALUE)"));
  EXPECT_THAT(Message(parse("blockSize=4:9")), HasSubstr("must be odd, 5..255"));
  EXPECT_THAT(Message(parse("uniquenessRatio=0:x")),
              HasSubstr("--actuator 'uniquenessRatio=0:x': uniquenessRatio = 'x': not a number"));
}

TEST(ActuatorSpaceParse, GridForm) {
  const ParameterSpec spec = Spec();
  const Actuator a = ActuatorSpace::Parse("uniquenessRatio=0:30:10", spec, ActuatorForm::kGrid);
  EXPECT_EQ(a.lo, 0.0);
  EXPECT_EQ(a.hi, 30.0);
  EXPECT_EQ(a.step, 10.0);
  // Without STEP: every legal value; a single value is a grid of one.
  EXPECT_EQ(ActuatorSpace::Parse("blockSize=5:11", spec, ActuatorForm::kGrid).step, 0.0);
  EXPECT_EQ(ActuatorSpace::Parse("blockSize=7:7", spec, ActuatorForm::kGrid).hi, 7.0);
  EXPECT_EQ(ActuatorSpace::Parse("gain=0.5:2:0.5", spec, ActuatorForm::kGrid).step, 0.5);
}

TEST(ActuatorSpaceParse, GridFormErrors) {
  const ParameterSpec spec = Spec();
  const auto parse = [&](const std::string& t) {
    return [&, t] { ActuatorSpace::Parse(t, spec, ActuatorForm::kGrid); };
  };
  const std::string expected = " (expected NAME=LO:HI[:STEP], e.g. uniquenessRatio=0:30:5)";
  EXPECT_EQ(Message(parse("uniquenessRatio")),
            "--actuator 'uniquenessRatio': needs NAME=" + expected);
  EXPECT_EQ(Message(parse("uniquenessRatio=9")),
            "--actuator 'uniquenessRatio=9': needs LO:HI or LO:HI:STEP" + expected);
  EXPECT_EQ(Message(parse("uniquenessRatio=1::2")),
            "--actuator 'uniquenessRatio=1::2': empty LO, HI or STEP" + expected);
  EXPECT_THROW(parse("nosuch=0:9")(), NotFound);
  EXPECT_EQ(Message(parse("nosuch=0:9")),
            "--actuator 'nosuch=0:9': unknown parameter 'nosuch' (known: blockSize, "
            "numDisparities, uniquenessRatio, textureThreshold, gain, preFilterType, mode)");
  EXPECT_EQ(Message(parse("uniquenessRatio=10:5")),
            "--actuator 'uniquenessRatio=10:5': LO must not exceed HI");
  EXPECT_EQ(Message(parse("uniquenessRatio=0:10:0")),
            "--actuator 'uniquenessRatio=0:10:0': STEP must be > 0");
  EXPECT_EQ(Message(parse("uniquenessRatio=0:10:two")),
            "--actuator 'uniquenessRatio=0:10:two': STEP 'two' is not a number");
  EXPECT_EQ(Message(parse("gain=0.5:1")),
            "--actuator 'gain=0.5:1': gain is real-valued; give a STEP (NAME=LO:HI:STEP)");
  EXPECT_THAT(Message(parse("blockSize=3:9")), HasSubstr("must be odd, 5..255"));
  EXPECT_EQ(Message(parse("gain=0.5:2:1e-9")),
            "--actuator 'gain=0.5:2:1e-9': more than 1000000 values; use a coarser STEP");
}

TEST(ActuatorSpaceParse, CheckSyntaxNeedsNoSpec) {
  std::string why;
  EXPECT_TRUE(ActuatorSpace::CheckSyntax("x=0:1:2", ActuatorForm::kGrid, &why));
  EXPECT_FALSE(ActuatorSpace::CheckSyntax("x", ActuatorForm::kGrid, &why));
  EXPECT_THAT(why, HasSubstr("needs NAME="));
  EXPECT_TRUE(ActuatorSpace::CheckSyntax("x", ActuatorForm::kBox, &why));
  EXPECT_TRUE(ActuatorSpace::CheckSyntax("x=0:1", ActuatorForm::kBox, &why));
  for (const char* bad : {"=0:1", "x=0", "x=0:", "x=:1", "x=0:1:2"}) {
    EXPECT_FALSE(ActuatorSpace::CheckSyntax(bad, ActuatorForm::kBox, &why)) << bad;
    EXPECT_THAT(why, HasSubstr("expected NAME or NAME=LO:HI")) << bad;
  }
}

// ---- the space ---------------------------------------------------------------------------------

TEST(ActuatorSpaceTest, RefusesBadActuators) {
  const ParameterSpec spec = Spec();
  EXPECT_THROW(ActuatorSpace(spec, {{"nosuch", 0, 1}}), NotFound);
  EXPECT_THAT(Message([&] {
                ActuatorSpace(spec, {{"blockSize", 5, 9}, {"blockSize", 5, 11}});
              }),
              HasSubstr("actuator 'blockSize' is named twice"));
  EXPECT_THAT(Message([&] {
                ActuatorSpace(spec, {{"uniquenessRatio", 0, 500}});
              }),
              HasSubstr("the box must be non-empty and inside the domain"));
  EXPECT_THROW(ActuatorSpace(spec, {{"uniquenessRatio", 9, 3}}), InvalidArgument);
  EXPECT_THROW(ActuatorSpace(spec, {{"uniquenessRatio", 0, 9, -1}}), InvalidArgument);
  // No odd value between 6 and 6.5.
  EXPECT_THROW(ActuatorSpace(spec, {{"blockSize", 6, 6.5}}), InvalidArgument);
}

// What MatcherPlant::Snap did before ActuatorSpace: snapping must stay bit-identical.
double ReferenceSnap(const Parameter& p, double lo, double hi, double x) {
  double v = lo + std::clamp(x, 0.0, 1.0) * (hi - lo);
  v = p.Snap(v);
  const double step = p.LatticeStep();
  if (step > 0.0) {
    while (v < lo - 1e-9) v = p.Snap(v + step);
    while (v > hi + 1e-9) v = p.Snap(v - step);
  }
  return (v - lo) / (hi - lo);
}

TEST(ActuatorSpaceTest, SnapsAndNormalisesAsThePlantDid) {
  const ParameterSpec spec = Spec();
  const std::vector<Actuator> boxes = {{"blockSize", 5, 21},
                                       {"blockSize", 6, 20},
                                       {"numDisparities", 16, 100},
                                       {"uniquenessRatio", 0, 60},
                                       {"gain", 0.5, 1.7},
                                       {"preFilterType", 0, 1},
                                       {"mode", 0, 5},
                                       {"mode", 2, 5}};
  for (const Actuator& a : boxes) {
    const ActuatorSpace space(spec, {a});
    const Parameter& p = spec.Get(a.name);
    std::vector<double> lattice;
    for (int k = -10; k <= 1010; ++k) {
      const double x = k / 1000.0;
      const double s = space.SnapCoordinate(0, x);
      EXPECT_EQ(s, ReferenceSnap(p, a.lo, a.hi, x)) << a.name << " " << x;
      // The value at a snapped coordinate, as MatcherPlant::ActuatorValues computed it.
      EXPECT_EQ(space.ValueAt(0, s), p.Snap(a.lo + s * (a.hi - a.lo))) << a.name << " " << x;
      lattice.push_back(s);
    }
    EXPECT_EQ(space.LatticeStep(0), p.LatticeStep() / (a.hi - a.lo)) << a.name;
    if (!space.Enumerable(0)) continue;
    // The lattice lists exactly the coordinates snapping gives.
    std::sort(lattice.begin(), lattice.end());
    lattice.erase(std::unique(lattice.begin(), lattice.end()), lattice.end());
    EXPECT_EQ(space.AxisLattice(0), lattice) << a.name;
    EXPECT_EQ(space.AxisSize(0), static_cast<long>(lattice.size())) << a.name;
  }
  const ActuatorSpace space(spec, {{"blockSize", 5, 21}, {"uniquenessRatio", 0, 60}});
  EXPECT_EQ(space.Normalize(1, 15), 0.25);
  EXPECT_EQ(space.Denormalize(1, 2.0), 60.0);
  EXPECT_THAT(space.ToNormalized({25, -10}), ElementsAre(1.0, 0.0));
  EXPECT_THAT(space.Values(space.Snap({0.3, 0.26})), ElementsAre(9, 16));
}

TEST(ActuatorSpaceTest, CountsAndEnumeratesEachKind) {
  const ActuatorSpace space = Space({"blockSize=5:21", "numDisparities=16:64", "uniquenessRatio",
                                     "gain=0.5:2", "preFilterType", "mode"},
                                    ActuatorForm::kBox);
  EXPECT_THAT(space.AxisValues(0), ElementsAre(5, 7, 9, 11, 13, 15, 17, 19, 21));
  EXPECT_THAT(space.AxisValues(1), ElementsAre(16, 32, 48, 64));
  EXPECT_EQ(space.AxisSize(2), 101);
  EXPECT_FALSE(space.Enumerable(3));
  EXPECT_EQ(space.AxisSize(3), 0);
  EXPECT_TRUE(space.AxisValues(3).empty());
  EXPECT_EQ(space.LatticeStep(3), 0.0);
  EXPECT_EQ(space.GridStep(3), 0.0);
  EXPECT_THAT(space.AxisValues(4), ElementsAre(0, 1));  // Codes ascending.
  EXPECT_THAT(space.AxisValues(5), ElementsAre(0, 2, 5));
  EXPECT_EQ(space.SnapValue(5, 3.4), 2.0);
  EXPECT_EQ(space.SnapValue(5, 3.5), 2.0);  // Ties towards the lower one.
  EXPECT_EQ(space.GridSize(), 0);           // A continuous axis.
  EXPECT_THAT(Message([&] { space.CheckGridSize(); }),
              HasSubstr("gain is real-valued; give a STEP (NAME=LO:HI:STEP)"));
}

TEST(ActuatorSpaceTest, StepAxesHoldTheSnappedSteps) {
  const ActuatorSpace space = Space(
      {"uniquenessRatio=0:30:7", "blockSize=5:21:3", "gain=0.5:2:0.5", "numDisparities=32:32"},
      ActuatorForm::kGrid);
  EXPECT_THAT(space.AxisValues(0), ElementsAre(0, 7, 14, 21, 28));      // HI only on the step.
  EXPECT_THAT(space.AxisValues(1), ElementsAre(5, 7, 11, 13, 17, 19));  // Snapped, no repeats.
  EXPECT_THAT(space.AxisValues(2), ElementsAre(0.5, 1.0, 1.5, 2.0));
  EXPECT_THAT(space.AxisValues(3), ElementsAre(32));
  EXPECT_EQ(space.GridStep(0), 7.0);
  EXPECT_EQ(space.GridStep(1), 3.0);
  EXPECT_EQ(space.GridStep(3), 16.0);           // The lattice step.
  EXPECT_EQ(space.LatticeStep(1), 2.0 / 16.0);  // The smallest gap.
  EXPECT_EQ(space.LatticeStep(3), 1.0);         // One value.
  EXPECT_EQ(space.SnapValue(0, 10.0), 7.0);
  EXPECT_EQ(space.SnapValue(0, 10.5), 7.0);
  EXPECT_EQ(space.SnapValue(0, 11.0), 14.0);
  EXPECT_EQ(space.SnapValue(2, 1.2), 1.0);
  // Each step value is exactly where its normalised coordinate snaps back to.
  for (int i = 0; i < space.dimension(); ++i) {
    for (double v : space.AxisValues(i)) {
      EXPECT_EQ(space.ValueAt(i, space.SnapCoordinate(i, space.Normalize(i, v))), v);
    }
  }
  EXPECT_EQ(space.Normalize(3, 32), 0.0);
  EXPECT_EQ(space.SnapCoordinate(3, 0.7), 0.0);
  EXPECT_EQ(space.ValueAt(3, 0.0), 32.0);
}

TEST(ActuatorSpaceTest, GridOrderFirstAxisSlowest) {
  const ActuatorSpace space =
      Space({"uniquenessRatio=0:30:10", "textureThreshold=0:40:20"}, ActuatorForm::kGrid);
  ASSERT_EQ(space.CheckGridSize(), 12);
  EXPECT_THAT(space.Point(0), ElementsAre(0, 0));
  EXPECT_THAT(space.Point(1), ElementsAre(0, 20));
  EXPECT_THAT(space.Point(3), ElementsAre(10, 0));
  EXPECT_THAT(space.Point(11), ElementsAre(30, 40));
  for (long k = 0; k < 12; ++k) EXPECT_EQ(space.IndexOf(space.Point(k)), k);
  EXPECT_EQ(space.IndexOf({5, 0}), -1);
  EXPECT_EQ(space.IndexOf({0}), -1);
}

TEST(ActuatorSpaceTest, RefusesTooLargeGridsAndGuardsOverflow) {
  const ActuatorSpace big =
      Space({"uniquenessRatio=0:100", "textureThreshold=0:10000"}, ActuatorForm::kGrid);
  EXPECT_EQ(big.GridSize(), 101L * 10001L);
  EXPECT_EQ(Message([&] { big.CheckGridSize(); }),
            "the sweep grid has 1010101 points, more than 1000000; use a coarser STEP or fewer "
            "actuators");
  EXPECT_EQ(big.CheckGridSize(2000000), 1010101);
  // 10001^5 > 2^63: the count saturates instead of overflowing.
  const ParameterSpec spec("wide",
                           {Make("a", ParameterKind::kInteger, 0, 10000, 0),
                            Make("b", ParameterKind::kInteger, 0, 10000, 0),
                            Make("c", ParameterKind::kInteger, 0, 10000, 0),
                            Make("d", ParameterKind::kInteger, 0, 10000, 0),
                            Make("e", ParameterKind::kInteger, 0, 10000, 0)},
                           {});
  const ActuatorSpace wide(
      spec, {{"a", 0, 10000}, {"b", 0, 10000}, {"c", 0, 10000}, {"d", 0, 10000}, {"e", 0, 10000}});
  EXPECT_EQ(wide.GridSize(), std::numeric_limits<long>::max());
  EXPECT_THAT(Message([&] { wide.CheckGridSize(); }), HasSubstr("1.00050010001e+20 points"));
}

// What the compare oracle's grid was before ActuatorSpace::Thin (over a plant's Snap).
std::vector<std::vector<double>> ReferenceThin(const ActuatorSpace& s, int max_points) {
  const int n = s.dimension();
  const int per_axis =
      std::max(2, static_cast<int>(std::floor(std::pow(max_points, 1.0 / n) + 1e-9)));
  std::vector<std::vector<double>> axes(n);
  for (int i = 0; i < n; ++i) {
    std::set<double> values;
    const double step = s.LatticeStep(i);
    const int lattice = step > 0.0 ? static_cast<int>(std::llround(1.0 / step)) + 1 : per_axis;
    const int m = std::min(per_axis, std::max(2, lattice));
    for (int k = 0; k < m; ++k) {
      std::vector<double> x(n, 0.0);
      x[i] = static_cast<double>(k) / (m - 1);
      values.insert(s.Snap(x)[i]);
    }
    axes[i].assign(values.begin(), values.end());
  }
  std::vector<std::vector<double>> points = {{}};
  for (int i = 0; i < n; ++i) {
    std::vector<std::vector<double>> next;
    for (const auto& p : points) {
      for (const double v : axes[i]) {
        auto q = p;
        q.push_back(v);
        next.push_back(std::move(q));
      }
    }
    points = std::move(next);
  }
  return points;
}

TEST(ActuatorSpaceTest, ThinsEvenlyAsTheOracleDid) {
  for (const auto& texts : std::vector<std::vector<std::string>>{
           {"uniquenessRatio"},
           {"uniquenessRatio=0:60", "blockSize=5:21"},
           {"blockSize=5:9", "gain=0.5:2", "preFilterType"},
           {"numDisparities=16:512", "textureThreshold=0:50", "uniquenessRatio=0:3"}}) {
    const ActuatorSpace space = Space(texts, ActuatorForm::kBox);
    for (int max_points : {1, 2, 9, 30, 64, 100, 500, 4000}) {
      EXPECT_EQ(space.Thin(max_points), ReferenceThin(space, max_points))
          << texts.front() << " " << max_points;
    }
  }
  const ActuatorSpace space = Space({"blockSize=5:9", "uniquenessRatio=0:100"}, ActuatorForm::kBox);
  const auto points = space.Thin(16);  // 4 per axis, but blockSize has only 3 values.
  ASSERT_EQ(points.size(), 3u * 4u);
  EXPECT_THAT(space.Values(points[0]), ElementsAre(5, 0));
  EXPECT_THAT(space.Values(points[1]), ElementsAre(5, 33));
  EXPECT_THAT(space.Values(points.back()), ElementsAre(9, 100));
}

}  // namespace
}  // namespace stereoloop
