// The Plant: what a controller sees of the system it tunes.
//
// A controller works in the normalised box [0, 1]^n, one coordinate per actuator. The Plant maps a
// point onto the actuators' legal lattice (odd, multiple of 16, integer, choice), memoises
// evaluations by the snapped point (plateaus of integer parameters cost nothing twice), enforces
// the evaluation and wall-time budgets, and records a trace. What an evaluation measures is the
// subclass's business: MatcherPlant runs a matcher and its metrics on a stereo pair
// (matcher_plant.h, its lattice an ActuatorSpace); FunctionPlant evaluates an analytic cost
// (tests, controller studies).
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "stereoloop/error.h"
#include "stereoloop/metric.h"
#include "stereoloop/objective.h"
#include "stereoloop/parameter.h"

namespace stereoloop {

// One evaluation of the plant, as recorded in the trace.
struct Evaluation {
  int index = -1;          // Position in the trace (0-based).
  int frame = 0;           // Frame the evaluation ran on (sequences; 0 otherwise).
  std::vector<double> x;   // Normalised point after snapping, in [0, 1]^n.
  ParameterSet actuators;  // Snapped actuator values (in their own units).
  std::map<std::string, MetricValue> metrics;  // What the plant measured.
  Objective::Cost cost;
  std::string failure;   // PlantMeasurement::failure.
  double seconds = 0.0;  // Measurement wall time [s]; 0 for a memo hit.
  bool cached = false;   // Served from the memo (nothing measured).
};

// Thrown by Evaluate when the budget is spent and the point is not in the memo. Controllers
// normally check Exhausted() first; the exception ends one that does not.
class BudgetExhausted : public Error {
 public:
  using Error::Error;
};

// What measuring one snapped point gives: the metrics and the objective's cost of them.
struct PlantMeasurement {
  std::map<std::string, MetricValue> metrics;
  Objective::Cost cost;
  // Why the point has no measurement, e.g. "blockSize = 301: must be odd, 5..255" for parameters
  // that break a rule of the matcher (then the cost is degenerate and the metrics undefined);
  // empty when it was measured.
  std::string failure;
};

// Where a plant's measurements are kept besides its memo, e.g. a checkpoint journal that lets a
// killed run resume. Before measuring a new point the plant asks Find: a point found there is not
// measured but served from the store, and is otherwise treated exactly like a measurement (counted
// against the budget, traced with cached = 0 and the recorded seconds, memoised), so that a
// deterministic controller takes the same path as in the run that recorded it. Every point the
// plant does measure is handed to Record. EvaluateBatch calls both from several threads at once:
// implementations must be thread-safe.
class MeasurementStore {
 public:
  virtual ~MeasurementStore() = default;
  // The measurement recorded for `snapped` on `frame` and its measuring time [s]; false if none.
  virtual bool Find(int frame, const std::vector<double>& snapped, PlantMeasurement* measurement,
                    double* seconds) = 0;
  // A new measurement of `snapped` on `frame`, taking `seconds` [s].
  virtual void Record(int frame, const std::vector<double>& snapped,
                      const PlantMeasurement& measurement, double seconds) = 0;
};

// Budgets shared by every plant.
struct PlantBudget {
  int max_evaluations = 200;        // Measurements allowed (memo hits are free), >= 1.
  double time_limit_seconds = 0.0;  // Wall time from construction or ResetBudget(); 0 = none.
  int threads = 0;                  // TBB workers for EvaluateBatch; 0 = all cores.

  bool IsValid(std::string* error) const;
};

class Plant {
 public:
  explicit Plant(PlantBudget budget);
  virtual ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  // ---- the search space (subclasses) ----
  virtual int dimension() const = 0;
  virtual std::string ActuatorName(int i) const = 0;
  // The smallest normalised move that changes actuator i's snapped value (0 for a real one).
  virtual double LatticeStep(int i) const = 0;
  // Actuator i's legal values as normalised coordinates, increasing: exactly the values Snap can
  // give on that axis; empty for a real one. The default finds them by snapping points half a
  // lattice step apart along the axis (from DefaultPoint()), so a plant that only snaps gets
  // them; MatcherPlant lists its ActuatorSpace's lattice.
  virtual std::vector<double> LatticeValues(int i) const;
  // Snaps a normalised point onto the lattice (clamped into [0, 1]^n).
  virtual std::vector<double> Snap(const std::vector<double>& x) const = 0;
  // Actuator values at a snapped normalised point.
  virtual ParameterSet ActuatorValues(const std::vector<double>& snapped) const = 0;
  // The usual start (a matcher's defaults).
  virtual std::vector<double> DefaultPoint() const = 0;
  // True when axis i is a decision axis: points that differ from each other only on such axes
  // share the plant's cached work and cost a fraction of a measurement (MatcherPlant: the
  // matcher's decision parameters, Matcher::DecisionParameters). False by default.
  virtual bool IsDecisionAxis(int i) const;

  // ---- evaluation (this class) ----
  // Memo hits return the stored result (marked cached, seconds 0) without measuring. Throws
  // BudgetExhausted when the budget is spent and the point is new; InvalidArgument for a point of
  // the wrong dimension or with non-finite coordinates.
  Evaluation Evaluate(const std::vector<double>& x);
  // Evaluates many points in parallel on TBB; result, trace and memo are identical to evaluating
  // the points one after the other in order. Points beyond the budget are not evaluated: the
  // result is then shorter than `xs`.
  std::vector<Evaluation> EvaluateBatch(const std::vector<std::vector<double>>& xs);

