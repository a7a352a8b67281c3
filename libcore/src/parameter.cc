#include "stereoloop/parameter.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <system_error>

#include "stereoloop/error.h"
#include "stereoloop/text.h"

namespace stereoloop {

namespace {

// Shortest text that reads back as the same double; integral values without a decimal point.
std::string FormatParameterNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == std::floor(v) && std::abs(v) < 1e15) {
    return std::to_string(static_cast<long long>(v));
  }
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  return ec == std::errc() ? std::string(buf, end) : std::to_string(v);
}

bool EqualsIgnoreCase(const std::string& a, const std::string& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

// A number in the whole of `text` (a leading '+' allowed), or nullopt.
std::optional<double> ParseParameterNumber(const std::string& text) {
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+') ++begin;
  if (begin == end || *begin == '+') return std::nullopt;
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(begin, end, v, std::chars_format::general);
  if (ec != std::errc() || ptr != end) return std::nullopt;
  return v;
}

// The integer lattice of an integral, non-choice kind: legal values are base + k·period for
// k in [k_lo, k_hi].
struct Lattice {
  double base = 0.0;
  double period = 1.0;
  double k_lo = 0.0;
  double k_hi = -1.0;  // Empty by default.
  bool empty() const { return k_lo > k_hi; }
  double at(double k) const { return base + k * period; }
};

Lattice LatticeOf(const Parameter& p) {
  Lattice l;
  switch (p.kind) {
    case ParameterKind::kInteger:
      l.base = 0.0;
      l.period = 1.0;
      break;
    case ParameterKind::kOdd:
      l.base = 1.0;
      l.period = 2.0;
      break;
    case ParameterKind::kMultipleOf:
      l.base = 0.0;
      l.period = p.step;
      break;
    default:
      return l;
  }
  if (!(l.period > 0.0) || !std::isfinite(l.period) || !std::isfinite(p.lo) ||
      !std::isfinite(p.hi)) {
    return l;
  }
  l.k_lo = std::ceil((p.lo - l.base) / l.period);
  l.k_hi = std::floor((p.hi - l.base) / l.period);
  return l;
}

// True iff v is (within rounding of a non-integral step) a lattice point inside the bounds.
bool OnLattice(const Lattice& l, double v) {
  if (l.empty()) return false;
  const double k = std::round((v - l.base) / l.period);
  if (k < l.k_lo || k > l.k_hi) return false;
  const double tolerance = 1e-9 * std::max(1.0, std::abs(v));
  return std::abs(l.at(k) - v) <= tolerance;
}

std::string ChoiceList(const Parameter& p) {
  std::string out;
  for (const auto& [code, label] : p.choices) {
    if (!out.empty()) out += ", ";
    out += label + " (" + std::to_string(code) + ")";
  }
  return out;
}

std::string Quoted(const std::string& s) { return "'" + s + "'"; }

// "unknown parameter 'x' of opencv-bm (known: a, b, c)"; without an owner, no "of ...".
std::string UnknownParameterMessage(const std::string& name, const std::string& owner,
                                    const std::vector<Parameter>& parameters) {
  std::string known;
  for (const Parameter& p : parameters) known += (known.empty() ? "" : ", ") + p.name;
  return "unknown parameter '" + name + "'" + (owner.empty() ? "" : " of " + owner) +
         " (known: " + (known.empty() ? "none" : known) + ")";
}

}  // namespace

// ---- Parameter -----------------------------------------------------------------------------

std::string Parameter::DescribeDomain() const {
  const std::string range = FormatParameterNumber(lo) + ".." + FormatParameterNumber(hi);
  switch (kind) {
    case ParameterKind::kReal:
      return "must be a number, " + range;
    case ParameterKind::kInteger:
      return "must be an integer, " + range;
    case ParameterKind::kOdd:
      return "must be odd, " + range;
    case ParameterKind::kMultipleOf:
      return "must be a multiple of " + FormatParameterNumber(step) + ", " + range;
    case ParameterKind::kChoice:
      return "must be one of " + ChoiceList(*this);
  }
  return "unknown parameter kind";
}

bool Parameter::Accepts(double value) const {
  if (!std::isfinite(value)) return false;
  switch (kind) {
    case ParameterKind::kReal:
      return value >= lo && value <= hi;
    case ParameterKind::kInteger:
    case ParameterKind::kOdd:
    case ParameterKind::kMultipleOf:
      return OnLattice(LatticeOf(*this), value);
    case ParameterKind::kChoice:
      return std::any_of(choices.begin(), choices.end(),
                         [&](const auto& c) { return c.first == value; });
  }
  return false;
}

