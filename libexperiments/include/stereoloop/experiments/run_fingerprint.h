// The pieces of a run's fingerprint (evaluation_journal.h) that sweep and tune share: what
// determines a measurement of the scene.
#pragma once

#include <vector>

#include "stereoloop/experiments/json_output.h"
#include "stereoloop/experiments/scene_options.h"

namespace stereoloop::experiments {

// The scene as measured: name, image size, FNV-1a hashes of the left and right images and of the
// ground truth (so edited files on disk make another run even under the same paths), the camera,
// the horopter, the ROI and the loader's data flags (frame, gt scale). Paths are left out: the
// same data moved elsewhere is the same scene.
Json SceneFingerprintJson(const SceneOptions& options, const Scene& scene);

// The frames of a sequence as measured: per frame, FNV-1a hashes of the left and right images and
// of the ground-truth disparity (null without one), in frame order.
Json FramesFingerprintJson(const std::vector<StereoPair>& frames);

}  // namespace stereoloop::experiments
