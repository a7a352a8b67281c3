// Calibration files of the stereo benchmarks, shared by the dataset sources and "files".
//
//  - MiddEval3 calib.txt: "key=value" lines, cam0=[f 0 cx; 0 f cy; 0 0 1], doffs [px],
//    baseline [mm], width, height, ndisp, vmin, vmax.
//  - KITTI: "KEY: 12 numbers" lines holding rectified 3x4 projection matrices, P0..P3 (2012,
//    calib/<frame>.txt) or P_rect_00..P_rect_03 (2015, calib_cam_to_cam/<frame>.txt).
#pragma once

#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "stereoloop/camera.h"

namespace stereoloop::scenes {

// A camera and what else a calibration file says about the images it belongs to.
struct Calibration {
  Camera camera;
  std::optional<cv::Size> image_size;  // Size the calibration is for, when the file states it.
  std::optional<double> ndisp;         // MiddEval3: the disparity range the benchmark uses [px].
  std::optional<double> vmax;          // MiddEval3: largest disparity in the scene [px].
  std::string description;             // e.g. "MiddEval3 calib.txt" or "KITTI P2/P3"; for notes.
};

// Parses MiddEval3 calib.txt text; `what` names the file in error messages. Throws IoError.
Calibration ParseMiddEval3Calib(const std::string& text, const std::string& what);
Calibration ReadMiddEval3Calib(const std::filesystem::path& path);

// Every "KEY: 12 numbers" line of a KITTI calibration text, as 3x4 matrices. Lines with another
// count of values (R_rect_00, calib_time, ...) are skipped; S_rect_xx sizes are kept separately.
struct KittiProjections {
  std::map<std::string, cv::Matx34d> matrices;
  std::map<std::string, cv::Size> sizes;  // "S_rect_02" -> 1242x375 (2015 files only).
};
// A size line that is not two whole pixel counts throws IoError naming `what`.
KittiProjections ParseKittiProjections(const std::string& text, const std::string& what);

// The rectified camera of a left/right pair of projection matrices P = K [I | t]. The optical
// centre's x offset is tx = (P[0][3] - cx·P[2][3]) / f for each view (KITTI's P2 and P3 carry a
// small tz as well), and the baseline is tx_left - tx_right, so P0 with its own offset is
// handled. doffs = cx_right - cx_left. Throws IoError when the matrices are not a rectified pair
// (different f or cy) or the right camera is not to the right of the left one.
Camera CameraFromProjections(const cv::Matx34d& left, const cv::Matx34d& right,
                             const std::string& what);

// Which of KITTI's camera pairs: grey (0/1) or colour (2/3).
enum class KittiPair { kGrey, kColour };

// The camera of `pair` from a KITTI text: P0/P1 or P_rect_00/P_rect_01 for grey, P2/P3 or
// P_rect_02/P_rect_03 for colour. Throws IoError naming the missing keys.
Calibration ParseKittiCalib(const std::string& text, KittiPair pair, const std::string& what);
Calibration ReadKittiCalib(const std::filesystem::path& path, KittiPair pair);

// A calibration file of either kind, told apart by content ("cam0=" lines: MiddEval3; "P0:",
// "P2:", "P_rect_0x:" lines: KITTI). For KITTI, `preferred` picks the pair when the file has
// both; otherwise the one present is used. Throws IoError when the file is neither.
Calibration ReadCalibrationFile(const std::filesystem::path& path, KittiPair preferred);

}  // namespace stereoloop::scenes
