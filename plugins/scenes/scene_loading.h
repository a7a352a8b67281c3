// Helpers the scene sources share: finding files, reading ground truth in its stored units,
// size checks with messages that name the file and the fix.
#pragma once

#include <filesystem>
#include <initializer_list>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "stereoloop/scene.h"
#include "stereoloop/stereo_pair.h"

namespace stereoloop::scenes {

// The dataset folder of `request` for the source `source` (e.g. "kitti"). Throws InvalidArgument
// when no folder was given and IoError when the one given does not exist.
std::filesystem::path RequireFolder(const SceneRequest& request, const std::string& source);

// True if `dir` holds a regular file `name`.
bool HasFile(const std::filesystem::path& dir, const std::string& name);
// The first of `names` present in `dir`.
std::optional<std::filesystem::path> FindFirst(const std::filesystem::path& dir,
                                               std::initializer_list<const char*> names);
// `dir`/`name`, or IoError "<what> 'path' is missing; <fix>".
std::filesystem::path RequireFile(const std::filesystem::path& dir, const std::string& name,
                                  const std::string& what, const std::string& fix);

// The folder's own name, also for "a/b/" (whose filename() is empty).
std::string FolderName(const std::filesystem::path& dir);

// Throws IoError unless `image` has `expected` size: "<what> 'file' is WxH but the left image is
// WxH; <fix>".
void RequireSize(const cv::Mat& image, cv::Size expected, const std::filesystem::path& file,
                 const std::string& what);

// Throws IoError unless the right view has the left view's size: "right image 'file' is WxH but
// left image 'file' is WxH; give a rectified pair of equal size".
void RequireSameSize(const cv::Mat& left, const cv::Mat& right,
                     const std::filesystem::path& left_file,
                     const std::filesystem::path& right_file);

// Ground truth from integer-coded disparities (8- or 16-bit, 0 = unknown): d = value / scale.
GroundTruth GroundTruthFromCoded(const cv::Mat& coded, double scale);
// Ground truth from float disparities [px]: unknown where the value is not finite or <= 0
// (+inf is Middlebury's "unknown"; 0 would mean a point at infinity, which no data set stores).
GroundTruth GroundTruthFromFloat(const cv::Mat& disparity);
// 255 where `mask` == 255, else 0 (masks may also hold 128 for "occluded" and so on).
cv::Mat MaskOf255(const cv::Mat& mask);

// Largest known GT disparity [px]; nullopt when no pixel is known.
std::optional<double> MaxKnownDisparity(const GroundTruth& gt);

// request.gt_scale when set, after checking it is a finite value > 0 (InvalidArgument).
std::optional<double> ScaleOverride(const SceneRequest& request);

// A number for messages: up to 6 significant digits, no trailing zeros ("4", "0.00392157").
std::string FormatNumber(double value);

}  // namespace stereoloop::scenes
