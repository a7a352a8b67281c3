// Filling the controller-independent fields of a Summary from a Plant, so every controller
// (built-in or in a plugin module) reports best point, parameters, metrics and counters the same
// way.
#pragma once

#include <string>
#include <vector>

#include "stereoloop/plant.h"
#include "stereoloop/summary.h"

namespace stereoloop {

// Sets best_x, best_parameters, best_cost, best_metrics (from plant.best()), evaluations, calls
// and wall_seconds (= plant.elapsed_seconds() unless `wall_seconds` >= 0). best_parameters holds
// every matcher parameter for a MatcherPlant, the actuator values otherwise. Before any
// evaluation best_x is empty and best_cost is Objective::kDegenerateCost. Leaves controller,
// termination, message and iterations alone.
void FillSummaryFromPlant(const Plant& plant, Summary* summary, double wall_seconds = -1.0);

// A finished Summary in one call: the fields above plus controller name, termination and message.
Summary MakeSummary(const Plant& plant, const std::string& controller, TerminationType termination,
                    std::string message, std::vector<IterationRecord> iterations = {},
                    double wall_seconds = -1.0);

// The parameters a Summary reports at a normalised point: every matcher parameter for a
// MatcherPlant, the actuator values otherwise.
ParameterSet ReportedParameters(const Plant& plant, const std::vector<double>& snapped);

}  // namespace stereoloop
