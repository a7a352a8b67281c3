#include "stereoloop/actuator_space.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "stereoloop/error.h"

namespace stereoloop {

namespace {

// Box ends may miss the lattice by rounding (a box computed from normalised coordinates): legal
// values this close outside the box still belong to it.
constexpr double kBoxTolerance = 1e-9;

// NAME=F1:F2[:F3...] split at the first '=' and at every ':' after it.
struct ActuatorText {
  std::string name;
  bool has_box = false;             // There is an '='.
  std::vector<std::string> fields;  // The ':'-separated fields after it.
};

ActuatorText Split(const std::string& text) {
  ActuatorText out;
  const auto eq = text.find('=');
  out.name = text.substr(0, eq);
  if (eq == std::string::npos) return out;
  out.has_box = true;
  const std::string rest = text.substr(eq + 1);
  std::size_t start = 0;
  while (true) {
    const auto colon = rest.find(':', start);
    out.fields.push_back(rest.substr(start, colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  return out;
}

std::string InActuator(const std::string& text) { return "--actuator '" + text + "': "; }

std::string KnownNames(const ParameterSpec& spec) {
  std::string out;
  for (const Parameter& p : spec.parameters()) out += (out.empty() ? "" : ", ") + p.name;
  return out;
}

// The "%.12g" text the sweep has always printed grid sizes with.
std::string FormatCount(double n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", n);
  return buf;
}

[[noreturn]] void RefuseBox(const Actuator& a, const Parameter& p) {
  throw InvalidArgument("actuator " + a.name + "=" + p.Format(a.lo) + ":" + p.Format(a.hi) +
                        ": the box must be non-empty and inside the domain (" + p.DescribeDomain() +
                        ")");
}

Actuator ParseBox(const std::string& text, const ParameterSpec& spec) {
  const ActuatorText t = Split(text);
  if (t.name.empty()) {
    throw InvalidArgument(InActuator(text) + "expected NAME or NAME=LO:HI, e.g. uniquenessRatio=0:60");
  }
  const Parameter& p = spec.Get(t.name);
  Actuator a;
  a.name = t.name;
  a.lo = p.lo;
  a.hi = p.hi;
  if (t.has_box) {
    if (t.fields.size() != 2) {
      throw InvalidArgument(InActuator(text) + "the box must be LO:HI, e.g. " + a.name + "=" +
                            p.Format(p.lo) + ":" + p.Format(p.hi));
    }
    try {
      a.lo = p.Parse(t.fields[0]);
      a.hi = p.Parse(t.fields[1]);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(InActuator(text) + e.what());
    }
  }
  if (!(a.lo < a.hi)) {
    throw InvalidArgument(InActuator(text) + "the box " + p.Format(a.lo) + ":" + p.Format(a.hi) +
                          " is empty or a single value; give LO < HI (to fix a parameter, use " +
                          "--set " + a.name + "=VALUE)");
  }
  return a;
}

Actuator ParseGrid(const std::string& text, const ParameterSpec& spec) {
  std::string error;
  if (!ActuatorSpace::CheckSyntax(text, ActuatorForm::kGrid, &error)) throw InvalidArgument(error);
  const ActuatorText t = Split(text);
  const Parameter* p = spec.Find(t.name);
  if (p == nullptr) {
    throw NotFound(InActuator(text) + "unknown parameter '" + t.name + "' (known: " + KnownNames(spec) +
                   ")");
  }
  const std::string where = InActuator(text);
  Actuator a;
  a.name = t.name;
  try {
    a.lo = p->Parse(t.fields[0]);
    a.hi = p->Parse(t.fields[1]);
  } catch (const Error& e) {
    throw InvalidArgument(where + e.what());
  }
  for (double v : {a.lo, a.hi}) {
    if (v < p->lo || v > p->hi) {
      throw InvalidArgument(where + t.name + " = " + p->Format(v) +
                            " is outside the domain: " + p->DescribeDomain());
    }
  }
  if (a.lo > a.hi) throw InvalidArgument(where + "LO must not exceed HI");
  double step = 0.0;
  if (t.fields.size() < 3) {
    step = p->LatticeStep();
    if (step <= 0.0) {
      throw InvalidArgument(where + t.name + " is real-valued; give a STEP (NAME=LO:HI:STEP)");
    }
  } else {
    const std::string& s = t.fields[2];
    std::size_t used = 0;
    try {
      step = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || !std::isfinite(step)) {
      throw InvalidArgument(where + "STEP '" + s + "' is not a number");
    }
    if (step <= 0.0) throw InvalidArgument(where + "STEP must be > 0");
    a.step = step;
  }
  if ((a.hi - a.lo) / step > static_cast<double>(ActuatorSpace::kMaxGridPoints)) {
    throw InvalidArgument(where + "more than " + std::to_string(ActuatorSpace::kMaxGridPoints) +
                          " values; use a coarser STEP");
  }
  return a;
}

}  // namespace

Actuator Actuator::Parse(const std::string& text, const ParameterSpec& spec) {
  return ActuatorSpace::Parse(text, spec, ActuatorForm::kBox);
}

Actuator ActuatorSpace::Parse(const std::string& text, const ParameterSpec& spec,
                              ActuatorForm form) {
  return form == ActuatorForm::kBox ? ParseBox(text, spec) : ParseGrid(text, spec);
}

bool ActuatorSpace::CheckSyntax(const std::string& text, ActuatorForm form, std::string* error) {
  const ActuatorText t = Split(text);
  std::string why;
  if (form == ActuatorForm::kBox) {
    const bool ok =
        !t.name.empty() &&
        (!t.has_box || (t.fields.size() == 2 && !t.fields[0].empty() && !t.fields[1].empty()));
    if (ok) return true;
    if (error) *error = InActuator(text) + "expected NAME or NAME=LO:HI, e.g. uniquenessRatio=0:60";
    return false;
  }
  if (!t.has_box || t.name.empty()) {
    why = "needs NAME=";
  } else if (t.fields.size() < 2 || t.fields.size() > 3) {
    why = "needs LO:HI or LO:HI:STEP";
  } else if (std::any_of(t.fields.begin(), t.fields.end(),
                         [](const std::string& f) { return f.empty(); })) {
    why = "empty LO, HI or STEP";
  }
  if (why.empty()) return true;
  if (error) {
    *error = InActuator(text) + why + " (expected NAME=LO:HI[:STEP], e.g. uniquenessRatio=0:30:5)";
  }
  return false;
}

// ---- the space ---------------------------------------------------------------------------------

ActuatorSpace::ActuatorSpace(const ParameterSpec& spec, std::vector<Actuator> actuators)
    : actuators_(std::move(actuators)) {
  for (std::size_t i = 0; i < actuators_.size(); ++i) {
    const Actuator& a = actuators_[i];
    for (std::size_t j = 0; j < i; ++j) {
      if (actuators_[j].name == a.name) {
        throw InvalidArgument("actuator '" + a.name + "' is named twice");
      }
    }
    const Parameter& p = spec.Get(a.name);
    if (!(a.lo <= a.hi) || a.lo < p.lo || a.hi > p.hi) RefuseBox(a, p);
    if (!(a.step >= 0.0) || !std::isfinite(a.step)) {
      throw InvalidArgument("actuator " + a.name + ": step " + FormatCount(a.step) +
                            " must be > 0 (or 0 for every legal value)");
    }
    if (a.step > 0.0 && (a.hi - a.lo) / a.step > static_cast<double>(kMaxGridPoints)) {
      throw InvalidArgument("actuator " + a.name + ": more than " + std::to_string(kMaxGridPoints) +
                            " values; use a coarser step");
    }
    parameters_.push_back(p);
  }
  values_.resize(actuators_.size());
  sizes_.resize(actuators_.size(), 0);
  for (int i = 0; i < dimension(); ++i) {
    const Actuator& a = actuators_[static_cast<std::size_t>(i)];
    const Parameter& p = parameters_[static_cast<std::size_t>(i)];
    std::vector<double>& values = values_[static_cast<std::size_t>(i)];
    long& size = sizes_[static_cast<std::size_t>(i)];
    if (a.step > 0.0) {
      // Index-based so rounding does not accumulate; a small tolerance keeps HI when it lies on
      // the step lattice.
      const long count = static_cast<long>(std::floor((a.hi - a.lo) / a.step + 1e-9)) + 1;
      for (long k = 0; k < count; ++k) {
        const double v = p.Snap(a.lo + static_cast<double>(k) * a.step);
        if (values.empty() || v != values.back()) values.push_back(v);
      }
      size = static_cast<long>(values.size());
      continue;
    }
    if (p.kind == ParameterKind::kChoice) {
      for (const auto& [code, label] : p.choices) {
        const double v = code;
        if (v >= a.lo - kBoxTolerance && v <= a.hi + kBoxTolerance) values.push_back(v);
      }
      std::sort(values.begin(), values.end());
      size = static_cast<long>(values.size());
    } else if (p.IsIntegral()) {
      // The lattice points nearest to the box ends, one step inwards when outside; none when
      // the box lies between two lattice points (or beyond the last one).
      const double step = p.LatticeStep();
      double first = p.Snap(a.lo);
      if (first < a.lo - kBoxTolerance) first = p.Snap(first + step);
      double last = p.Snap(a.hi);
      if (last > a.hi + kBoxTolerance) last = p.Snap(last - step);
      if (first >= a.lo - kBoxTolerance && last <= a.hi + kBoxTolerance && first <= last) {
        size = std::llround((last - first) / step) + 1;
      }
      if (size > 0 && size <= kMaxGridPoints) values = AxisValues(i);
    } else if (a.lo == a.hi) {
      values.push_back(a.lo);
      size = 1;
    }
    if (size == 0 && Enumerable(i)) RefuseBox(a, p);  // No legal value in the box.
  }
}

double ActuatorSpace::Normalize(int i, double value) const {
  const Actuator& a = actuator(i);
  return a.hi > a.lo ? (value - a.lo) / (a.hi - a.lo) : 0.0;
}

double ActuatorSpace::Denormalize(int i, double x) const {
  const Actuator& a = actuator(i);
  return a.lo + std::clamp(x, 0.0, 1.0) * (a.hi - a.lo);
}

std::vector<double> ActuatorSpace::ToNormalized(const std::vector<double>& values) const {
  std::vector<double> x(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    x[i] = std::clamp(Normalize(static_cast<int>(i), values[i]), 0.0, 1.0);
  }
  return x;
}

double ActuatorSpace::SnapValue(int i, double value) const {
  const Actuator& a = actuator(i);
  const Parameter& p = parameter(i);
  if (a.step > 0.0 || p.kind == ParameterKind::kChoice) {
    // The nearest of the axis's values, ties towards the lower one. For a choice that is
    // Parameter::Snap's code whenever the box ends are codes, and never a code outside the box.
    const std::vector<double>& values = values_[static_cast<std::size_t>(i)];
    const double v = std::isnan(value) ? p.default_value : value;
    const auto it = std::lower_bound(values.begin(), values.end(), v);
    if (it == values.begin()) return values.front();
    if (it == values.end()) return values.back();
    return (*it - v < v - *(it - 1)) ? *it : *(it - 1);
  }
  double v = p.Snap(value);
  // The box ends need not be lattice points (e.g. blockSize=4:20): step inwards. The constructor
  // refuses boxes without a lattice point, so both loops end.
  const double step = p.LatticeStep();
  if (step > 0.0) {
    while (v < a.lo - kBoxTolerance) v = p.Snap(v + step);
    while (v > a.hi + kBoxTolerance) v = p.Snap(v - step);
  } else {
    v = std::clamp(v, a.lo, a.hi);  // A real parameter: Snap clamped into the domain only.
  }
  return v;
}

double ActuatorSpace::SnapCoordinate(int i, double x) const {
  return Normalize(i, SnapValue(i, Denormalize(i, x)));
}

std::vector<double> ActuatorSpace::Snap(const std::vector<double>& x) const {
  std::vector<double> out(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) out[i] = SnapCoordinate(static_cast<int>(i), x[i]);
  return out;
}

double ActuatorSpace::ValueAt(int i, double snapped) const {
  const Actuator& a = actuator(i);
  // Snapped coordinates are lattice points; snapping again removes the normalisation's rounding.
  const double v = a.lo + snapped * (a.hi - a.lo);
  return a.step > 0.0 ? SnapValue(i, v) : parameter(i).Snap(v);
}

std::vector<double> ActuatorSpace::Values(const std::vector<double>& snapped) const {
  std::vector<double> out(snapped.size());
  for (std::size_t i = 0; i < snapped.size(); ++i) {
    out[i] = ValueAt(static_cast<int>(i), snapped[i]);
  }
  return out;
}

double ActuatorSpace::LatticeStep(int i) const {
  const Actuator& a = actuator(i);
  if (!(a.hi > a.lo)) return 1.0;
  if (a.step > 0.0) {
    const std::vector<double>& values = values_[static_cast<std::size_t>(i)];
    if (values.size() < 2) return 1.0;
    double gap = std::numeric_limits<double>::infinity();
    for (std::size_t k = 1; k < values.size(); ++k) gap = std::min(gap, values[k] - values[k - 1]);
    return gap / (a.hi - a.lo);
  }
  return parameter(i).LatticeStep() / (a.hi - a.lo);
}

double ActuatorSpace::GridStep(int i) const {
  const Actuator& a = actuator(i);
  return a.step > 0.0 ? a.step : parameter(i).LatticeStep();
}

bool ActuatorSpace::Enumerable(int i) const {
  const Actuator& a = actuator(i);
  return a.step > 0.0 || parameter(i).IsIntegral() || a.lo == a.hi;
}

long ActuatorSpace::AxisSize(int i) const { return sizes_.at(static_cast<std::size_t>(i)); }

std::vector<double> ActuatorSpace::AxisValues(int i) const {
  const std::vector<double>& cached = values_.at(static_cast<std::size_t>(i));
  const long size = AxisSize(i);
  if (!cached.empty() || size == 0) return cached;
  // An integral lattice too long to keep: its points one lattice step apart from the first.
  const Parameter& p = parameter(i);
  const double first = SnapValue(i, actuator(i).lo);
  std::vector<double> values;
  values.reserve(static_cast<std::size_t>(size));
  for (long k = 0; k < size; ++k) {
    values.push_back(p.Snap(first + static_cast<double>(k) * p.LatticeStep()));
  }
  return values;
}

std::vector<double> ActuatorSpace::AxisLattice(int i) const {
  std::vector<double> x = AxisValues(i);
  for (double& v : x) v = Normalize(i, v);
  return x;
}

long ActuatorSpace::GridSize() const {
  long size = 1;
  for (int i = 0; i < dimension(); ++i) {
    const long n = AxisSize(i);
    if (n == 0) return 0;
    if (size > std::numeric_limits<long>::max() / n) return std::numeric_limits<long>::max();
    size *= n;
  }
  return size;
}

long ActuatorSpace::CheckGridSize(long max_points) const {
  double size = 1.0;
  for (int i = 0; i < dimension(); ++i) {
    if (!Enumerable(i)) {
      const std::string& name = actuator(i).name;
      throw InvalidArgument(name + " is real-valued; give a STEP (NAME=LO:HI:STEP)");
    }
    size *= static_cast<double>(AxisSize(i));
  }
  if (size > static_cast<double>(max_points)) {
    throw InvalidArgument("the sweep grid has " + FormatCount(size) + " points, more than " +
                          std::to_string(max_points) + "; use a coarser STEP or fewer actuators");
  }
  return static_cast<long>(size);
}

std::vector<double> ActuatorSpace::Point(long index) const {
  std::vector<double> point(actuators_.size());
  for (std::size_t k = actuators_.size(); k-- > 0;) {
    const std::vector<double>& values = values_[k];
    if (values.empty()) {
      throw InvalidArgument("actuator " + actuators_[k].name + " cannot be enumerated");
    }
    const long n = static_cast<long>(values.size());
    point[k] = values[static_cast<std::size_t>(index % n)];
    index /= n;
  }
  return point;
}

long ActuatorSpace::IndexOf(const std::vector<double>& values) const {
  if (values.size() != actuators_.size()) return -1;
  long index = 0;
  for (std::size_t k = 0; k < values.size(); ++k) {
    const std::vector<double>& axis = values_[k];
    const auto it = std::lower_bound(axis.begin(), axis.end(), values[k]);
    if (it == axis.end() || *it != values[k]) return -1;
    index = index * static_cast<long>(axis.size()) + (it - axis.begin());
  }
  return index;
}

std::vector<std::vector<double>> ActuatorSpace::Thin(int max_points) const {
  const int n = dimension();
  const int per_axis =
      std::max(2, static_cast<int>(std::floor(std::pow(max_points, 1.0 / n) + 1e-9)));
  std::vector<std::vector<double>> axes(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    std::set<double> values;
    const double step = LatticeStep(i);
    const int lattice = step > 0.0 ? static_cast<int>(std::llround(1.0 / step)) + 1 : per_axis;
    const int m = std::min(per_axis, std::max(2, lattice));
    for (int k = 0; k < m; ++k) values.insert(SnapCoordinate(i, static_cast<double>(k) / (m - 1)));
    axes[static_cast<std::size_t>(i)].assign(values.begin(), values.end());
  }
  std::vector<std::vector<double>> points = {{}};
  for (int i = 0; i < n; ++i) {
    std::vector<std::vector<double>> next;
    for (const auto& p : points) {
      for (const double v : axes[static_cast<std::size_t>(i)]) {
        auto q = p;
        q.push_back(v);
        next.push_back(std::move(q));
      }
    }
    points = std::move(next);
  }
  return points;
}

}  // namespace stereoloop
