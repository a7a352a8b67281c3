#include "stereoloop/plant.h"

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace stereoloop {

bool PlantBudget::IsValid(std::string* error) const {
  std::string why;
  if (max_evaluations < 1) {
    why = "max_evaluations = " + std::to_string(max_evaluations) + "; must be >= 1";
  } else if (!(time_limit_seconds >= 0.0) || !std::isfinite(time_limit_seconds)) {
    why = "time_limit_seconds = " + std::to_string(time_limit_seconds) +
          "; must be >= 0 (0 = no limit)";
  } else if (threads < 0) {
    why = "threads = " + std::to_string(threads) + "; must be >= 0 (0 = all cores)";
  }
  if (why.empty()) return true;
  if (error) *error = why;
  return false;
}

Plant::Plant(PlantBudget budget) { ResetBudget(budget); }
Plant::~Plant() = default;

void Plant::ResetBudget(PlantBudget budget) {
  std::string why;
  if (!budget.IsValid(&why)) throw InvalidArgument("budget: " + why);
  budget_ = budget;
  evaluations_ = 0;
  start_ = std::chrono::steady_clock::now();
}

void Plant::BeginFrame(int frame) {
  frame_ = frame;
  memo_.clear();
  has_best_ = false;
}

double Plant::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

bool Plant::Exhausted() const {
  if (evaluations_ >= budget_.max_evaluations) return true;
  return budget_.time_limit_seconds > 0.0 && elapsed_seconds() >= budget_.time_limit_seconds;
}

const Evaluation* Plant::best() const { return has_best_ ? &best_ : nullptr; }

std::vector<double> Plant::LatticeValues(int i) const {
  const double h = LatticeStep(i);
  std::vector<double> values;
  if (!(h > 0.0)) return values;
  // Sample at half steps and snap: every legal value has a sample within a quarter step, so
  // none is missed, whatever the lattice's offset from the box ends.
  std::vector<double> probe = DefaultPoint();
  const int samples = static_cast<int>(std::ceil(2.0 / h)) + 1;
  for (int k = 0; k <= samples; ++k) {
    probe[static_cast<std::size_t>(i)] = std::min(1.0, 0.5 * k * h);
    values.push_back(Snap(probe)[static_cast<std::size_t>(i)]);
  }
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end(),
                           [&](double a, double b) { return b - a <= 1e-6 * h; }),
               values.end());
  return values;
}

std::string Plant::MemoKey(const std::vector<double>& snapped) const {
  std::string key;
  char buf[32];
  for (double v : snapped) {
    std::snprintf(buf, sizeof buf, "%.12g;", v);
    key += buf;
  }
  return key;
}

void Plant::CheckPoint(const std::vector<double>& x) const {
  if (static_cast<int>(x.size()) != dimension()) {
    throw InvalidArgument("plant point has " + std::to_string(x.size()) +
                          " coordinates; the plant has " + std::to_string(dimension()) +
                          " actuators");
  }
  for (double v : x) {
    if (!std::isfinite(v)) throw InvalidArgument("plant point has a non-finite coordinate");
  }
}

Evaluation Plant::Record(Evaluation e) {
  e.index = calls_++;
  e.frame = frame_;
  if (!e.cached && (!has_best_ || e.cost.value < best_.cost.value)) {
    best_ = e;
    has_best_ = true;
  }
  if (!keep_trace_) return e;
  trace_.push_back(std::move(e));
  return trace_.back();
}

Plant::Measurement Plant::MeasureOrReplay(const std::vector<double>& snapped,
                                          double* seconds) const {
  Measurement m;
  if (store_ != nullptr && store_->Find(frame_, snapped, &m, seconds)) return m;
  return MeasureAndRecord(snapped, seconds);
}

Plant::Measurement Plant::MeasureAndRecord(const std::vector<double>& snapped,
                                           double* seconds) const {
  if (StopRequested()) {
    throw Cancelled("the plant was asked to stop before measuring another point");
  }
  const auto t0 = std::chrono::steady_clock::now();
  Measurement m = Measure(snapped);
  *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (store_ != nullptr) store_->Record(frame_, snapped, m, *seconds);
  return m;
}

bool Plant::IsDecisionAxis(int i) const {
  (void)i;
  return false;
}

