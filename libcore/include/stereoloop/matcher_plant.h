// The plant of stereoloop proper: a matcher with some parameters as actuators, on a stereo pair,
// judged by an objective over metrics. Its lattice, snapping and normalisation are an
// ActuatorSpace's (actuator_space.h).
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "stereoloop/actuator_space.h"
#include "stereoloop/horopter.h"
#include "stereoloop/matcher.h"
#include "stereoloop/objective.h"
#include "stereoloop/parameter.h"
#include "stereoloop/plant.h"
#include "stereoloop/stereo_pair.h"

namespace stereoloop {

class MatcherPlant : public Plant {
 public:
  struct Options {
    PlantBudget budget;
    // Metrics recorded at every evaluation besides the objective's (e.g. GT metrics for
    // analysis), in this order after the objective's; names must be registered. With an
    // objective without terms (Objective(), cost 0 everywhere) the plant only records these.
    std::vector<std::string> extra_metrics;
    std::optional<Horopter> horopter;  // Segmentation band for the horopter metrics.
    // Fixed evaluation region the metrics count over [px], inside the image; empty = the whole
    // image (the matcher's own).
    cv::Rect roi;
    // A point whose matcher or metrics throw (an OpenCV error) gets the degenerate cost, undefined
    // metrics and the message as PlantMeasurement::failure, instead of ending the evaluation with
    // the exception: a sweep reports such points as rows. Points that break a rule of the
    // matcher's spec get that treatment always.
    bool record_failures = false;
  };

  // `fixed` holds the non-actuated parameter values (missing ones take the matcher's defaults);
  // fixed values of actuated parameters are ignored. Throws NotFound / InvalidArgument for an
  // unknown parameter or metric, an actuator named twice or outside its domain (ActuatorSpace),
  // or invalid fixed values. An actuator may be a single value (lo = hi) or have a step (a
  // sweep's grid axes). The pair must outlive the plant.
  MatcherPlant(const StereoPair& pair, std::unique_ptr<Matcher> matcher, ParameterSet fixed,
               std::vector<Actuator> actuators, Objective objective, Options options);
  ~MatcherPlant() override;

  int dimension() const override { return space_.dimension(); }
  std::string ActuatorName(int i) const override { return space_.actuator(i).name; }
  double LatticeStep(int i) const override { return space_.LatticeStep(i); }
  std::vector<double> LatticeValues(int i) const override { return space_.AxisLattice(i); }
  std::vector<double> Snap(const std::vector<double>& x) const override;
  ParameterSet ActuatorValues(const std::vector<double>& snapped) const override;
  std::vector<double> DefaultPoint() const override;
  bool IsDecisionAxis(int i) const override;

  const ActuatorSpace& space() const { return space_; }
  const std::vector<Actuator>& actuators() const { return space_.actuators(); }
  const Objective& objective() const { return objective_; }
  const Matcher& matcher() const { return *prototype_; }
  const StereoPair& pair() const { return *pair_; }
  const Options& options() const { return options_; }
  // Every matcher parameter at a normalised point: fixed values plus snapped actuators.
  ParameterSet ToParameters(const std::vector<double>& x) const;
  // Normalised point of the given parameter values (actuators only; others ignored).
  std::vector<double> ToNormalized(const ParameterSet& values) const;
  // Throws InvalidArgument ("the start point of the search is not a legal parameter set: ...")
  // when DefaultPoint() breaks a rule of the matcher's spec. Other points may break rules (they
  // get the degenerate cost), but a start that does usually means fixed parameters break it, and
  // then every point of the search is degenerate: loops check this before they run.
  void CheckStartPoint() const;
  // Names measured at each evaluation: the objective's, then the extra ones.
  const std::vector<std::string>& metric_names() const { return metric_names_; }

  // Sequences: replace the pair by the next frame (it must outlive the plant) and clear the memo
  // (Plant::BeginFrame). A frame of another size is accepted unless a ROI is set (InvalidArgument:
  // the ROI is in the earlier frame's pixels); parameters that break a rule with the new size
  // measure as failures.
  void SetFrame(const StereoPair& pair, int frame);
  // Replaces the objective (its metrics must be among metric_names(), e.g. the same objective
  // with its relative constraints resolved on another frame). Between evaluations only: costs
  // already measured (the memo) keep the old objective until the next SetFrame.
  void SetObjective(Objective objective);

 protected:
  Measurement Measure(const std::vector<double>& snapped) const override;
  // Points that share every parameter outside the matcher's decision parameters
  // (Matcher::DecisionParameters) are decided in one batch per group: when every metric is a
  // MaskedSums (Metric::Decompose), all their metrics come from one confidence (or other term)
  // computation and their masks, in one pass when they differ only in masks
  // (DecisionBatch::SumValid); otherwise each point's map is made from the batch and measured
  // as Measure does. False (measure one by one) when the matcher has no batch
  // decisions or no two points share a search.
  bool MeasureBatch(const std::vector<std::vector<double>>& snapped,
                    const MeasuredCallback& measured) const override;

 private:
  struct Workers;  // One matcher clone per TBB thread.

  // The measurement of one point from its map (Measure after the matcher ran).
  Measurement MeasureMap(Disparity disparity, const ParameterSet& params) const;
  // The points `members` of one batch group, handed to `measured` when all are done.
  void MeasureGroup(const std::vector<std::size_t>& members,
                    const std::vector<ParameterSet>& params,
                    const std::vector<std::vector<double>>& snapped,
                    const MeasuredCallback& measured) const;
  // All metrics of the batch's points from their masks, when the points share their values
  // (DecisionBatch::SharesValues) and every metric decomposes: from one pass when they differ
  // only in masks (SumValid), else from each point's map, into (*out)[k] for members[k]; false
  // otherwise (nothing written).
  bool MeasureDecomposed(const DecisionBatch& batch, const std::vector<std::size_t>& members,
                    const std::vector<ParameterSet>& params, std::vector<Measurement>* out) const;
  // The degenerate measurement of a point that has none, for `why`.
  Measurement Failed(const std::string& note, const std::string& why) const;

  const StereoPair* pair_;
  std::unique_ptr<Matcher> prototype_;
  ParameterSet fixed_;
  ActuatorSpace space_;
  Objective objective_;
  Options options_;
  std::vector<std::string> metric_names_;
  std::unique_ptr<Workers> workers_;
};

}  // namespace stereoloop
