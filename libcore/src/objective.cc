#include "stereoloop/objective.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "stereoloop/error.h"
#include "stereoloop/registry.h"
#include "stereoloop/text.h"

namespace stereoloop {

namespace {

// A finite number, all of `text`; nullopt otherwise.
std::optional<double> ParseFiniteNumber(const std::string& text) {
  if (text.empty()) return std::nullopt;
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

void RequireMetric(const std::string& name, const std::string& context) {
  if (name.empty()) throw InvalidArgument(context + ": a metric name is missing");
  if (!MetricRegistry::Instance().Has(name)) {
    try {
      MetricRegistry::Instance().Find(name);
    } catch (const NotFound& e) {
      throw NotFound(context + ": " + e.what());
    }
  }
}

std::string FormatCoefficient(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

}  // namespace

Constraint Constraint::Parse(const std::string& text) {
  const std::string context = "--constraint '" + text + "'";
  Constraint c;
  std::size_t at = text.find(">=");
  if (at != std::string::npos) {
    c.op = Op::kGreaterEqual;
  } else if ((at = text.find("<=")) != std::string::npos) {
    c.op = Op::kLessEqual;
  } else {
    throw InvalidArgument(context + ": expected METRIC>=VALUE or METRIC<=VALUE, e.g. "
                          "voxel-count>=20000");
  }
  c.metric = Trim(text.substr(0, at));
  std::string bound = Trim(text.substr(at + 2));
  const std::size_t start = bound.find("start");
  if (start != std::string::npos) {
    // [SCALE*]start[(+|-)OFFSET]
    c.relative_to_start = true;
    const std::string before = Trim(bound.substr(0, start));
    const std::string after = Trim(bound.substr(start + 5));
    bool ok = true;
    if (!before.empty()) {
      const auto scale = before.back() == '*' ? ParseFiniteNumber(Trim(before.substr(0, before.size() - 1)))
                                              : std::nullopt;
      ok = scale.has_value() && *scale > 0.0;
      if (ok) c.start_scale = *scale;
    }
    if (ok && !after.empty()) {
      const auto offset = (after[0] == '+' || after[0] == '-') ? ParseFiniteNumber(Trim(after.substr(1)))
                                                              : std::nullopt;
      ok = offset.has_value();
      if (ok) c.start_offset = after[0] == '-' ? -*offset : *offset;
    }
    if (!ok) {
      throw InvalidArgument(context + ": '" + bound + "' is not a bound relative to the start "
                            "(expected start, start+N, start-N, K*start or K*start+N with K > 0)");
    }
  } else {
    const auto value = ParseFiniteNumber(bound);
    if (!value) {
      throw InvalidArgument(context + ": '" + bound + "' is not a number (expected "
                            "METRIC>=VALUE, METRIC<=VALUE or a bound relative to the start, "
                            "e.g. METRIC<=start+0.5)");
    }
    c.bound = *value;
  }
  RequireMetric(c.metric, context);
  return c;
}

Constraint Constraint::ResolveAtStart(double start_value) const {
  Constraint c = *this;
  c.relative_to_start = false;
  c.bound = start_scale * start_value + start_offset;
  return c;
}

std::optional<Constraint> DefaultVoxelConstraint(const MetricValue& start_voxels) {
  if (!start_voxels.defined() || !std::isfinite(start_voxels.value) || start_voxels.value <= 0.0) {
    return std::nullopt;
  }
  return Constraint{"voxel-count", Constraint::Op::kGreaterEqual,
                    kDefaultVoxelFraction * start_voxels.value};
}

std::string Constraint::ToString() const {
  const std::string head = metric + (op == Op::kGreaterEqual ? ">=" : "<=");
  if (!relative_to_start) return head + FormatCoefficient(bound);
  std::string out = head + (start_scale != 1.0 ? FormatCoefficient(start_scale) + "*" : "") + "start";
  if (start_offset > 0.0) out += "+" + FormatCoefficient(start_offset);
  if (start_offset < 0.0) out += "-" + FormatCoefficient(-start_offset);
  return out;
}

bool Objective::HasRelativeConstraints() const {
  for (const auto& c : constraints_) {
    if (c.relative_to_start) return true;
  }
  return false;
}

void Objective::ResolveRelativeConstraints(const std::map<std::string, MetricValue>& start,
                                           std::vector<std::string>* notes) {
  std::vector<Constraint> kept;
  for (const auto& c : constraints_) {
    if (!c.relative_to_start) {
      kept.push_back(c);
      continue;
    }
    const auto it = start.find(c.metric);
    if (it == start.end() || !it->second.defined() || !std::isfinite(it->second.value)) {
      if (notes) {
        notes->push_back("constraint " + c.ToString() + " dropped: " + c.metric +
                         " is undefined at the start point" +
                         (it != start.end() && !it->second.defined()
                              ? " (" + it->second.undefined_reason + ")"
                              : std::string()));
      }
      continue;
    }
    kept.push_back(c.ResolveAtStart(it->second.value));
    if (notes) {
      notes->push_back(kept.back().ToString() + " (" + c.ToString() + ", " + c.metric + " = " +
                       FormatCoefficient(it->second.value) + " at the start point before tuning)");
    }
  }
  constraints_ = std::move(kept);
}

Objective Objective::Parse(const std::string& expression,
                           const std::vector<std::string>& constraints) {
  const std::string context = "--objective '" + expression + "'";
  Objective objective;
  if (Trim(expression).empty()) {
    throw InvalidArgument(context + ": empty; give a metric name or a weighted sum such as "
                          "0.7*p8-entropy+0.3*gt-bad-2");
  }
  std::size_t start = 0;
  while (start <= expression.size()) {
    const std::size_t plus = std::min(expression.find('+', start), expression.size());
    const std::string term = Trim(expression.substr(start, plus - start));
    start = plus + 1;
    if (term.empty()) {
      throw InvalidArgument(context + ": an empty term (two '+' in a row, or a '+' at an end)");
    }
    ObjectiveTerm t;
    const auto star = term.find('*');
    if (star == std::string::npos) {
      t.metric = term;
    } else {
      const std::string weight = Trim(term.substr(0, star));
      const auto w = ParseFiniteNumber(weight);
      if (!w || *w <= 0.0) {
        throw InvalidArgument(context + ": weight '" + weight + "' must be a positive number "
                              "(a term is WEIGHT*METRIC; a maximised metric needs no minus sign, "
                              "its direction is built in)");
      }
      t.weight = *w;
      t.metric = Trim(term.substr(star + 1));
      if (t.metric.find('*') != std::string::npos) {
        throw InvalidArgument(context + ": a term has more than one '*'");
      }
    }
    RequireMetric(t.metric, context);
    for (const auto& other : objective.terms_) {
      if (other.metric == t.metric) {
        throw InvalidArgument(context + ": metric '" + t.metric + "' appears twice; add the "
                              "weights into one term");
      }
    }
    objective.terms_.push_back(t);
    if (plus == expression.size()) break;
  }
  for (const auto& text : constraints) objective.constraints_.push_back(Constraint::Parse(text));
  return objective;
}

void Objective::set_penalty_weight(double w) {
  if (!(w >= 0.0) || !std::isfinite(w)) {
    throw InvalidArgument("penalty weight " + FormatCoefficient(w) + ": must be a finite value >= 0");
  }
  penalty_weight_ = w;
}

std::vector<std::string> Objective::MetricNames() const {
  std::vector<std::string> names;
  auto add = [&](const std::string& n) {
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  };
  for (const auto& t : terms_) add(t.metric);
  for (const auto& c : constraints_) add(c.metric);
  return names;
}

std::string Objective::ToString() const {
  std::string s;
  for (const auto& t : terms_) {
    if (!s.empty()) s += "+";
    if (t.weight != 1.0) s += FormatCoefficient(t.weight) + "*";
    s += t.metric;
  }
  return s;
}

MetricScale ScaleOf(const std::string& metric, double roi_pixels) {
  const MetricInfo info = MetricRegistry::Instance().Create(metric)->Info();
  MetricScale s;
  s.direction = info.direction;
  if (info.unit == "%") {
    s.scale = 100.0;
  } else if (info.unit == "points" || info.unit == "pixels") {
    s.scale = std::max(1.0, roi_pixels);
  } else {
    s.scale = 1.0;  // bits, fractions, px
  }
  return s;
}

Objective::Cost Objective::Evaluate(const std::map<std::string, MetricValue>& values,
                                    double roi_pixels) const {
  Cost cost;
  auto lookup = [&](const std::string& name) -> const MetricValue& {
    const auto it = values.find(name);
    if (it == values.end()) throw Error("Objective::Evaluate: metric '" + name + "' missing");
    return it->second;
  };
  double sum = 0.0;
  for (const auto& t : terms_) {
    const MetricValue& v = lookup(t.metric);
    if (!v.defined() || !std::isfinite(v.value)) {
      cost.degenerate = true;
      cost.value = kDegenerateCost;
      cost.note = t.metric + " is " + (v.defined() ? FormatCoefficient(v.value) : v.undefined_reason);
      return cost;
    }
    const MetricScale s = ScaleOf(t.metric, roi_pixels);
    const double sign = s.direction == Direction::kMinimize ? 1.0 : -1.0;
    sum += t.weight * sign * v.value / s.scale;
  }
  double penalty = 0.0;
  for (const auto& c : constraints_) {
    if (c.relative_to_start) {
      throw Error("constraint " + c.ToString() + " is relative to the start point and was not "
                  "resolved: measure the start first (Objective::ResolveRelativeConstraints)");
    }
    const MetricValue& v = lookup(c.metric);
    if (!v.defined() || !std::isfinite(v.value)) {
      cost.degenerate = true;
      cost.feasible = false;
      cost.value = kDegenerateCost;
      cost.note = "constraint " + c.ToString() + ": " + c.metric + " is " +
                  (v.defined() ? FormatCoefficient(v.value) : v.undefined_reason);
      return cost;
    }
    const double violation = c.op == Constraint::Op::kGreaterEqual ? c.bound - v.value
                                                                   : v.value - c.bound;
    if (violation > 0.0) {
      cost.feasible = false;
      if (!cost.note.empty()) cost.note += "; ";
      cost.note += "violates " + c.ToString() + " (" + c.metric + " = " + FormatCoefficient(v.value) +
                   ")";
      penalty += violation / ScaleOf(c.metric, roi_pixels).scale;
    }
  }
  cost.value = sum + penalty_weight_ * penalty;
  // Keep every regular cost below the degenerate one, so degenerate points always lose.
  cost.value = std::min(cost.value, kDegenerateCost * 0.5);
  return cost;
}

}  // namespace stereoloop
