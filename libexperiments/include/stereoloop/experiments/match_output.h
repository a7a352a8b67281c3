// One matcher run on a scene and the files `stereoloop match` writes for it; `tune` writes the
// same files at its best parameters.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include "stereoloop/experiments/scene_options.h"
#include "stereoloop/matcher.h"
#include "stereoloop/metric_selection.h"
#include "stereoloop/parameter.h"

namespace stereoloop::experiments {

struct MatchOutput {
  double seconds = 0.0;    // Matcher compute time [s].
  int valid_pixels = 0;    // Pixels with a disparity.
  long cloud_points = -1;  // Points in cloud.ply; -1 when there is no camera (and no cloud).
  // The metrics' values, in the order asked for.
  std::vector<std::pair<const SelectedMetric*, MetricValue>> values;
  std::vector<std::string> written;  // File names written into the folder, in order.
  // The learned confidence (confidence.png, the confidence metrics): the model file used and
  // what it says about it ("disparity only: ..." for a matcher without costs); empty when the
  // matcher has no confidence family.
  std::string confidence_model;
  std::string confidence_note;
};

// Runs `matcher` once with `parameters` (complete, valid for the pair) and writes into `out_dir`
// (which must exist): disparity.pfm, disparity.png, disparity_color.png, segmentation.png,
// confidence.png (when the matcher has a confidence model), cloud.ply (only with a camera model; a note on stderr otherwise) and metrics.json.
MatchOutput RunAndWriteMatch(const Scene& scene, Matcher& matcher, const std::string& matcher_name,
                             const ParameterSet& parameters,
                             const std::vector<SelectedMetric>& metrics,
                             const std::filesystem::path& out_dir);

// "  p8-entropy   0.0712 bits (minimize)" lines, one per metric of `output`.
void PrintMetricLines(std::ostream& out, const MatchOutput& output);

}  // namespace stereoloop::experiments