// NaN has no nearest legal value; it snaps to the default so that a controller's broken
// proposal still evaluates a legal point.
double Parameter::Snap(double value) const {
  if (std::isnan(value)) return default_value;
  switch (kind) {
    case ParameterKind::kReal:
      return std::clamp(value, lo, hi);
    case ParameterKind::kInteger:
    case ParameterKind::kOdd:
    case ParameterKind::kMultipleOf: {
      const Lattice l = LatticeOf(*this);
      if (l.empty()) return lo;  // A broken spec; ParameterSpec refuses these.
      if (value <= l.at(l.k_lo)) return l.at(l.k_lo);
      if (value >= l.at(l.k_hi)) return l.at(l.k_hi);
      const double t = (value - l.base) / l.period;
      const double k_floor = std::floor(t);
      const double k = (t - k_floor <= 0.5) ? k_floor : k_floor + 1.0;  // Ties go down.
      return l.at(std::clamp(k, l.k_lo, l.k_hi));
    }
    case ParameterKind::kChoice: {
      if (choices.empty()) return default_value;
      double best = choices.front().first;
      for (const auto& [code, label] : choices) {
        const double d = std::abs(code - value), d_best = std::abs(best - value);
        if (d < d_best || (d == d_best && code < best)) best = code;
      }
      return best;
    }
  }
  return default_value;
}

double Parameter::Parse(const std::string& text) const {
  const std::string t = Trim(text);
  if (kind == ParameterKind::kChoice) {
    for (const auto& [code, label] : choices) {
      if (t == label) return code;
    }
    for (const auto& [code, label] : choices) {
      if (EqualsIgnoreCase(t, label)) return code;
    }
    const std::optional<double> v = ParseParameterNumber(t);
    if (v && Accepts(*v)) return *v;
    throw InvalidArgument(name + " = " + Quoted(t) + ": " + DescribeDomain());
  }
  if (t.empty()) throw InvalidArgument(name + " = '': empty value; " + DescribeDomain());
  const std::optional<double> v = ParseParameterNumber(t);
  if (!v) throw InvalidArgument(name + " = " + Quoted(t) + ": not a number; " + DescribeDomain());
  if (!std::isfinite(*v)) {
    throw InvalidArgument(name + " = " + Quoted(t) + ": not a finite number; " + DescribeDomain());
  }
  if (!Accepts(*v)) {
    throw InvalidArgument(name + " = " + FormatParameterNumber(*v) + ": " + DescribeDomain());
  }
  return *v;
}

std::string Parameter::Format(double value) const {
  if (kind == ParameterKind::kChoice) {
    for (const auto& [code, label] : choices) {
      if (code == value) return label;
    }
  }
  return FormatParameterNumber(value);
}

long Parameter::LatticeSize() const {
  switch (kind) {
    case ParameterKind::kReal:
      return 0;
    case ParameterKind::kChoice:
      return static_cast<long>(choices.size());
    default: {
      const Lattice l = LatticeOf(*this);
      return l.empty() ? 0 : static_cast<long>(l.k_hi - l.k_lo) + 1;
    }
  }
}

double Parameter::LatticeStep() const {
  switch (kind) {
    case ParameterKind::kReal:
      return 0.0;
    case ParameterKind::kOdd:
      return 2.0;
    case ParameterKind::kMultipleOf:
      return step;
    case ParameterKind::kInteger:
    case ParameterKind::kChoice:
      return 1.0;
  }
  return 1.0;
}

// ---- ParameterSpec -------------------------------------------------------------------------

ParameterSpec::ParameterSpec(std::vector<Parameter> parameters, std::vector<ParameterRule> rules)
    : ParameterSpec(std::string(), std::move(parameters), std::move(rules)) {}

// A malformed spec is a bug in the plugin that declares it; it fails at construction, loudly,
// rather than misbehaving in a controller later.
ParameterSpec::ParameterSpec(std::string owner, std::vector<Parameter> parameters,
                             std::vector<ParameterRule> rules)
    : owner_(std::move(owner)), parameters_(std::move(parameters)), rules_(std::move(rules)) {
  const std::string of = owner_.empty() ? "" : " of " + owner_;
  std::set<std::string> names;
  for (Parameter& p : parameters_) {
    const std::string who = "parameter '" + p.name + "'" + of;
    if (p.name.empty()) throw Error("a parameter" + of + " has an empty name");
    if (!names.insert(p.name).second) throw Error("duplicate " + who);
    if (p.kind == ParameterKind::kChoice) {
      if (p.choices.empty()) throw Error(who + " is a choice without choices");
      std::set<int> codes;
      std::set<std::string> labels;
      for (const auto& [code, label] : p.choices) {
        if (label.empty() || !codes.insert(code).second || !labels.insert(label).second) {
          throw Error(who + ": choice codes and labels must be unique and labels non-empty");
        }
      }
      // The box a controller sees for a choice spans its codes.
      p.lo = *codes.begin();
      p.hi = *codes.rbegin();
      p.step = 1.0;
    } else {
      if (!std::isfinite(p.lo) || !std::isfinite(p.hi) || p.lo > p.hi) {
        throw Error(who + ": bounds " + FormatParameterNumber(p.lo) + ".." + FormatParameterNumber(p.hi) +
                    " are not an interval");
      }
      if (p.kind == ParameterKind::kMultipleOf && (!(p.step > 0.0) || !std::isfinite(p.step))) {
        throw Error(who + ": step " + FormatParameterNumber(p.step) + " must be > 0");
      }
      if (p.IsIntegral() && p.LatticeSize() == 0) {
        throw Error(who + ": no legal value (" + p.DescribeDomain() + ")");
      }
    }
    if (!p.Accepts(p.default_value)) {
      throw Error(who + ": default " + p.Format(p.default_value) + " " + p.DescribeDomain());
    }
  }
  for (const ParameterRule& r : rules_) {
    if (!r.check) throw Error("rule '" + r.description + "'" + of + " has no check");
  }
}

