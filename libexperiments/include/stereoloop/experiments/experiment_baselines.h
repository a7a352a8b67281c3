// The parameter sets every tuning result is compared with: the matcher's own (OpenCV) defaults
// and the defaults of ROS 2 stereo_image_proc's disparity node.
#pragma once

#include <optional>

#include "stereoloop/matcher.h"
#include "stereoloop/parameter.h"

namespace stereoloop::experiments {

// ROS 2 stereo_image_proc disparity_node's declared defaults (image_pipeline, disparity_node.cpp:
// prefilter_size 9, prefilter_cap 31, correlation_window_size 15, min_disparity 0,
// disparity_range 64, texture_threshold 10 (OpenCV's, which the node keeps), speckle_size 100,
// speckle_range 4, uniqueness_ratio 15.0; SGBM only: P1 200, P2 400, disp12_max_diff 0,
// full_dp false), in OpenCV's names, over the matcher's defaults. Only parameters the matcher
// has are set; BM keeps its own disp12MaxDiff, since the node passes disp12_max_diff to SGBM
// only. nullopt when the matcher has no ROS 2 mapping (Matcher::Ros2Parameters is empty).
std::optional<ParameterSet> RosDefaults(const Matcher& matcher);

// The parameters of `configured` that differ from the matcher's defaults (what an experiment
// fixed with set: or config:).
ParameterSet FixedValues(const ParameterSpec& spec, const ParameterSet& configured);

}  // namespace stereoloop::experiments