  bool Exhausted() const;                           // No new measurement allowed.
  int evaluations() const { return evaluations_; }  // Measurements so far.
  int calls() const { return calls_; }              // Evaluations served, memo hits included.
  double elapsed_seconds() const;
  // Wall time spent measuring (Measure and the store's replays, a batch's parallel phase once)
  // since construction [s]: what a controller's own time is told apart from.
  double measuring_seconds() const { return measuring_seconds_; }
  const PlantBudget& budget() const { return budget_; }
  const std::vector<Evaluation>& trace() const { return trace_; }  // Empty unless keeps_trace().
  const Evaluation* best() const;  // Lowest cost so far; nullptr before the first evaluation.

  // Restarts the clock and the evaluation count (the trace stays).
  void ResetBudget(PlantBudget budget);
  // Sequences: the scene changed, so remembered costs are stale. Clears the memo and the best;
  // the trace goes on with `frame` recorded in later evaluations.
  void BeginFrame(int frame);
  int frame() const { return frame_; }

  // Serves and records measurements through `store` (see MeasurementStore; null = none, the
  // default). Not owned; must outlive the plant's evaluations.
  void set_measurement_store(MeasurementStore* store) { store_ = store; }

  // Stops the plant on request: once *stop is true, a point that would be measured throws
  // Cancelled instead (memo and store hits are still served), so every controller's Minimize and
  // Step end with Cancelled. Measurements already running finish and reach the store. Null (the
  // default): never. Not owned; must outlive the plant's evaluations.
  void set_stop_flag(const std::atomic<bool>* stop) { stop_ = stop; }

  // Keeps the trace and the memo (true, the default), or neither: then the plant's memory does
  // not grow with its evaluations (a sweep of a million distinct points whose measurements go to
  // a MeasurementStore), every point is measured even when it repeats one, and Evaluate /
  // EvaluateBatch results, calls(), evaluations() and best() are as before. Set it before the
  // first evaluation.
  void set_keep_trace(bool keep) { keep_trace_ = keep; }
  bool keeps_trace() const { return keep_trace_; }

 protected:
  using Measurement = PlantMeasurement;
  // Measures one snapped point. Must be safe to call from several threads at once (EvaluateBatch).
  virtual Measurement Measure(const std::vector<double>& snapped) const = 0;
  // Measures several snapped points together, where the plant can do better than one by one
  // (MatcherPlant: points that share a matcher's stored search, decided in one batch). Hands each
  // point's measurement to `measured` (its index in `snapped`, the measurement and its share of
  // the batch's time [s]) as soon as it is done, from any thread, possibly concurrently, so that
  // a store records finished work at once; before each part of the work it checks
  // StopRequested() and throws Cancelled. Returns true once every point was handed over; or
  // false, handing over nothing, to have them measured one by one in parallel (the default).
  // Each measurement must equal Measure's for that point (to rounding). Called from one thread
  // at a time; may run TBB loops inside.
  using MeasuredCallback =
      std::function<void(std::size_t index, Measurement measurement, double seconds)>;
  virtual bool MeasureBatch(const std::vector<std::vector<double>>& snapped,
                            const MeasuredCallback& measured) const;
  // True once the stop flag (set_stop_flag) is set.
  bool StopRequested() const { return stop_ != nullptr && stop_->load(); }

 private:
  std::string MemoKey(const std::vector<double>& snapped) const;
  void CheckPoint(const std::vector<double>& x) const;
  Evaluation Record(Evaluation e);
  // Measure(snapped), or the store's recorded measurement; `seconds` is the measuring time.
  Measurement MeasureOrReplay(const std::vector<double>& snapped, double* seconds) const;
  // Measure(snapped) (unless asked to stop: Cancelled), handed to the store.
  Measurement MeasureAndRecord(const std::vector<double>& snapped, double* seconds) const;

  PlantBudget budget_;
  std::map<std::string, int> memo_;  // Snapped point -> trace index.
  std::vector<Evaluation> trace_;
  bool keep_trace_ = true;
  int calls_ = 0;
  int evaluations_ = 0;
  int frame_ = 0;
  double measuring_seconds_ = 0.0;
  Evaluation best_;  // A copy, valid when has_best_, so that it needs no trace.
  bool has_best_ = false;
  std::chrono::steady_clock::time_point start_;
  MeasurementStore* store_ = nullptr;
  const std::atomic<bool>* stop_ = nullptr;
};

// An analytic plant: cost(values) over actuators with a box and a lattice step each (0 = real).
// Used by the controller conformance tests and for studying controllers without images.
class FunctionPlant : public Plant {
 public:
  struct Axis {
    std::string name;
    double lo = 0.0, hi = 1.0;
    double step = 0.0;   // Lattice step in the axis's own units; 0 = continuous.
    double start = 0.0;  // DefaultPoint() value.
  };
  using CostFunction = std::function<double(const std::vector<double>& values)>;

  FunctionPlant(std::vector<Axis> axes, CostFunction cost, PlantBudget budget);

  int dimension() const override { return static_cast<int>(axes_.size()); }
  std::string ActuatorName(int i) const override { return axes_.at(i).name; }
  double LatticeStep(int i) const override;
  std::vector<double> Snap(const std::vector<double>& x) const override;
  ParameterSet ActuatorValues(const std::vector<double>& snapped) const override;
  std::vector<double> DefaultPoint() const override;
  // Values (axis units) of a normalised point, without snapping.
  std::vector<double> ToValues(const std::vector<double>& x) const;
  std::vector<double> ToNormalized(const std::vector<double>& values) const;

 protected:
  Measurement Measure(const std::vector<double>& snapped) const override;

 private:
  std::vector<Axis> axes_;
  CostFunction cost_;
};

}  // namespace stereoloop
