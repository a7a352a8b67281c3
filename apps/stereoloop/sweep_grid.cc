#include "sweep_grid.h"

#include <cmath>
#include <set>

#include "cli_common.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/error.h"

namespace stereoloop::cli {

namespace {

struct ActuatorText {
  std::string name, lo, hi, step;  // step empty when not given.
};

// Splits NAME=LO:HI[:STEP]; false with a message when the form is wrong.
bool SplitActuator(const std::string& text, ActuatorText* out, std::string* error) {
  const auto fail = [&](const std::string& why) {
    if (error) {
      *error = "--actuator '" + text + "': " + why +
               " (expected NAME=LO:HI[:STEP], e.g. uniquenessRatio=0:30:5)";
    }
    return false;
  };
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) return fail("needs NAME=");
  out->name = text.substr(0, eq);
  std::vector<std::string> parts;
  std::string rest = text.substr(eq + 1);
  std::size_t start = 0;
  while (true) {
    const auto colon = rest.find(':', start);
    parts.push_back(rest.substr(start, colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  if (parts.size() < 2 || parts.size() > 3) return fail("needs LO:HI or LO:HI:STEP");
  for (const auto& p : parts) {
    if (p.empty()) return fail("empty LO, HI or STEP");
  }
  out->lo = parts[0];
  out->hi = parts[1];
  out->step = parts.size() == 3 ? parts[2] : "";
  return true;
}

}  // namespace

bool CheckActuatorSyntax(const std::string& text, std::string* error) {
  ActuatorText parts;
  return SplitActuator(text, &parts, error);
}

ActuatorRange ParseActuator(const ParameterSpec& spec, const std::string& text) {
  ActuatorText parts;
  std::string error;
  if (!SplitActuator(text, &parts, &error)) throw UsageError(error);
  const Parameter* p = spec.Find(parts.name);
  if (p == nullptr) {
    std::vector<std::string> known;
    for (const auto& q : spec.parameters()) known.push_back(q.name);
    throw NotFound("--actuator '" + text + "': unknown parameter '" + parts.name +
                   "' (known: " + Join(known) + ")");
  }
  const std::string where = "--actuator '" + text + "': ";
  ActuatorRange range;
  range.name = parts.name;
  try {
    range.lo = p->Parse(parts.lo);
    range.hi = p->Parse(parts.hi);
  } catch (const Error& e) {
    throw InvalidArgument(where + e.what());
  }
  for (double v : {range.lo, range.hi}) {
    if (v < p->lo || v > p->hi) {
      throw InvalidArgument(where + parts.name + " = " + p->Format(v) + " is outside the domain: " +
                            p->DescribeDomain());
    }
  }
  if (range.lo > range.hi) throw InvalidArgument(where + "LO must not exceed HI");
  if (parts.step.empty()) {
    range.step = p->LatticeStep();
    if (range.step <= 0.0) {
      throw InvalidArgument(where + parts.name + " is real-valued; give a STEP (NAME=LO:HI:STEP)");
    }
  } else {
    std::size_t used = 0;
    try {
      range.step = std::stod(parts.step, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != parts.step.size() || !std::isfinite(range.step)) {
      throw InvalidArgument(where + "STEP '" + parts.step + "' is not a number");
    }
    if (range.step <= 0.0) throw InvalidArgument(where + "STEP must be > 0");
  }
  const double span = range.hi - range.lo;
  if (span / range.step > static_cast<double>(kMaxGridPoints)) {
    throw InvalidArgument(where + "more than " + std::to_string(kMaxGridPoints) +
                          " values; use a coarser STEP");
  }
  // Index-based so rounding does not accumulate; a small tolerance keeps HI when it lies on the
  // step lattice.
  const long count = static_cast<long>(std::floor(span / range.step + 1e-9)) + 1;
  for (long i = 0; i < count; ++i) {
    const double v = p->Snap(range.lo + static_cast<double>(i) * range.step);
    if (range.values.empty() || v != range.values.back()) range.values.push_back(v);
  }
  return range;
}

SweepGrid::SweepGrid(std::vector<ActuatorRange> axes) : axes_(std::move(axes)) {
  std::set<std::string> seen;
  double size = 1.0;
  for (const auto& a : axes_) {
    if (!seen.insert(a.name).second) {
      throw InvalidArgument("--actuator " + a.name + " is given twice; name each parameter once");
    }
    size *= static_cast<double>(a.values.size());
  }
  if (axes_.empty()) throw UsageError("a sweep needs at least one --actuator NAME=LO:HI[:STEP]");
  if (size > static_cast<double>(kMaxGridPoints)) {
    throw InvalidArgument("the sweep grid has " + FormatNumber(size) + " points, more than " +
                          std::to_string(kMaxGridPoints) + "; use a coarser STEP or fewer actuators");
  }
  size_ = static_cast<long>(size);
}

std::vector<double> SweepGrid::Point(long index) const {
  std::vector<double> point(axes_.size());
  for (std::size_t k = axes_.size(); k-- > 0;) {
    const long n = static_cast<long>(axes_[k].values.size());
    point[k] = axes_[k].values[static_cast<std::size_t>(index % n)];
    index /= n;
  }
  return point;
}

}  // namespace stereoloop::cli