bool Plant::MeasureBatch(const std::vector<std::vector<double>>& snapped,
                         const MeasuredCallback& measured) const {
  (void)snapped;
  (void)measured;
  return false;
}

Evaluation Plant::Evaluate(const std::vector<double>& x) {
  CheckPoint(x);
  std::vector<double> snapped = Snap(x);
  const std::string key = keep_trace_ ? MemoKey(snapped) : std::string();
  if (const auto it = memo_.find(key); keep_trace_ && it != memo_.end()) {
    Evaluation e = trace_[static_cast<std::size_t>(it->second)];
    e.cached = true;
    e.seconds = 0.0;
    return Record(std::move(e));
  }
  if (Exhausted()) {
    throw BudgetExhausted("plant budget spent: " + std::to_string(evaluations_) + " of " +
                          std::to_string(budget_.max_evaluations) + " evaluations");
  }
  Evaluation e;
  const auto t0 = std::chrono::steady_clock::now();
  Measurement m = MeasureOrReplay(snapped, &e.seconds);
  measuring_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  e.actuators = ActuatorValues(snapped);
  e.x = std::move(snapped);
  e.metrics = std::move(m.metrics);
  e.cost = std::move(m.cost);
  e.failure = std::move(m.failure);
  ++evaluations_;
  Evaluation recorded = Record(std::move(e));
  if (keep_trace_) memo_[key] = recorded.index;
  return recorded;
}

std::vector<Evaluation> Plant::EvaluateBatch(const std::vector<std::vector<double>>& xs) {
  // Plan serially what evaluating in order would do: which points are memo hits (also of an
  // earlier point of this batch) and which are measured, within the budget.
  struct Slot {
    std::vector<double> snapped;
    std::string key;
    int measure = -1;  // Index into `todo`, or -1 for a memo hit.
  };
  std::vector<Slot> slots;
  std::vector<int> todo;  // Slot indices to measure.
  std::map<std::string, int> batch_keys;
  int budget_left = budget_.max_evaluations - evaluations_;
  if (budget_.time_limit_seconds > 0.0 && elapsed_seconds() >= budget_.time_limit_seconds) {
    budget_left = 0;
  }
  for (const auto& x : xs) {
    CheckPoint(x);
    Slot s;
    s.snapped = Snap(x);
    if (keep_trace_) s.key = MemoKey(s.snapped);
    if (!keep_trace_ || (!memo_.count(s.key) && !batch_keys.count(s.key))) {
      if (budget_left <= 0) break;
      --budget_left;
      s.measure = static_cast<int>(todo.size());
      todo.push_back(static_cast<int>(slots.size()));
      if (keep_trace_) batch_keys[s.key] = static_cast<int>(slots.size());
    }
    slots.push_back(std::move(s));
  }

  std::vector<Measurement> measured(todo.size());
  std::vector<double> seconds(todo.size(), 0.0);
  auto run = [&] {
    // The store's recorded points first; the others are measured together when the plant can
    // (MeasureBatch), else one by one in parallel.
    std::vector<char> replayed(todo.size(), 0);
    if (store_ != nullptr) {
      tbb::parallel_for(std::size_t{0}, todo.size(), [&](std::size_t i) {
        replayed[i] = store_->Find(frame_, slots[static_cast<std::size_t>(todo[i])].snapped,
                                   &measured[i], &seconds[i]);
      });
    }
    std::vector<std::size_t> fresh;
    for (std::size_t i = 0; i < todo.size(); ++i) {
      if (!replayed[i]) fresh.push_back(i);
    }
    if (fresh.size() >= 2) {
      std::vector<std::vector<double>> points;
      points.reserve(fresh.size());
      for (std::size_t i : fresh) points.push_back(slots[static_cast<std::size_t>(todo[i])].snapped);
      // Each point reaches the store as soon as it is measured: a run killed mid-batch keeps it.
      // MeasureBatch checks the stop flag before each part of its work.
      const auto done = [&](std::size_t k, Measurement m, double s) {
        measured[fresh[k]] = std::move(m);
        seconds[fresh[k]] = s;
        if (store_ != nullptr) store_->Record(frame_, points[k], measured[fresh[k]], s);
      };
      if (MeasureBatch(points, done)) return;
    }
    tbb::parallel_for(std::size_t{0}, fresh.size(), [&](std::size_t k) {
      const std::size_t i = fresh[k];
      measured[i] = MeasureAndRecord(slots[static_cast<std::size_t>(todo[i])].snapped, &seconds[i]);
    });
  };
  const auto t0 = std::chrono::steady_clock::now();
  if (budget_.threads > 0) {
    tbb::task_arena arena(budget_.threads);
    arena.execute(run);
  } else {
    run();
  }
  measuring_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::vector<Evaluation> out;
  out.reserve(slots.size());
  for (auto& s : slots) {
    if (s.measure < 0) {
      const auto it = memo_.find(s.key);
      Evaluation e = trace_[static_cast<std::size_t>(it->second)];
      e.cached = true;
      e.seconds = 0.0;
      out.push_back(Record(std::move(e)));
      continue;
    }
    Evaluation e;
    e.seconds = seconds[static_cast<std::size_t>(s.measure)];
    e.actuators = ActuatorValues(s.snapped);
    e.x = s.snapped;
    e.metrics = std::move(measured[static_cast<std::size_t>(s.measure)].metrics);
    e.cost = std::move(measured[static_cast<std::size_t>(s.measure)].cost);
    e.failure = std::move(measured[static_cast<std::size_t>(s.measure)].failure);
    ++evaluations_;
    out.push_back(Record(std::move(e)));
    if (keep_trace_) memo_[s.key] = out.back().index;
  }
  return out;
}

