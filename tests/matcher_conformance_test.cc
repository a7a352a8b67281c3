// The matcher conformance suite: every registered matcher keeps the Matcher contract
// (libcore/include/stereoloop/matcher.h, parameter.h, disparity.h). A matcher is tested here the
// moment it registers; tests of what one matcher does that the others need not (OpenCV parity,
// fast-bm's caches) stay beside its code.
//
// Pairs:
//   small   the synthetic scene at 160x120 (exact GT, disparities about 6..15 px), built once;
//   flat    the same with a 56x56 flat grey patch in both views (no texture to match);
//   noise   random texture shifted by 5 px, at random small sizes (the domain fuzz);
//   tsukuba the Middlebury 2001 pair from the shared data (384x288, GT 5..14 px).
// Parameter sets: the defaults, and each parameter in turn at its lo, middle and hi with the
// others at their defaults (those that the spec accepts on the pair), so every parameter reaches
// the matcher at the corners of its box.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "stereoloop/disparity.h"
#include "stereoloop/error.h"
#include "stereoloop/matcher.h"
#include "stereoloop/parameter.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"
#include "test_util.h"

namespace stereoloop {
namespace {

using ::testing::HasSubstr;

// ---- helpers ---------------------------------------------------------------------------------

std::vector<std::string> MatcherNames() { return MatcherRegistry::Instance().Names(); }

std::string TestName(const std::string& s) {
  std::string out;
  for (char ch : s) out += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  return out;
}

std::unique_ptr<Matcher> Create(const std::string& name) {
  return MatcherRegistry::Instance().Create(name);
}

const StereoPair& SmallPair() {
  static const StereoPair pair = LoadScene("synthetic:width=160,height=120");
  return pair;
}

// The flat patch: 56x56 px of grey 128 at the same place in both views, centred in the image.
const cv::Rect kFlatPatch(52, 32, 56, 56);

const StereoPair& FlatPatchPair() {
  static const StereoPair pair = [] {
    StereoPair p = SmallPair();
    p.name = "synthetic-flat-patch";
    p.left = p.left.clone();
    p.right = p.right.clone();
    p.left(kFlatPatch).setTo(128);
    p.right(kFlatPatch).setTo(128);
    return p;
  }();
  return pair;
}

// Random texture; the right view is the left shifted by 5 px (true disparity 5).
StereoPair NoisePair(cv::Size size, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat scene(size.height, size.width + 5, CV_8UC1);
  rng.fill(scene, cv::RNG::UNIFORM, 0, 256);
  StereoPair pair;
  pair.name = "noise";
  pair.left = scene.colRange(5, size.width + 5).clone();
  pair.right = scene.colRange(0, size.width).clone();
  return pair;
}

const StereoPair& TsukubaPair() {
  static const StereoPair pair =
      LoadScene(testing::DataPath("middlebury2001_2003/tsukuba").string());
  return pair;
}

// `values` with only the names `spec` knows (so that a shared recipe fits every matcher).
ParameterSet Known(const ParameterSpec& spec, const ParameterSet& values) {
  ParameterSet out;
  for (const auto& [name, value] : values) {
    if (spec.Find(name) != nullptr) out[name] = value;
  }
  return out;
}

// The search range the pairs above need (the synthetic scene at 160 px and tsukuba lie below
// 16 px), where the matcher has these parameters.
ParameterSet SmallRange(const ParameterSpec& spec) {
  return Known(spec, {{"minDisparity", 0}, {"numDisparities", 16}});
}

// Legal values of `p` to probe: default, lo, the lattice point nearest the middle, hi; every
// code of a choice.
std::vector<double> ProbeValues(const Parameter& p) {
  std::vector<double> values = {p.default_value, p.lo, p.Snap(0.5 * (p.lo + p.hi)), p.hi};
  if (p.kind == ParameterKind::kReal) values.push_back(p.lo + (p.hi - p.lo) / 3.0);
  if (p.kind == ParameterKind::kChoice) {
    for (const auto& [code, label] : p.choices) values.push_back(code);
  }
  return values;
}

// The defaults, then each parameter at each probe value over `base`, kept when the spec accepts
// it on an image of `size` (rules included), without repeats.
std::vector<ParameterSet> ParameterSets(const ParameterSpec& spec, const ParameterSet& base,
                                        cv::Size size) {
  std::vector<ParameterSet> sets;
  std::set<ParameterSet> seen;
  auto add = [&](const ParameterSet& v) {
    const ParameterSet complete = spec.Complete(v);
    if (spec.Validate(complete, size, nullptr) && seen.insert(complete).second) {
      sets.push_back(complete);
    }
  };
  add(base);
  for (const Parameter& p : spec.parameters()) {
    for (double value : ProbeValues(p)) {
      ParameterSet v = base;
      v[p.name] = value;
      add(v);
    }
  }
  return sets;
}

// Values of `p` outside its domain, each with what makes it illegal.
std::vector<std::pair<double, std::string>> IllegalValues(const Parameter& p) {
  std::vector<std::pair<double, std::string>> out;
  const double step = p.kind == ParameterKind::kReal ? 1.0 : p.LatticeStep();
  out.push_back({p.lo - step, "below lo"});
  out.push_back({p.hi + step, "above hi"});
  out.push_back({std::numeric_limits<double>::quiet_NaN(), "NaN"});
  out.push_back({std::numeric_limits<double>::infinity(), "+inf"});
  out.push_back({-std::numeric_limits<double>::infinity(), "-inf"});
  switch (p.kind) {
    case ParameterKind::kReal:
      break;
    case ParameterKind::kInteger:
      if (p.lo + 0.5 < p.hi) out.push_back({p.lo + 0.5, "not an integer"});
      break;
    case ParameterKind::kOdd: {
      const double even = std::fmod(std::abs(p.lo), 2.0) == 0.0 ? p.lo : p.lo + 1.0;
      if (even <= p.hi) out.push_back({even, "even"});
      if (p.lo + 0.5 < p.hi) out.push_back({p.lo + 0.5, "not an integer"});
      break;
    }
    case ParameterKind::kMultipleOf:
      if (p.step > 1.0 && p.lo + 1.0 < p.hi) {
        out.push_back({p.lo + 1.0, "not a multiple of the step"});
      }
      if (p.lo + 0.5 < p.hi) out.push_back({p.lo + 0.5, "not an integer"});
      break;
    case ParameterKind::kChoice: {
      double max_code = -std::numeric_limits<double>::infinity();
      for (const auto& [code, label] : p.choices) max_code = std::max(max_code, double(code));
      out.push_back({max_code + 1.0, "not a choice"});
      out.push_back({p.choices.front().first + 0.5, "between choices"});
      break;
    }
  }
  return out;
}

// Bit-for-bit equality of two maps (NaN-safe): same size and type, same bytes.
bool BitEqual(const cv::Mat& a, const cv::Mat& b) {
  if (a.empty() || b.empty()) return a.empty() && b.empty();
  if (a.size() != b.size() || a.type() != b.type()) return false;
  const std::size_t row_bytes = a.cols * a.elemSize();
  for (int y = 0; y < a.rows; ++y) {
    if (std::memcmp(a.ptr(y), b.ptr(y), row_bytes) != 0) return false;
  }
  return true;
}

bool SameOutput(const Disparity& a, const Disparity& b) {
  return BitEqual(a.value, b.value) && BitEqual(a.valid, b.valid) &&
         BitEqual(a.uniqueness_margin, b.uniqueness_margin) && a.roi == b.roi;
}

// A copy that owns its pixels (a result's maps may share the matcher's buffers).
Disparity DeepCopy(const Disparity& d) {
  Disparity out;
  out.value = d.value.clone();
  out.valid = d.valid.clone();
  out.uniqueness_margin = d.uniqueness_margin.clone();
  out.best_cost = d.best_cost.clone();
  out.cost_curvature = d.cost_curvature.clone();
  out.roi = d.roi;
  return out;
}

std::string Describe(const ParameterSpec& spec, const ParameterSet& v) {
  return FormatParameters(spec, v);
}

// The what() of the exception `fn` throws, which must be of type E; fails the test otherwise.
template <class E>
std::string MessageOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  } catch (const cv::Exception& e) {
    ADD_FAILURE() << "an OpenCV exception escaped: " << e.what();
    return "";
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no exception";
  return "";
}

// NaN pixels of a CV_32FC1 map where `mask` is set.
int CountNan(const cv::Mat& map, const cv::Mat& mask) {
  int n = 0;
  for (int y = 0; y < map.rows; ++y) {
    const float* m = map.ptr<float>(y);
    const uchar* k = mask.ptr<uchar>(y);
    for (int x = 0; x < map.cols; ++x) n += k[x] != 0 && std::isnan(m[x]);
  }
  return n;
}

// The Disparity contract (disparity.h, matcher.h) on one result of `matcher` for `pair`.
void ExpectWellFormed(const Matcher& matcher, const StereoPair& pair, const Disparity& d,
                      const std::string& where) {
  ASSERT_EQ(d.value.type(), CV_32FC1) << where;
  ASSERT_EQ(d.valid.type(), CV_8UC1) << where;
  ASSERT_EQ(d.value.size(), pair.size()) << where;
  ASSERT_EQ(d.valid.size(), pair.size()) << where;
  EXPECT_EQ(d.roi, cv::Rect(0, 0, pair.size().width, pair.size().height))
      << where << ": the result's roi is the whole image";
  // The validity mask is binary, and every valid value is a finite disparity.
  EXPECT_EQ(cv::countNonZero((d.valid != 0) & (d.valid != 255)), 0) << where;
  cv::Mat finite;
  cv::compare(cv::abs(d.value), std::numeric_limits<float>::max(), finite, cv::CMP_LE);
  EXPECT_EQ(cv::countNonZero(d.valid & ~finite), 0) << where << ": non-finite valid values";
  if (matcher.ProvidesUniquenessMargin()) {
    ASSERT_EQ(d.uniqueness_margin.type(), CV_32FC1) << where;
    ASSERT_EQ(d.uniqueness_margin.size(), pair.size()) << where;
    // >= 1 (the runner-up is never better than the best), +inf allowed, never NaN.
    EXPECT_EQ(cv::countNonZero(d.valid & (d.uniqueness_margin < 1.0f)), 0) << where;
    EXPECT_EQ(CountNan(d.uniqueness_margin, d.valid), 0) << where;
  } else {
    EXPECT_TRUE(d.uniqueness_margin.empty())
        << where << ": ProvidesUniquenessMargin() is false but a margin map came back";
  }
}

// Valid disparities lie in [minDisparity, minDisparity + numDisparities), and the columns that
// no disparity of that range maps into the right image (x < minDisparity, and
// x > width - 1 + minDisparity + numDisparities - 1) are invalid. Only for matchers with these
// parameters.
void ExpectInsideTheSearchRange(const ParameterSet& v, const Disparity& d,
                                const std::string& where) {
  if (!v.count("minDisparity") || !v.count("numDisparities")) return;
  const double min_d = v.at("minDisparity"), num_d = v.at("numDisparities");
  const cv::Mat below = d.value < min_d, above = d.value >= min_d + num_d;
  EXPECT_EQ(cv::countNonZero(d.valid & (below | above)), 0)
      << where << ": valid values outside [" << min_d << ", " << min_d + num_d << ")";
  const int width = d.valid.cols;
  const int first = static_cast<int>(std::clamp(min_d, 0.0, double(width)));
  const int last = static_cast<int>(std::clamp(width - 1 + min_d + num_d - 1, -1.0, width - 1.0));
  if (first > 0) {
    EXPECT_EQ(cv::countNonZero(d.valid.colRange(0, first)), 0)
        << where << ": columns 0.." << first - 1 << " cannot be matched";
  }
  if (last + 1 < width) {
    EXPECT_EQ(cv::countNonZero(d.valid.colRange(last + 1, width)), 0)
        << where << ": columns " << last + 1 << ".." << width - 1 << " cannot be matched";
  }
}

class MatcherContract : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    matcher_ = Create(GetParam());
    ASSERT_NE(matcher_, nullptr);
  }
  const ParameterSpec& spec() const { return matcher_->Spec(); }
  std::unique_ptr<Matcher> matcher_;
};

