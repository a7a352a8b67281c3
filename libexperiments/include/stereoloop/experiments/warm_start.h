// Warm starts: a tune that begins where an earlier one (or a person) left off. A robot re-tuning
// on a new scene starts from the points that were best on the last one.
//
// The file is one of
//   - a trace.csv of `tune` (or any CSV with a column per actuator; a `cost` column ranks the
//     rows and only the lowest-cost ones are taken);
//   - a result.json of `tune` (its best point);
//   - a best_config.yaml of `tune` (or any stereoloop config naming the matcher and its
//     parameters);
//   - a JSON list of points, [{"uniquenessRatio": 5, "blockSize": 15, ...}, ...], or
//     {"points": [...]}.
// A file written for another matcher, or one that lacks an actuator of the loop (another actuator
// set), is an error that says which. The points are measured first, with the start point, as one
// batch that counts against the budget; every controller then starts from the best of them, and
// controllers with a model (bayes) take all of them as data.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "stereoloop/actuator_space.h"
#include "stereoloop/controller.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/parameter.h"

namespace stereoloop::experiments {

struct WarmStart {
  std::filesystem::path file;
  std::string kind;                  // "trace", "points", "result" or "config".
  std::vector<ParameterSet> points;  // Actuator values, lowest recorded cost first where known.
};

// Reads `file` for a loop of `matcher` over `actuators` (names as BuildLoop resolved them);
// keeps at most `max_points` points (the lowest-cost ones of a trace). Throws IoError for a file
// that cannot be read or parsed (naming it), InvalidArgument for one of another matcher or
// actuator set, or without a point.
WarmStart ReadWarmStart(const std::filesystem::path& file, const std::string& matcher,
                        const std::vector<Actuator>& actuators, int max_points);

// How many points a warm start keeps by default: 2n + 1 for n actuators (more than bayes's
// initial design, so that a model starts with more than it would measure itself).
int DefaultWarmStartPoints(int actuators);

// Measures the start point and the warm points in one batch (within the budget) and sets
// options->x0 to the best of them. Points outside the box are clamped into it (a note on stderr
// says so). Returns the normalised points measured.
std::vector<std::vector<double>> ApplyWarmStart(const WarmStart& warm, MatcherPlant& plant,
                                                MinimizeOptions* options);

}  // namespace stereoloop::experiments