// ---- FunctionPlant -----------------------------------------------------------------------------

FunctionPlant::FunctionPlant(std::vector<Axis> axes, CostFunction cost, PlantBudget budget)
    : Plant(budget), axes_(std::move(axes)), cost_(std::move(cost)) {
  if (axes_.empty()) throw InvalidArgument("FunctionPlant needs at least one axis");
  for (const Axis& a : axes_) {
    if (!(a.lo < a.hi) || !(a.step >= 0.0)) {
      throw InvalidArgument("FunctionPlant axis '" + a.name + "': need lo < hi and step >= 0");
    }
  }
  if (!cost_) throw InvalidArgument("FunctionPlant needs a cost function");
}

double FunctionPlant::LatticeStep(int i) const {
  const Axis& a = axes_.at(static_cast<std::size_t>(i));
  return a.step / (a.hi - a.lo);
}

std::vector<double> FunctionPlant::ToValues(const std::vector<double>& x) const {
  std::vector<double> v(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    v[i] = axes_[i].lo + std::clamp(x[i], 0.0, 1.0) * (axes_[i].hi - axes_[i].lo);
  }
  return v;
}

std::vector<double> FunctionPlant::ToNormalized(const std::vector<double>& values) const {
  std::vector<double> x(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    x[i] = (values[i] - axes_[i].lo) / (axes_[i].hi - axes_[i].lo);
  }
  return x;
}

std::vector<double> FunctionPlant::Snap(const std::vector<double>& x) const {
  std::vector<double> v = ToValues(x);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Axis& a = axes_[i];
    if (a.step > 0.0) {
      const double k_max = std::floor((a.hi - a.lo) / a.step + 1e-9);
      const double k = std::clamp(std::round((v[i] - a.lo) / a.step), 0.0, k_max);
      v[i] = a.lo + k * a.step;
    }
  }
  return ToNormalized(v);
}

ParameterSet FunctionPlant::ActuatorValues(const std::vector<double>& snapped) const {
  const std::vector<double> v = ToValues(snapped);
  ParameterSet out;
  for (std::size_t i = 0; i < v.size(); ++i) out[axes_[i].name] = v[i];
  return out;
}

std::vector<double> FunctionPlant::DefaultPoint() const {
  std::vector<double> start(axes_.size());
  for (std::size_t i = 0; i < axes_.size(); ++i) start[i] = axes_[i].start;
  return Snap(ToNormalized(start));
}

Plant::Measurement FunctionPlant::Measure(const std::vector<double>& snapped) const {
  Measurement m;
  const double c = cost_(ToValues(snapped));
  if (std::isfinite(c)) {
    m.cost.value = c;
  } else {
    m.cost.value = Objective::kDegenerateCost;
    m.cost.degenerate = true;
    m.cost.note = "cost function returned a non-finite value";
  }
  m.metrics["cost"] = MetricValue::Of(c);
  return m;
}

}  // namespace stereoloop