// ---- the parameter spec ----------------------------------------------------------------------

TEST_P(MatcherContract, SpecIsOwnedNamedAndEveryParameterHasHelpAndABox) {
  EXPECT_EQ(spec().owner(), GetParam()) << "messages name the matcher as registered";
  ASSERT_FALSE(spec().parameters().empty());
  EXPECT_EQ(&matcher_->Clone()->Spec(), &spec()) << "a clone has the same spec";
  for (const Parameter& p : spec().parameters()) {
    SCOPED_TRACE(p.name);
    EXPECT_FALSE(p.help.empty());
    EXPECT_FALSE(p.DescribeDomain().empty());
    EXPECT_LT(p.lo, p.hi) << "a controller needs a box with room to move";
    if (p.IsIntegral()) {
      EXPECT_GT(p.LatticeSize(), 1);
    }
    EXPECT_TRUE(p.Accepts(p.default_value));
  }
}

TEST_P(MatcherContract, ValuesRoundTripThroughTheirTextForm) {
  for (const Parameter& p : spec().parameters()) {
    for (double v : ProbeValues(p)) {
      SCOPED_TRACE(p.name + " = " + p.Format(v));
      ASSERT_TRUE(p.Accepts(v));
      EXPECT_EQ(p.Snap(v), v) << "a legal value snaps onto itself";
      const std::string text = p.Format(v);
      EXPECT_FALSE(text.empty());
      double back = 0.0;
      ASSERT_NO_THROW(back = p.Parse(text));
      EXPECT_EQ(back, v) << "'" << text << "'";
      const auto [name, parsed] = ParseAssignment(spec(), p.name + "=" + text);
      EXPECT_EQ(name, p.name);
      EXPECT_EQ(parsed, v);
    }
  }
  // A whole set: FormatParameters' "name=value ..." parses back to the same set.
  ParameterSet corner = spec().Defaults();
  for (const Parameter& p : spec().parameters()) corner[p.name] = p.Snap(0.5 * (p.lo + p.hi));
  for (const ParameterSet& v : {spec().Defaults(), corner}) {
    std::istringstream words(FormatParameters(spec(), v));
    ParameterSet back;
    std::string word;
    while (words >> word) back.insert(ParseAssignment(spec(), word));
    EXPECT_EQ(back, v) << FormatParameters(spec(), v);
  }
}

