#include "stereoloop/controller_options.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "stereoloop/error.h"

namespace stereoloop {
namespace {

using ::testing::ElementsAre;

enum class Mode { kFast, kSlow };

// One field of every kind an option can bind.
struct Toy {
  double rate = 0.25;  // (0, 1]
  int count = 3;       // 1..10
  bool verbose = false;
  std::string label = "a";
  Mode mode = Mode::kSlow;
  std::string method = "x";  // x or y
  std::vector<int> step = {1};
  std::vector<double> weights;  // Empty = auto; each > 0, increasing.
  std::optional<double> limit;  // Unset = none.
  double dither = 0.0;          // 0 = auto, else (0, 0.5].
  double scale = 2.0;           // < 5
};

Toy Big() {
  Toy t;
  t.rate = 1.0;
  t.count = 10;
  return t;
}

void Declare(OptionBinder& b, Toy& t) {
  b.AddPreset("preset", &t, {{"default", Toy()}, {"big", Big()}}, "default or big");
  b.Add("rate", &t.rate, "rate, (0, 1]").GreaterThan(0).AtMost(1).Note("(fraction)");
  b.Add("count", &t.count, "count, 1..10").AtLeast(1).AtMost(10);
  b.Add("verbose", &t.verbose, "print more");
  b.Add("label", &t.label, "any text");
  b.AddChoice("mode", &t.mode, {{"fast", Mode::kFast}, {"slow", Mode::kSlow}}, "fast or slow");
  b.AddChoice("method", &t.method, {"x", "y"}, "x or y");
  b.Add("step", &t.step, "one value or a list, each >= 1").AtLeast(1).Note("lattice step");
  b.Add("weights", &t.weights, "weights, each > 0, increasing; auto = equal")
      .GreaterThan(0)
      .Require(
          [](const std::vector<double>& w) {
            for (std::size_t i = 1; i < w.size(); ++i) {
              if (w[i] <= w[i - 1]) return false;
            }
            return true;
          },
          "must be increasing")
      .Word("auto", {});
  b.Add("limit", &t.limit, "stop below this; none = off")
      .Word("none", std::nullopt)
      .Word("off", std::nullopt);
  b.Add("dither", &t.dither, "amplitude, (0, 0.5]; auto = chosen")
      .GreaterThan(0)
      .AtMost(0.5)
      .Note("of the box, or auto")
      .Word("auto", 0.0);
  b.Add("scale", &t.scale, "scale, < 5").LessThan(5);
}

// Sets `values` on a default Toy; the Toy after it, or the message of the exception.
struct Outcome {
  Toy toy;
  std::string error;
};
Outcome Set(const std::map<std::string, std::string>& values, const std::string& owner = "toy") {
  Outcome out;
  OptionBinder b(owner);
  Declare(b, out.toy);
  try {
    b.Set(values);
  } catch (const InvalidArgument& e) {
    out.error = e.what();
  }
  return out;
}
std::string SetError(const std::map<std::string, std::string>& values) { return Set(values).error; }

TEST(OptionBinderTest, ListsEveryOptionWithItsDefaultInDeclarationOrder) {
  Toy defaults;
  OptionBinder b("toy");
  Declare(b, defaults);
  std::vector<std::string> rendered;
  for (const OptionInfo& o : b.List()) rendered.push_back(o.name + "=" + o.default_value);
  EXPECT_THAT(rendered, ElementsAre("preset=default", "rate=0.25", "count=3", "verbose=false",
                                    "label=a", "mode=slow", "method=x", "step=1", "weights=auto",
                                    "limit=none", "dither=auto", "scale=2"));
  EXPECT_EQ(b.List()[1].help, "rate, (0, 1]");
  EXPECT_EQ(b.Names().front(), "preset");
  EXPECT_EQ(b.Names().size(), b.List().size());
}

TEST(OptionBinderTest, RendersCurrentValuesAsTheyAreParsed) {
  Toy t;
  t.rate = 1e-4;
  t.step = {1, 20};
  t.weights = {0.5, 2};
  t.limit = -1.5;
  t.dither = 0.08;
  t.mode = Mode::kFast;
  OptionBinder b;
  Declare(b, t);
  std::map<std::string, std::string> text;
  for (const OptionInfo& o : b.List()) text[o.name] = o.default_value;
  EXPECT_EQ(text["rate"], "0.0001");
  EXPECT_EQ(text["step"], "1,20");
  EXPECT_EQ(text["weights"], "0.5,2");
  EXPECT_EQ(text["limit"], "-1.5");
  EXPECT_EQ(text["dither"], "0.08");
  EXPECT_EQ(text["mode"], "fast");
  // The listed text is accepted back and gives the same values.
  text.erase("preset");
  const Outcome back = Set(text);
  ASSERT_EQ(back.error, "");
  EXPECT_EQ(back.toy.rate, t.rate);
  EXPECT_EQ(back.toy.step, t.step);
  EXPECT_EQ(back.toy.weights, t.weights);
  EXPECT_EQ(back.toy.limit, t.limit);
  EXPECT_EQ(back.toy.mode, t.mode);
}

TEST(OptionBinderTest, AssignsEveryKind) {
  const Outcome o = Set({{"rate", "0.5"},
                         {"count", "10"},
                         {"verbose", "yes"},
                         {"label", "hello world"},
                         {"mode", "fast"},
                         {"method", "y"},
                         {"step", "1,20"},
                         {"weights", "0.5,2"},
                         {"limit", "-1.5"},
                         {"dither", "0.1"}});
  ASSERT_EQ(o.error, "");
  EXPECT_EQ(o.toy.rate, 0.5);
  EXPECT_EQ(o.toy.count, 10);
  EXPECT_TRUE(o.toy.verbose);
  EXPECT_EQ(o.toy.label, "hello world");
  EXPECT_EQ(o.toy.mode, Mode::kFast);
  EXPECT_EQ(o.toy.method, "y");
  EXPECT_EQ(o.toy.step, (std::vector<int>{1, 20}));
  EXPECT_EQ(o.toy.weights, (std::vector<double>{0.5, 2.0}));
  EXPECT_EQ(o.toy.limit, -1.5);
  EXPECT_EQ(o.toy.dither, 0.1);
  // One value is a list of one.
  EXPECT_EQ(Set({{"step", "3"}}).toy.step, std::vector<int>{3});
}

TEST(OptionBinderTest, AcceptsEveryBoolForm) {
  for (const char* yes : {"true", "1", "yes", "on"}) {
    const Outcome o = Set({{"verbose", yes}});
    EXPECT_EQ(o.error, "") << yes;
    EXPECT_TRUE(o.toy.verbose) << yes;
  }
  Toy on;
  on.verbose = true;
  for (const char* no : {"false", "0", "no", "off"}) {
    OptionBinder b("toy");
    Toy t = on;
    Declare(b, t);
    b.Set({{"verbose", no}});
    EXPECT_FALSE(t.verbose) << no;
  }
  for (const char* bad : {"True", "y", "2", "maybe"}) {
    EXPECT_EQ(SetError({{"verbose", bad}}),
              std::string("toy option verbose = '") + bad + "': expected true or false");
  }
}

TEST(OptionBinderTest, WordsStandForValues) {
  Outcome o = Set({{"weights", "auto"}, {"limit", "off"}, {"dither", "auto"}});
  ASSERT_EQ(o.error, "");
  EXPECT_TRUE(o.toy.weights.empty());
  EXPECT_FALSE(o.toy.limit.has_value());
  EXPECT_EQ(o.toy.dither, 0.0);
  // A number equal to a word's value is checked like any number: 0 is not auto.
  EXPECT_EQ(SetError({{"dither", "0"}}),
            "toy option dither = 0; must be in (0, 0.5] of the box, or auto");
}

TEST(OptionBinderTest, MalformedValuesNameTheOptionAndWhatWasExpected) {
  EXPECT_EQ(SetError({{"rate", "fast"}}), "toy option rate = 'fast': not a number");
  EXPECT_EQ(SetError({{"rate", "0.5x"}}), "toy option rate = '0.5x': not a number");
  EXPECT_EQ(SetError({{"rate", "inf"}}), "toy option rate = 'inf': not a number");
  EXPECT_EQ(SetError({{"rate", "nan"}}), "toy option rate = 'nan': not a number");
  EXPECT_EQ(SetError({{"count", "2.5"}}), "toy option count = '2.5': not an integer");
  EXPECT_EQ(SetError({{"count", "99999999999"}}), "toy option count = '99999999999': not an integer");
  EXPECT_EQ(SetError({{"mode", "medium"}}), "toy option mode = 'medium': expected fast or slow");
  EXPECT_EQ(SetError({{"method", "z"}}), "toy option method = 'z': expected x or y");
  EXPECT_EQ(SetError({{"step", "1,"}}),
            "toy option step = '1,': expected a comma-separated list of integers");
  EXPECT_EQ(SetError({{"step", "1,,2"}}),
            "toy option step = '1,,2': expected a comma-separated list of integers");
  EXPECT_EQ(SetError({{"step", "1.5"}}),
            "toy option step = '1.5': expected a comma-separated list of integers");
  EXPECT_EQ(SetError({{"weights", "0.5,x"}}),
            "toy option weights = '0.5,x': expected a comma-separated list of numbers or auto");
  EXPECT_EQ(SetError({{"limit", "low"}}), "toy option limit = 'low': expected a number, none or off");
  EXPECT_EQ(SetError({{"preset", "huge"}}), "toy option preset = 'huge': expected default or big");
}

TEST(OptionBinderTest, OutOfRangeValuesSayTheRange) {
  EXPECT_EQ(SetError({{"rate", "0"}}), "toy option rate = 0; must be in (0, 1] (fraction)");
  EXPECT_EQ(SetError({{"rate", "1.5"}}), "toy option rate = 1.5; must be in (0, 1] (fraction)");
  EXPECT_EQ(SetError({{"rate", "1"}}), "");  // Inclusive.
  EXPECT_EQ(SetError({{"count", "0"}}), "toy option count = 0; must be 1..10");
  EXPECT_EQ(SetError({{"count", "11"}}), "toy option count = 11; must be 1..10");
  EXPECT_EQ(SetError({{"scale", "5"}}), "toy option scale = 5; must be < 5");
  EXPECT_EQ(SetError({{"scale", "-7"}}), "");
  EXPECT_EQ(SetError({{"step", "0"}}), "toy option step = 0; must be >= 1 lattice step");
  EXPECT_EQ(SetError({{"step", "1,0"}}),
            "toy option step = 1,0; each value must be >= 1 lattice step");
  EXPECT_EQ(SetError({{"weights", "0.5,-1"}}), "toy option weights = 0.5,-1; each value must be > 0");
  EXPECT_EQ(SetError({{"weights", "2,1"}}), "toy option weights = 2,1; must be increasing");
}

TEST(OptionBinderTest, RejectedValueLeavesItsFieldAlone) {
  const Outcome o = Set({{"rate", "7"}});
  EXPECT_NE(o.error, "");
  EXPECT_EQ(o.toy.rate, Toy().rate);
}

TEST(OptionBinderTest, UnknownKeyListsTheKnownOnesBeforeAnythingIsAssigned) {
  const Outcome o = Set({{"count", "5"}, {"rte", "0.5"}});
  EXPECT_EQ(o.error,
            "unknown option 'rte' of toy (known: preset, rate, count, verbose, label, mode, "
            "method, step, weights, limit, dither, scale)");
  EXPECT_EQ(o.toy.count, Toy().count);
  // Without an owner, messages name only the option.
  EXPECT_THAT(Set({{"rte", "1"}}, "").error,
              ::testing::StartsWith("unknown option 'rte' (known: "));
  EXPECT_EQ(Set({{"rate", "x"}}, "").error, "rate = 'x': not a number");
}

TEST(OptionBinderTest, PresetGoesFirstAndOtherKeysOverrideIt) {
  // "count" sorts before "preset": the order of the keys does not matter.
  const Outcome o = Set({{"preset", "big"}, {"count", "2"}});
  ASSERT_EQ(o.error, "");
  EXPECT_EQ(o.toy.rate, Big().rate);
  EXPECT_EQ(o.toy.count, 2);
  EXPECT_EQ(Set({{"preset", "default"}}).toy.count, Toy().count);
}

TEST(OptionBinderTest, ValidateChecksFieldsSetInCode) {
  auto validate = [](Toy t) {
    OptionBinder b("toy");
    Declare(b, t);
    std::string why;
    return b.Validate(&why) ? std::string("valid") : why;
  };
  EXPECT_EQ(validate(Toy()), "valid");
  EXPECT_EQ(validate(Big()), "valid");
  Toy t;
  t.rate = 2.0;
  EXPECT_EQ(validate(t), "toy option rate = 2; must be in (0, 1] (fraction)");
  t = Toy();
  t.rate = std::numeric_limits<double>::infinity();
  EXPECT_EQ(validate(t), "toy option rate = inf; must be in (0, 1] (fraction)");
  t = Toy();
  t.scale = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(validate(t), "toy option scale = nan; must be < 5");
  t = Toy();
  t.dither = 0.0;  // The value of "auto".
  EXPECT_EQ(validate(t), "valid");
  t.dither = 0.7;
  EXPECT_EQ(validate(t), "toy option dither = 0.7; must be in (0, 0.5] of the box, or auto");
  t = Toy();
  t.mode = static_cast<Mode>(7);
  EXPECT_EQ(validate(t), "toy option mode = '7': expected fast or slow");
  t = Toy();
  t.method = "z";
  EXPECT_EQ(validate(t), "toy option method = 'z': expected x or y");
  t = Toy();
  t.step = {2, 0};
  EXPECT_EQ(validate(t), "toy option step = 2,0; each value must be >= 1 lattice step");
  t = Toy();
  t.weights = {3, 1};
  EXPECT_EQ(validate(t), "toy option weights = 3,1; must be increasing");
  // The first violation in declaration order is reported.
  t = Toy();
  t.scale = 9;
  t.count = 0;
  EXPECT_EQ(validate(t), "toy option count = 0; must be 1..10");
  // No message wanted.
  OptionBinder b;
  Declare(b, t);
  EXPECT_FALSE(b.Validate(nullptr));
}

TEST(OptionBinderTest, ParseHelpersKeepTheirMessages) {
  EXPECT_EQ(ParseOptionDouble("es", "gain", "0.5"), 0.5);
  EXPECT_EQ(ParseOptionInt("es", "max_iterations", "-3"), -3);
  EXPECT_TRUE(ParseOptionBool("es", "normalize", "on"));
  auto message = [](auto parse) {
    try {
      parse();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message([] { ParseOptionDouble("es", "gain", "fast"); }),
            "es option gain = 'fast': not a number");
  EXPECT_EQ(message([] { ParseOptionInt("es", "max_iterations", "1e3"); }),
            "es option max_iterations = '1e3': not an integer");
  EXPECT_EQ(message([] { ParseOptionBool("es", "normalize", "maybe"); }),
            "es option normalize = 'maybe': expected true or false");
}

}  // namespace
}  // namespace stereoloop
