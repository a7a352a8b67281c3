#include "stereoloop/matcher_plant.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "stereoloop/error.h"
#include "stereoloop/evaluation.h"
#include "stereoloop/observation.h"
#include "stereoloop/registry.h"

namespace stereoloop {

struct MatcherPlant::Workers {
  explicit Workers(const Matcher& prototype)
      : clones([&prototype] { return prototype.Clone(); }),
        right_clones([&prototype] { return prototype.Clone(); }) {}
  tbb::enumerable_thread_specific<std::unique_ptr<Matcher>> clones;
  // A second clone per thread for the mirrored runs of the right view (MatchSource).
  tbb::enumerable_thread_specific<std::unique_ptr<Matcher>> right_clones;
};

MatcherPlant::MatcherPlant(const StereoPair& pair, std::unique_ptr<Matcher> matcher,
                           ParameterSet fixed, std::vector<Actuator> actuators, Objective objective,
                           Options options)
    : Plant(options.budget),
      pair_(&pair),
      prototype_(std::move(matcher)),
      objective_(std::move(objective)),
      options_(std::move(options)) {
  if (!prototype_) throw InvalidArgument("MatcherPlant needs a matcher");
  if (actuators.empty()) throw InvalidArgument("the plant needs at least one actuator");
  const ParameterSpec& spec = prototype_->Spec();
  fixed_ = spec.Complete(fixed);
  space_ = ActuatorSpace(spec, std::move(actuators));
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
  // The confidence's cost features read the right view from the matcher's own costs.
  EnableCostRightViewFor(*prototype_, metric_names_);
  workers_ = std::make_unique<Workers>(*prototype_);
}

MatcherPlant::~MatcherPlant() = default;

std::vector<double> MatcherPlant::Snap(const std::vector<double>& x) const {
  return space_.Snap(x);
}

ParameterSet MatcherPlant::ActuatorValues(const std::vector<double>& snapped) const {
  ParameterSet values;
  for (std::size_t i = 0; i < snapped.size(); ++i) {
    const int axis = static_cast<int>(i);
    values[space_.actuator(axis).name] = space_.ValueAt(axis, snapped[i]);
  }
  return values;
}

ParameterSet MatcherPlant::ToParameters(const std::vector<double>& x) const {
  ParameterSet all = fixed_;
  for (const auto& [name, value] : ActuatorValues(Snap(x))) all[name] = value;
  return all;
}

std::vector<double> MatcherPlant::ToNormalized(const ParameterSet& values) const {
  std::vector<double> v(static_cast<std::size_t>(dimension()));
  for (int i = 0; i < dimension(); ++i) {
    const auto it = values.find(space_.actuator(i).name);
    v[static_cast<std::size_t>(i)] =
        it != values.end() ? it->second : space_.parameter(i).default_value;
  }
  return space_.ToNormalized(v);
}

std::vector<double> MatcherPlant::DefaultPoint() const { return Snap(ToNormalized(fixed_)); }

bool MatcherPlant::IsDecisionAxis(int i) const {
  const std::vector<std::string> decisions = prototype_->DecisionParameters();
  return std::find(decisions.begin(), decisions.end(), space_.actuator(i).name) != decisions.end();
}

void MatcherPlant::SetObjective(Objective objective) {
  for (const auto& name : objective.MetricNames()) {
    if (std::find(metric_names_.begin(), metric_names_.end(), name) == metric_names_.end()) {
      throw InvalidArgument("MatcherPlant::SetObjective: metric '" + name +
                            "' is not measured by this plant");
    }
  }
  objective_ = std::move(objective);
}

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
  if (pair.size() != pair_->size() && options_.roi.area() > 0) {
    // The ROI was given in the first frame's pixels.
    throw InvalidArgument("frame " + std::to_string(frame) + " of scene '" + pair.name +
                          "' has another size than the frame before it, and a ROI is set in "
                          "that frame's pixels");
  }
  pair_ = &pair;
  BeginFrame(frame);
}

Plant::Measurement MatcherPlant::Failed(const std::string& note, const std::string& why) const {
  Measurement m;
  m.cost.degenerate = true;
  m.cost.feasible = false;
  m.cost.value = Objective::kDegenerateCost;
  m.cost.note = note + ": " + why;
  m.failure = why;
  for (const auto& name : metric_names_) m.metrics[name] = MetricValue::Undefined(note);
  return m;
}

Plant::Measurement MatcherPlant::Measure(const std::vector<double>& snapped) const {
  std::unique_ptr<Matcher>& matcher = workers_->clones.local();
  const ParameterSet params = ToParameters(snapped);
  // A point that breaks a rule of the spec (e.g. SGBM P2 <= P1) is a legal place for a controller
  // to probe: it gets the degenerate cost and the reason, whether or not the matcher checks.
  std::string why;
  if (!prototype_->Spec().Validate(params, pair_->size(), &why)) {
    return Failed("invalid parameters", why);
  }
  Disparity disparity;
  try {
    disparity = matcher->Compute(*pair_, params);
  } catch (const InvalidArgument& e) {
    return Failed("invalid parameters", e.what());
  } catch (const std::exception& e) {
    if (!options_.record_failures) throw;
    return Failed("failed", e.what());
  }
  return MeasureMap(std::move(disparity), params);
}

Plant::Measurement MatcherPlant::MeasureMap(Disparity disparity, const ParameterSet& params) const {
  std::unique_ptr<Matcher>& matcher = workers_->clones.local();
  if (options_.roi.area() > 0) disparity.roi = options_.roi;
  Measurement m;
  try {
    // The source lets metrics re-run this matcher (the mirrored pair of lr-consistency).
    const Observation observation(*pair_, std::move(disparity), options_.horopter,
                                  MatchSource{matcher.get(), params,
                                              workers_->right_clones.local().get()});
    for (auto& nv : EvaluateMetrics(observation, metric_names_)) {
      m.metrics[nv.name] = std::move(nv.value);
    }
  } catch (const std::exception& e) {
    if (!options_.record_failures) throw;
    return Failed("failed", e.what());
  }
  const double roi = static_cast<double>(pair_->size().area());
  m.cost = objective_.Evaluate(m.metrics, roi);
  return m;
}