TEST_P(MatcherContract, CompleteFillsEveryMissingNameWithItsDefault) {
  const ParameterSet defaults = spec().Defaults();
  ASSERT_EQ(defaults.size(), spec().parameters().size());
  for (const Parameter& p : spec().parameters()) EXPECT_EQ(defaults.at(p.name), p.default_value);
  EXPECT_EQ(spec().Complete({}), defaults);
  for (const Parameter& p : spec().parameters()) {
    const double other = p.default_value == p.lo ? p.hi : p.lo;
    ParameterSet expected = defaults;
    expected[p.name] = other;
    EXPECT_EQ(spec().Complete({{p.name, other}}), expected) << p.name;
  }
  // Validation sees missing names at their defaults too.
  std::string why;
  EXPECT_TRUE(spec().Validate({}, SmallPair().size(), &why)) << why;
  EXPECT_TRUE(spec().Validate(defaults, SmallPair().size(), &why)) << why;
}

TEST_P(MatcherContract, UnknownNamesAreRejectedListingTheKnownOnes) {
  const ParameterSet stranger = {{"noSuchParameter", 1.0}};
  auto expect_listing = [&](const std::string& message, const std::string& where) {
    EXPECT_THAT(message, HasSubstr("noSuchParameter")) << where;
    EXPECT_THAT(message, HasSubstr(GetParam())) << where;
    for (const Parameter& p : spec().parameters()) EXPECT_THAT(message, HasSubstr(p.name)) << where;
  };
  expect_listing(MessageOf<NotFound>([&] { spec().Complete(stranger); }), "Complete");
  expect_listing(MessageOf<NotFound>([&] { spec().Get("noSuchParameter"); }), "Get");
  expect_listing(MessageOf<NotFound>([&] { ParseAssignment(spec(), "noSuchParameter=1"); }),
                 "ParseAssignment");
  std::string why;
  EXPECT_FALSE(spec().Validate(stranger, SmallPair().size(), &why));
  expect_listing(why, "Validate");
  expect_listing(MessageOf<NotFound>([&] { matcher_->Compute(SmallPair(), stranger); }), "Compute");
}

