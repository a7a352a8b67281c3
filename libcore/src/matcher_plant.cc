#include "stereoloop/matcher_plant.h"

#include <algorithm>
#include <cmath>

#include <tbb/enumerable_thread_specific.h>

#include "stereoloop/error.h"
#include "stereoloop/evaluation.h"
#include "stereoloop/observation.h"
#include "stereoloop/registry.h"

namespace stereoloop {

Actuator Actuator::Parse(const std::string& text, const ParameterSpec& spec) {
  const auto eq = text.find('=');
  Actuator a;
  a.name = text.substr(0, eq);
  if (a.name.empty()) {
    throw InvalidArgument("--actuator '" + text + "': expected NAME or NAME=LO:HI, e.g. "
                          "uniquenessRatio=0:60");
  }
  const Parameter& p = spec.Get(a.name);
  a.lo = p.lo;
  a.hi = p.hi;
  if (eq != std::string::npos) {
    const std::string box = text.substr(eq + 1);
    const auto colon = box.find(':');
    if (colon == std::string::npos || box.find(':', colon + 1) != std::string::npos) {
      throw InvalidArgument("--actuator '" + text + "': the box must be LO:HI, e.g. " + a.name +
                            "=" + p.Format(p.lo) + ":" + p.Format(p.hi));
    }
    try {
      a.lo = p.Parse(box.substr(0, colon));
      a.hi = p.Parse(box.substr(colon + 1));
    } catch (const InvalidArgument& e) {
      throw InvalidArgument("--actuator '" + text + "': " + e.what());
    }
  }
  if (!(a.lo < a.hi)) {
    throw InvalidArgument("--actuator '" + text + "': the box " + p.Format(a.lo) + ":" +
                          p.Format(a.hi) + " is empty or a single value; give LO < HI (to fix " +
                          "a parameter, use --set " + a.name + "=VALUE)");
  }
  return a;
}

struct MatcherPlant::Workers {
  explicit Workers(const Matcher& prototype)
      : clones([&prototype] { return prototype.Clone(); }) {}
  tbb::enumerable_thread_specific<std::unique_ptr<Matcher>> clones;
};

MatcherPlant::MatcherPlant(const StereoPair& pair, std::unique_ptr<Matcher> matcher,
                           ParameterSet fixed, std::vector<Actuator> actuators,
                           Objective objective, Options options)
    : Plant(options.budget),
      pair_(&pair),
      prototype_(std::move(matcher)),
      actuators_(std::move(actuators)),
      objective_(std::move(objective)),
      options_(std::move(options)) {
  if (!prototype_) throw InvalidArgument("MatcherPlant needs a matcher");
  if (actuators_.empty()) throw InvalidArgument("the plant needs at least one actuator");
  const ParameterSpec& spec = prototype_->Spec();
  fixed_ = spec.Complete(fixed);
  for (std::size_t i = 0; i < actuators_.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (actuators_[j].name == actuators_[i].name) {
        throw InvalidArgument("actuator '" + actuators_[i].name + "' is named twice");
      }
    }
    const Parameter& p = spec.Get(actuators_[i].name);
    if (!(actuators_[i].lo < actuators_[i].hi) || actuators_[i].lo < p.lo ||
        actuators_[i].hi > p.hi) {
      throw InvalidArgument("actuator " + actuators_[i].name + "=" + p.Format(actuators_[i].lo) +
                            ":" + p.Format(actuators_[i].hi) + ": the box must be non-empty and "
                            "inside the domain (" + p.DescribeDomain() + ")");
    }
    parameters_.push_back(&p);
  }
  // Fixed values must lie in their domains. Rules between parameters are checked per point: a
  // point that breaks one gets the degenerate cost, since a controller may legally probe it.
  for (const auto& [name, value] : fixed_) {
    const Parameter& p = spec.Get(name);
    if (!p.Accepts(value)) {
      throw InvalidArgument("fixed parameter " + name + " = " + p.Format(value) + ": " +
                            p.DescribeDomain());
    }
  }
  metric_names_ = objective_.MetricNames();
  for (const auto& m : options_.extra_metrics) {
    if (std::find(metric_names_.begin(), metric_names_.end(), m) == metric_names_.end()) {
      metric_names_.push_back(m);
    }
  }
  for (const auto& m : metric_names_) {
    const auto metric = MetricRegistry::Instance().Create(m);
    if (metric->Info().needs_ground_truth && !pair.ground_truth) {
      throw InvalidArgument("metric '" + m + "' needs ground truth, and scene '" + pair.name +
                            "' has none; choose a GT-free metric");
    }
  }
  workers_ = std::make_unique<Workers>(*prototype_);
}

