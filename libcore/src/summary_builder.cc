#include "stereoloop/summary_builder.h"

#include <utility>

#include "stereoloop/matcher_plant.h"
#include "stereoloop/objective.h"

namespace stereoloop {

ParameterSet ReportedParameters(const Plant& plant, const std::vector<double>& snapped) {
  // The only place a controller looks through the Plant interface: a MatcherPlant knows the fixed
  // parameters too, which exporters need.
  if (const auto* matcher_plant = dynamic_cast<const MatcherPlant*>(&plant)) {
    return matcher_plant->ToParameters(snapped);
  }
  return plant.ActuatorValues(snapped);
}

void FillSummaryFromPlant(const Plant& plant, Summary* summary, double wall_seconds) {
  summary->evaluations = plant.evaluations();
  summary->calls = plant.calls();
  summary->wall_seconds = wall_seconds >= 0.0 ? wall_seconds : plant.elapsed_seconds();
  const Evaluation* best = plant.best();
  if (best == nullptr) {
    summary->best_x.clear();
    summary->best_parameters.clear();
    summary->best_metrics.clear();
    summary->best_cost = Objective::kDegenerateCost;
    return;
  }
  summary->best_x = best->x;
  summary->best_parameters = ReportedParameters(plant, best->x);
  summary->best_cost = best->cost.value;
  summary->best_metrics = best->metrics;
}

Summary MakeSummary(const Plant& plant, const std::string& controller, TerminationType termination,
                    std::string message, std::vector<IterationRecord> iterations,
                    double wall_seconds) {
  Summary s;
  s.controller = controller;
  s.termination = termination;
  s.message = std::move(message);
  s.iterations = std::move(iterations);
  FillSummaryFromPlant(plant, &s, wall_seconds);
  return s;
}

}  // namespace stereoloop