// ---- domains are enforced --------------------------------------------------------------------

TEST_P(MatcherContract, ValuesOutsideTheirDomainAreRejectedBeforeAnyCompute) {
  const StereoPair& pair = SmallPair();
  const ParameterSet base = SmallRange(spec());
  const Disparity before = DeepCopy(matcher_->Compute(pair, base));
  int cases = 0;
  for (const Parameter& p : spec().parameters()) {
    for (const auto& [value, why_illegal] : IllegalValues(p)) {
      const std::string where = p.name + " = " + std::to_string(value) + " (" + why_illegal + ")";
      SCOPED_TRACE(where);
      ++cases;
      EXPECT_FALSE(p.Accepts(value));
      ParameterSet v = base;
      v[p.name] = value;
      // Validation says so, naming the parameter, without a matcher or an image ...
      std::string error;
      EXPECT_FALSE(spec().Validate(v, cv::Size(), &error));
      EXPECT_THAT(error, HasSubstr(p.name));
      EXPECT_FALSE(spec().Validate(v, pair.size(), nullptr));
      EXPECT_THROW(spec().CheckValid(v, pair.size()), InvalidArgument);
      // ... the text form is refused ...
      EXPECT_THROW(p.Parse(p.Format(value)), InvalidArgument);
      EXPECT_THROW(ParseAssignment(spec(), p.name + "=" + p.Format(value)), InvalidArgument);
      // ... and Compute throws the project's InvalidArgument naming it (not OpenCV's exception,
      // not a crash, not a map computed from a silently changed value).
      EXPECT_THAT(MessageOf<InvalidArgument>([&] { matcher_->Compute(pair, v); }),
                  HasSubstr(p.name));
    }
  }
  EXPECT_GE(cases, 5 * static_cast<int>(spec().parameters().size()));
  // The rejected calls left nothing behind.
  EXPECT_TRUE(SameOutput(matcher_->Compute(pair, base), before));
}