MatcherPlant::~MatcherPlant() = default;

double MatcherPlant::LatticeStep(int i) const {
  const Actuator& a = actuators_.at(static_cast<std::size_t>(i));
  return parameters_[static_cast<std::size_t>(i)]->LatticeStep() / (a.hi - a.lo);
}

std::vector<double> MatcherPlant::Snap(const std::vector<double>& x) const {
  std::vector<double> out(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const Actuator& a = actuators_[i];
    const Parameter& p = *parameters_[i];
    double v = a.lo + std::clamp(x[i], 0.0, 1.0) * (a.hi - a.lo);
    v = p.Snap(v);
    // The box ends need not be lattice points (e.g. blockSize=4:20): step inwards.
    const double step = p.LatticeStep();
    if (step > 0.0) {
      while (v < a.lo - 1e-9) v = p.Snap(v + step);
      while (v > a.hi + 1e-9) v = p.Snap(v - step);
    }
    out[i] = (v - a.lo) / (a.hi - a.lo);
  }
  return out;
}

ParameterSet MatcherPlant::ActuatorValues(const std::vector<double>& snapped) const {
  ParameterSet values;
  for (std::size_t i = 0; i < snapped.size(); ++i) {
    const Actuator& a = actuators_[i];
    // Snapped values are lattice points; re-snap to remove rounding from the normalisation.
    values[a.name] = parameters_[i]->Snap(a.lo + snapped[i] * (a.hi - a.lo));
  }
  return values;
}

ParameterSet MatcherPlant::ToParameters(const std::vector<double>& x) const {
  ParameterSet all = fixed_;
  for (const auto& [name, value] : ActuatorValues(Snap(x))) all[name] = value;
  return all;
}

std::vector<double> MatcherPlant::ToNormalized(const ParameterSet& values) const {
  std::vector<double> x(actuators_.size());
  for (std::size_t i = 0; i < actuators_.size(); ++i) {
    const Actuator& a = actuators_[i];
    const auto it = values.find(a.name);
    const double v = it != values.end() ? it->second : parameters_[i]->default_value;
    x[i] = std::clamp((v - a.lo) / (a.hi - a.lo), 0.0, 1.0);
  }
  return x;
}

std::vector<double> MatcherPlant::DefaultPoint() const { return Snap(ToNormalized(fixed_)); }

void MatcherPlant::CheckStartPoint() const {
  try {
    prototype_->Spec().CheckValid(ToParameters(DefaultPoint()), pair_->size());
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(std::string("the start point of the search is not a legal parameter "
                                      "set: ") +
                          e.what());
  }
}

void MatcherPlant::SetFrame(const StereoPair& pair, int frame) {
  if (pair.size() != pair_->size()) {
    throw InvalidArgument("frame " + std::to_string(frame) + " of scene '" + pair.name +
                          "' has another size than the first frame");
  }
  pair_ = &pair;
  BeginFrame(frame);
}

Plant::Measurement MatcherPlant::Measure(const std::vector<double>& snapped) const {
  Measurement m;
  std::unique_ptr<Matcher>& matcher = workers_->clones.local();
  const ParameterSet params = ToParameters(snapped);
  Disparity disparity;
  try {
    disparity = matcher->Compute(*pair_, params);
  } catch (const InvalidArgument& e) {
    // A point that breaks a cross-parameter rule (e.g. SGBM P2 <= P1) is a legal place for a
    // controller to probe: it gets the degenerate cost and the reason.
    m.cost.degenerate = true;
    m.cost.feasible = false;
    m.cost.value = Objective::kDegenerateCost;
    m.cost.note = std::string("invalid parameters: ") + e.what();
    for (const auto& name : metric_names_) {
      m.metrics[name] = MetricValue::Undefined("invalid parameters");
    }
    return m;
  }
  // The source lets metrics re-run this matcher (the mirrored pair of lr-consistency).
  const Observation observation(*pair_, std::move(disparity), options_.horopter,
                                MatchSource{matcher.get(), params});
  for (auto& nv : EvaluateMetrics(observation, metric_names_)) {
    m.metrics[nv.name] = std::move(nv.value);
  }
  const double roi = static_cast<double>(pair_->size().area());
  m.cost = objective_.Evaluate(m.metrics, roi);
  return m;
}

}  // namespace stereoloop
