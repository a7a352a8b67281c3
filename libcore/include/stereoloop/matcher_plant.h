// The plant of stereoloop proper: a matcher with some parameters as actuators, on a stereo pair,
// judged by an objective over metrics.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stereoloop/horopter.h"
#include "stereoloop/matcher.h"
#include "stereoloop/objective.h"
#include "stereoloop/parameter.h"
#include "stereoloop/plant.h"
#include "stereoloop/stereo_pair.h"

namespace stereoloop {

// A matcher parameter a controller moves, inside [lo, hi] (a sub-box of its domain).
struct Actuator {
  std::string name;
  double lo = 0.0;
  double hi = 0.0;

  // "uniquenessRatio" (the parameter's whole domain) or "uniquenessRatio=0:60"; checked against
  // `spec` (unknown parameter: NotFound; box outside the domain, empty, or a choice/real parameter
  // with a degenerate box: InvalidArgument).
  static Actuator Parse(const std::string& text, const ParameterSpec& spec);
};

class MatcherPlant : public Plant {
 public:
  struct Options {
    PlantBudget budget;
    // Metrics recorded at every evaluation besides the objective's (e.g. GT metrics for
    // analysis); names must be registered.
    std::vector<std::string> extra_metrics;
    std::optional<Horopter> horopter;  // Segmentation band for the horopter metrics.
  };

  // `fixed` holds the non-actuated parameter values (missing ones take the matcher's defaults);
  // fixed values of actuated parameters are ignored. Throws NotFound / InvalidArgument for an
  // unknown parameter or metric, an actuator named twice, or invalid fixed values. The pair must
  // outlive the plant.
  MatcherPlant(const StereoPair& pair, std::unique_ptr<Matcher> matcher, ParameterSet fixed,
               std::vector<Actuator> actuators, Objective objective, Options options);
  ~MatcherPlant() override;

  int dimension() const override { return static_cast<int>(actuators_.size()); }
  std::string ActuatorName(int i) const override { return actuators_.at(i).name; }
  double LatticeStep(int i) const override;
  std::vector<double> Snap(const std::vector<double>& x) const override;
  ParameterSet ActuatorValues(const std::vector<double>& snapped) const override;
  std::vector<double> DefaultPoint() const override;

  const std::vector<Actuator>& actuators() const { return actuators_; }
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

  // Sequences: replace the pair by the next frame (same size, must outlive the plant) and clear
  // the memo (Plant::BeginFrame).
  void SetFrame(const StereoPair& pair, int frame);

 protected:
  Measurement Measure(const std::vector<double>& snapped) const override;

 private:
  struct Workers;  // One matcher clone per TBB thread.

  const StereoPair* pair_;
  std::unique_ptr<Matcher> prototype_;
  ParameterSet fixed_;
  std::vector<Actuator> actuators_;
  std::vector<const Parameter*> parameters_;
  Objective objective_;
  Options options_;
  std::vector<std::string> metric_names_;
  std::unique_ptr<Workers> workers_;
};

}  // namespace stereoloop