TEST_P(MatcherContract, BadPairsAreRejected) {
  const StereoPair& good = SmallPair();
  StereoPair colour = good;
  cv::cvtColor(good.left, colour.left, cv::COLOR_GRAY2BGR);
  cv::cvtColor(good.right, colour.right, cv::COLOR_GRAY2BGR);
  EXPECT_THAT(MessageOf<InvalidArgument>([&] { matcher_->Compute(colour, {}); }),
              HasSubstr("8-bit"));
  StereoPair sizes = good;
  sizes.right = good.right.colRange(0, good.right.cols - 10).clone();
  EXPECT_THAT(MessageOf<InvalidArgument>([&] { matcher_->Compute(sizes, {}); }),
              HasSubstr("150x120"));
  MessageOf<InvalidArgument>([&] { matcher_->Compute(StereoPair{}, {}); });
}

// Random vectors, a few values outside their domains, on random small images: each call either
// computes (and the spec accepts the vector on that size) or throws InvalidArgument (and the spec
// rejects it). Nothing else escapes: no OpenCV exception, no ComputeError for a vector the spec
// accepts, no crash for one it should have refused.
TEST_P(MatcherContract, ComputesExactlyWhatTheSpecAccepts) {
  cv::RNG rng(99);
  int computed = 0, rejected = 0;
  const int kTrials = 300;
  for (int trial = 0; trial < kTrials; ++trial) {
    const cv::Size size(rng.uniform(4, 320), rng.uniform(2, 120));
    const StereoPair pair = NoisePair(size, trial);
    ParameterSet v;
    for (const Parameter& p : spec().parameters()) {
      const double span = p.hi - p.lo;
      if (rng.uniform(0.0, 1.0) < 0.03) {
        v[p.name] = rng.uniform(p.lo - span, p.hi + span);  // Usually illegal.
      } else {
        // Near the default mostly, so that the search range often fits the small images.
        const double u = rng.uniform(0.0, 1.0);
        const double target = rng.uniform(p.lo, p.hi);
        v[p.name] = p.Snap(p.default_value + (target - p.default_value) * u * u * u * u);
      }
    }
    const std::string where =
        std::to_string(size.width) + "x" + std::to_string(size.height) + " " + Describe(spec(), v);
    try {
      const Disparity d = matcher_->Compute(pair, v);
      EXPECT_TRUE(spec().Validate(v, size, nullptr)) << where;
      ExpectWellFormed(*matcher_, pair, d, where);
      ++computed;
    } catch (const InvalidArgument&) {
      EXPECT_FALSE(spec().Validate(v, size, nullptr)) << where;
      ++rejected;
    } catch (const std::exception& e) {
      ADD_FAILURE() << where << ": " << e.what();
    }
  }
  // Both outcomes were exercised.
  EXPECT_GT(computed, kTrials / 5);
  EXPECT_GT(rejected, kTrials / 10);
}