const Parameter* ParameterSpec::Find(const std::string& name) const {
  for (const Parameter& p : parameters_) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

const Parameter& ParameterSpec::Get(const std::string& name) const {
  if (const Parameter* p = Find(name)) return *p;
  throw NotFound(UnknownParameterMessage(name, owner_, parameters_));
}

ParameterSet ParameterSpec::Defaults() const {
  ParameterSet out;
  for (const Parameter& p : parameters_) out[p.name] = p.default_value;
  return out;
}

ParameterSet ParameterSpec::Complete(const ParameterSet& values) const {
  if (values.size() == parameters_.size() &&
      std::all_of(values.begin(), values.end(),
                  [this](const auto& nv) { return Find(nv.first) != nullptr; })) {
    return values;  // Already complete (names in a map are unique).
  }
  ParameterSet out = Defaults();
  for (const auto& [name, value] : values) {
    Get(name);  // Throws NotFound for a stranger.
    out[name] = value;
  }
  return out;
}

// Missing values take their defaults, so rules always see every parameter. All domain errors
// are reported together; rules run only when every value is in its domain (a rule may assume
// that, e.g. compute with an integral blockSize).
bool ParameterSpec::Validate(const ParameterSet& values, cv::Size image_size,
                             std::string* error) const {
  std::vector<std::string> problems;
  std::size_t known = 0;
  for (const auto& [name, value] : values) {
    if (Find(name) != nullptr) {
      ++known;
    } else {
      problems.push_back(UnknownParameterMessage(name, owner_, parameters_));
    }
  }
  // A complete set (every parameter named once, as Complete gives; the usual case in a loop) is
  // read as it is; a partial one is completed with the defaults first.
  ParameterSet completed;
  const bool is_complete = known == parameters_.size() && problems.empty();
  if (!is_complete) {
    completed = Defaults();
    for (const auto& [name, value] : values) {
      if (Find(name) != nullptr) completed[name] = value;
    }
  }
  const ParameterSet& complete = is_complete ? values : completed;
  for (const Parameter& p : parameters_) {
    const double v = complete.at(p.name);
    if (!p.Accepts(v)) problems.push_back(p.name + " = " + p.Format(v) + ": " + p.DescribeDomain());
  }
  if (problems.empty()) {
    for (const ParameterRule& r : rules_) {
      std::string why;
      if (!r.check(complete, image_size, &why)) {
        problems.push_back(why.empty() ? "rule violated: " + r.description : why);
      }
    }
  }
  if (problems.empty()) return true;
  if (error != nullptr) {
    error->clear();
    for (const std::string& s : problems) *error += (error->empty() ? "" : "; ") + s;
  }
  return false;
}

void ParameterSpec::CheckValid(const ParameterSet& values, cv::Size image_size) const {
  std::string error;
  if (!Validate(values, image_size, &error)) throw InvalidArgument(error);
}

// ---- text forms ----------------------------------------------------------------------------

std::pair<std::string, double> ParseAssignment(const ParameterSpec& spec, const std::string& text) {
  const std::size_t eq = text.find('=');
  const std::string name = Trim(text.substr(0, eq));
  const std::string value = eq == std::string::npos ? std::string() : Trim(text.substr(eq + 1));
  if (eq == std::string::npos || name.empty() || value.empty()) {
    std::string example = "blockSize=21";
    if (!spec.parameters().empty()) {
      const Parameter& p = spec.parameters().front();
      example = p.name + "=" + p.Format(p.default_value);
    }
    throw InvalidArgument("parameter assignment '" + text +
                          "': expected the form NAME=VALUE, e.g. " + example);
  }
  const Parameter& p = spec.Get(name);
  return {p.name, p.Parse(value)};
}

std::string FormatParameters(const ParameterSpec& spec, const ParameterSet& values) {
  std::string out;
  auto append = [&](const std::string& name, const std::string& value) {
    out += (out.empty() ? "" : " ") + name + "=" + value;
  };
  for (const Parameter& p : spec.parameters()) {
    const auto it = values.find(p.name);
    if (it != values.end()) append(p.name, p.Format(it->second));
  }
  for (const auto& [name, value] : values) {
    if (spec.Find(name) == nullptr) append(name, FormatParameterNumber(value));
  }
  return out;
}

}  // namespace stereoloop