bool MatcherPlant::MeasureBatch(const std::vector<std::vector<double>>& snapped,
                                const MeasuredCallback& measured) const {
  const std::vector<std::string> decisions = prototype_->DecisionParameters();
  if (decisions.empty()) return false;
  const std::size_t n = snapped.size();
  std::vector<ParameterSet> params(n);
  // Points by the parameters their search reads (all but the decisions). Points that break a
  // rule of the spec are measured alone, as Measure reports them.
  std::map<ParameterSet, std::vector<std::size_t>> groups;
  std::vector<std::vector<std::size_t>> jobs;
  for (std::size_t i = 0; i < n; ++i) {
    params[i] = ToParameters(snapped[i]);
    if (!prototype_->Spec().Validate(params[i], pair_->size(), nullptr)) {
      jobs.push_back({i});
      continue;
    }
    ParameterSet search = params[i];
    for (const auto& name : decisions) search.erase(name);
    groups[search].push_back(i);
  }
  bool shared = false;
  for (auto& [search, members] : groups) {
    shared = shared || members.size() >= 2;
    jobs.push_back(std::move(members));
  }
  if (!shared) return false;
  tbb::parallel_for(std::size_t{0}, jobs.size(), [&](std::size_t j) {
    // Work already started finishes (and is handed over); no other part starts.
    if (StopRequested()) {
      throw Cancelled("the plant was asked to stop before measuring another point");
    }
    const std::vector<std::size_t>& members = jobs[j];
    if (members.size() >= 2) {
      MeasureGroup(members, params, snapped, measured);
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    Measurement m = Measure(snapped[members[0]]);
    measured(members[0], std::move(m),
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  });
  return true;
}

void MatcherPlant::MeasureGroup(const std::vector<std::size_t>& members,
                                const std::vector<ParameterSet>& params,
                                const std::vector<std::vector<double>>& snapped,
                                const MeasuredCallback& measured) const {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Measurement> group(members.size());  // In the order of `members`.
  std::vector<ParameterSet> points;
  points.reserve(members.size());
  for (std::size_t i : members) points.push_back(params[i]);
  bool done = false;
  try {
    const std::unique_ptr<DecisionBatch> batch =
        workers_->clones.local()->DecideBatch(*pair_, points);
    if (!MeasureDecomposed(*batch, members, params, &group)) {
      // Each point's map from the batch (stage 3 alone), measured as Measure does. Isolated, so
      // that a thread waiting here does not take up another group with the same matcher clone.
      tbb::this_task_arena::isolate([&] {
        tbb::parallel_for(std::size_t{0}, members.size(), [&](std::size_t k) {
          group[k] = MeasureMap(batch->Map(static_cast<int>(k)), params[members[k]]);
        });
      });
    }
    done = true;
  } catch (const std::exception&) {
    // Whatever went wrong is for the one-by-one path to report (or record) point by point.
  }
  if (!done) {
    for (std::size_t k = 0; k < members.size(); ++k) group[k] = Measure(snapped[members[k]]);
  }
  const double each =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
      static_cast<double>(members.size());
  for (std::size_t k = 0; k < members.size(); ++k) measured(members[k], std::move(group[k]), each);
}

bool MatcherPlant::MeasureDecomposed(const DecisionBatch& batch, const std::vector<std::size_t>& members,
                                const std::vector<ParameterSet>& params,
                                std::vector<Measurement>* out) const {
  if (!batch.SharesValues()) return false;
  Disparity values = batch.MasksOnly() ? batch.Map(0) : batch.Values();
  if (options_.roi.area() > 0) values.roi = options_.roi;
  std::unique_ptr<Matcher>& matcher = workers_->clones.local();
  const Observation observation(*pair_, std::move(values), options_.horopter,
                                MatchSource{matcher.get(), params[members[0]],
                                            workers_->right_clones.local().get()});
  std::vector<MaskedSums> decomposed;
  std::vector<std::size_t> first_term;  // Per metric: its first term in `terms`.
  std::vector<cv::Mat> terms;
  for (const auto& name : metric_names_) {
    const auto metric = MetricRegistry::Instance().Create(name);
    if (!metric->Applicable(observation, nullptr)) return false;  // Measure says why.
    std::optional<MaskedSums> sums = metric->Decompose(observation);
    if (!sums) return false;
    first_term.push_back(terms.size());
    terms.insert(terms.end(), sums->terms.begin(), sums->terms.end());
    decomposed.push_back(std::move(*sums));
  }
  const cv::Rect region = observation.EvaluationRegion();
  const ValidSums sums = batch.SumValid(region, terms);
  const double roi = static_cast<double>(pair_->size().area());
  for (std::size_t k = 0; k < members.size(); ++k) {
    Measurement m;
    for (std::size_t j = 0; j < metric_names_.size(); ++j) {
      const auto begin = sums.sums[k].begin() + static_cast<std::ptrdiff_t>(first_term[j]);
      const std::vector<double> own(
          begin, begin + static_cast<std::ptrdiff_t>(decomposed[j].terms.size()));
      m.metrics[metric_names_[j]] = decomposed[j].finish(own, sums.count[k]);
    }
    m.cost = objective_.Evaluate(m.metrics, roi);
    (*out)[k] = std::move(m);
  }
  return true;
}

}  // namespace stereoloop