// ---- output ----------------------------------------------------------------------------------

TEST_P(MatcherContract, IsDeterministicAndForgetsThePreviousCall) {
  const StereoPair& pair = SmallPair();
  const std::vector<ParameterSet> sets = ParameterSets(spec(), SmallRange(spec()), pair.size());
  ASSERT_GE(sets.size(), spec().parameters().size());
  std::vector<Disparity> first;
  for (const ParameterSet& v : sets) {
    const Disparity d = matcher_->Compute(pair, v);
    ExpectWellFormed(*matcher_, pair, d, Describe(spec(), v));
    first.push_back(DeepCopy(d));
  }
  // Again, on the same instance after every other set, and in reverse order on a fresh one.
  for (std::size_t i = 0; i < sets.size(); ++i) {
    EXPECT_TRUE(SameOutput(matcher_->Compute(pair, sets[i]), first[i]))
        << Describe(spec(), sets[i]);
  }
  const std::unique_ptr<Matcher> fresh = Create(GetParam());
  for (std::size_t i = sets.size(); i-- > 0;) {
    EXPECT_TRUE(SameOutput(fresh->Compute(pair, sets[i]), first[i])) << Describe(spec(), sets[i]);
  }
  // Not vacuous: the sets give different maps.
  int distinct = 0;
  for (std::size_t i = 1; i < first.size(); ++i) distinct += !SameOutput(first[i], first[0]);
  EXPECT_GT(distinct, 0);
}

TEST_P(MatcherContract, EarlierResultsAreNotChangedByLaterComputes) {
  // A result's maps may share memory with the matcher's buffers, read-only: a later Compute on
  // this instance or a clone must not write into a map someone still holds.
  const StereoPair& pair = SmallPair();
  const std::vector<ParameterSet> sets = ParameterSets(spec(), SmallRange(spec()), pair.size());
  const std::unique_ptr<Matcher> clone = matcher_->Clone();
  std::vector<Disparity> held, copies;
  for (const ParameterSet& v : sets) {
    held.push_back(matcher_->Compute(pair, v));
    copies.push_back(DeepCopy(held.back()));
  }
  for (const ParameterSet& v : sets) clone->Compute(pair, v);
  for (const ParameterSet& v : sets) matcher_->Compute(FlatPatchPair(), v);
  for (std::size_t i = 0; i < sets.size(); ++i) {
    EXPECT_TRUE(SameOutput(held[i], copies[i])) << Describe(spec(), sets[i]);
  }
}

TEST_P(MatcherContract, AClonesOutputEqualsTheOriginalsAndIsIndependent) {
  const StereoPair& pair = SmallPair();
  const ParameterSet a = spec().Complete(SmallRange(spec()));
  // b: every parameter moved to another legal value that the spec accepts on the pair.
  ParameterSet b = a;
  for (const Parameter& p : spec().parameters()) {
    for (double candidate : {p.Snap(0.5 * (p.lo + p.hi)), p.lo, p.hi}) {
      ParameterSet trial = b;
      trial[p.name] = candidate;
      if (candidate != a.at(p.name) && spec().Validate(trial, pair.size(), nullptr)) {
        b = trial;
        break;
      }
    }
  }
  const Disparity expected_a = DeepCopy(matcher_->Compute(pair, a));
  const std::unique_ptr<Matcher> clone = matcher_->Clone();
  ASSERT_NE(clone.get(), matcher_.get());
  EXPECT_TRUE(SameOutput(clone->Compute(pair, a), expected_a));
  const Disparity expected_b = DeepCopy(clone->Compute(pair, b));
  ASSERT_FALSE(SameOutput(expected_a, expected_b)) << "b = " << Describe(spec(), b);
  // Changing the parameters on one changes nothing on the other, interleaved ...
  EXPECT_TRUE(SameOutput(matcher_->Compute(pair, a), expected_a));
  EXPECT_TRUE(SameOutput(clone->Compute(pair, b), expected_b));
  EXPECT_TRUE(SameOutput(matcher_->Compute(pair, a), expected_a));
  // ... and concurrently (each thread its own instance, as matcher.h asks).
  std::vector<bool> ok_a, ok_b;
  std::thread ta([&] {
    for (int i = 0; i < 4; ++i) ok_a.push_back(SameOutput(matcher_->Compute(pair, a), expected_a));
  });
  std::thread tb([&] {
    for (int i = 0; i < 4; ++i) ok_b.push_back(SameOutput(clone->Compute(pair, b), expected_b));
  });
  ta.join();
  tb.join();
  EXPECT_EQ(ok_a, std::vector<bool>(4, true));
  EXPECT_EQ(ok_b, std::vector<bool>(4, true));
  // A clone of a used instance is as good as a fresh one.
  EXPECT_TRUE(SameOutput(clone->Clone()->Compute(pair, a), expected_a));
}

TEST_P(MatcherContract, InvalidPixelsAreMarkedAndValuesLieInTheSearchRange) {
  const StereoPair& pair = SmallPair();
  int checked = 0;
  for (const ParameterSet& v : ParameterSets(spec(), SmallRange(spec()), pair.size())) {
    const std::string where = Describe(spec(), v);
    const Disparity d = matcher_->Compute(pair, v);
    ExpectWellFormed(*matcher_, pair, d, where);
    ExpectInsideTheSearchRange(v, d, where);
    ++checked;
  }
  // Ranges that leave columns at either border unreachable: minDisparity > 0 (left border) and
  // a range of negative disparities (right border).
  const int num_d = 16;
  for (const int min_d : {8, 24, -8, -24}) {
    const ParameterSet v = spec().Complete(Known(spec(), {{"minDisparity", min_d},
                                                          {"numDisparities", num_d},
                                                          {"textureThreshold", 0},
                                                          {"uniquenessRatio", 0}}));
    if (!v.count("minDisparity") || !spec().Validate(v, pair.size(), nullptr)) continue;
    const std::string where = Describe(spec(), v);
    const Disparity d = matcher_->Compute(pair, v);
    ExpectWellFormed(*matcher_, pair, d, where);
    ExpectInsideTheSearchRange(v, d, where);
    EXPECT_GT(d.ValidCount(), 0) << where << ": the loosest decisions leave no pixel valid";
    ++checked;
  }
  EXPECT_GT(checked, 1);
}

TEST_P(MatcherContract, FindsMostOfTheSyntheticSceneAtItsTrueDisparity) {
  // Not a quality benchmark: the check that the marking above is not vacuous (a matcher that
  // marked everything invalid, or filled everything with noise, would pass it).
  const StereoPair& pair = SmallPair();
  const ParameterSet v = spec().Complete(SmallRange(spec()));
  const Disparity d = matcher_->Compute(pair, v);
  const cv::Mat evaluated = pair.ground_truth->EvaluationMask();
  const cv::Mat filled = d.valid & evaluated;
  cv::Mat error;
  cv::absdiff(d.value, pair.ground_truth->disparity, error);
  const double fill = cv::countNonZero(filled) / double(cv::countNonZero(evaluated));
  const double bad2 = cv::countNonZero((error > 2.0f) & filled) / double(cv::countNonZero(filled));
  EXPECT_GT(fill, 0.3) << Describe(spec(), v);
  EXPECT_LT(bad2, 0.2) << Describe(spec(), v);
}

// Decision parameters that the registered matchers share with OpenCV, at values that refuse
// ambiguous matches; a matcher without them is judged at its defaults.
ParameterSet StrictDecisions(const ParameterSpec& spec) {
  return Known(spec, {{"minDisparity", 0},
                      {"numDisparities", 16},
                      {"uniquenessRatio", 30},
                      {"textureThreshold", 100}});
}

TEST_P(MatcherContract, ATexturelessPatchYieldsInvalidPixelsAtStrictSettings) {
  const StereoPair& pair = FlatPatchPair();
  const ParameterSet v = spec().Complete(StrictDecisions(spec()));
  const Disparity d = matcher_->Compute(pair, v);
  ExpectWellFormed(*matcher_, pair, d, Describe(spec(), v));
  // The patch's interior, 12 px in from its edges (beyond every block the defaults use).
  const cv::Rect interior(kFlatPatch.x + 12, kFlatPatch.y + 12, kFlatPatch.width - 24,
                          kFlatPatch.height - 24);
  const double invalid_share =
      1.0 - cv::countNonZero(d.valid(interior)) / static_cast<double>(interior.area());
  EXPECT_GT(invalid_share, 0.5) << Describe(spec(), v) << ": a flat patch has nothing to match";
  // Around the patch the texture is matched as before.
  const cv::Rect textured(8, 96, 144, 16);
  EXPECT_GT(cv::countNonZero(d.valid(textured)), textured.area() / 5) << Describe(spec(), v);
}

TEST_P(MatcherContract, RealPairIsDeterministicWellFormedAndInRange) {
  const StereoPair& pair = TsukubaPair();
  const ParameterSet v = spec().Complete(SmallRange(spec()));
  const std::string where = pair.name + " " + Describe(spec(), v);
  const Disparity d = DeepCopy(matcher_->Compute(pair, v));
  ExpectWellFormed(*matcher_, pair, d, where);
  ExpectInsideTheSearchRange(v, d, where);
  EXPECT_TRUE(SameOutput(matcher_->Compute(pair, v), d)) << where;
  EXPECT_TRUE(SameOutput(matcher_->Clone()->Compute(pair, v), d)) << where;
  // Most of tsukuba (GT 5..14 px) is found near its GT, and some of it is left invalid.
  const cv::Mat evaluated = pair.ground_truth->EvaluationMask();
  cv::Mat error;
  cv::absdiff(d.value, pair.ground_truth->disparity, error);
  const int good = cv::countNonZero((error <= 2.0f) & d.valid & evaluated);
  EXPECT_GT(good, cv::countNonZero(evaluated) / 2) << where;
  EXPECT_LT(d.ValidCount(), static_cast<int>(pair.left.total())) << where;
}

INSTANTIATE_TEST_SUITE_P(Every, MatcherContract, ::testing::ValuesIn(MatcherNames()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return TestName(info.param);
                         });

TEST(MatcherConformanceTest, EveryBuiltInMatcherIsRegistered) {
  const std::vector<std::string> names = MatcherNames();
  for (const char* expected : {"opencv-bm", "opencv-sgbm", "fast-bm"}) {
    EXPECT_THAT(names, ::testing::Contains(expected));
  }
}

TEST(MatcherConformanceTest, IllegalValuesCoverEveryKindOfDomain) {
  // The generator the domain test relies on, against hand-picked parameters.
  Parameter odd{"blockSize", ParameterKind::kOdd, 5, 255, 1, 21, {}, "h"};
  Parameter multiple{"numDisparities", ParameterKind::kMultipleOf, 16, 512, 16, 64, {}, "h"};
  Parameter choice{"t", ParameterKind::kChoice, 0, 1, 1, 1, {{0, "A"}, {1, "B"}}, "h"};
  for (const Parameter& p : {odd, multiple, choice}) {
    for (const auto& [value, why] : IllegalValues(p)) {
      EXPECT_FALSE(p.Accepts(value)) << p.name << " " << value << " " << why;
    }
  }
  auto has = [](const Parameter& p, const std::string& why) {
    for (const auto& [value, w] : IllegalValues(p)) {
      if (w == why) return true;
    }
    return false;
  };
  EXPECT_TRUE(has(odd, "even"));
  EXPECT_TRUE(has(multiple, "not a multiple of the step"));
  EXPECT_TRUE(has(choice, "not a choice"));
}

}  // namespace
}  // namespace stereoloop
