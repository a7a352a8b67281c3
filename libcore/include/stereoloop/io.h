// Reading and writing the file formats stereoloop uses.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "stereoloop/disparity.h"

namespace stereoloop {

class Observation;

// ---- images --------------------------------------------------------------------------------

// Reads an image as 8-bit grey. Colour is converted (BGR to grey) and 16-bit input is scaled to
// 8 bits; each conversion appends a note. Throws IoError for a missing, unreadable or empty file.
cv::Mat ReadGrayImage(const std::filesystem::path& path, std::vector<std::string>* notes);
// Reads a mask or 8-bit GT image with IMREAD_GRAYSCALE (palette PNGs come back as one channel).
cv::Mat ReadGray8(const std::filesystem::path& path);
// Reads an image unchanged (16-bit PNGs stay 16-bit). Throws IoError.
cv::Mat ReadUnchanged(const std::filesystem::path& path);

// ---- PFM -----------------------------------------------------------------------------------

// Reads a one-channel ("Pf") or three-channel ("PF", returned in BGR order) PFM. The scale
// field's sign gives the byte order (negative: little endian); its magnitude is informational and
// not applied: values come back as stored (Middlebury 2014 writes -1/255 there, which cv::imread
// wrongly divides by). Rows are stored bottom to top. Returns CV_32FC1 or CV_32FC3. Throws
// IoError for a malformed, truncated or lying file (sizes are checked against the file size
// before anything is allocated).
cv::Mat ReadPfm(const std::filesystem::path& path);
// The same from the bytes of a file held in memory; `what` names it in messages.
cv::Mat DecodePfm(std::string_view bytes, const std::string& what);
// The bytes WritePfm writes: little-endian "Pf" ("PF"), scale -1. Throws InvalidArgument for
// another type or an empty image.
std::string EncodePfm(const cv::Mat& image);
// Writes CV_32FC1 (or CV_32FC3, BGR) as little-endian "Pf" ("PF") with scale -1, atomically.
void WritePfm(const std::filesystem::path& path, const cv::Mat& image);

// ---- disparity outputs ---------------------------------------------------------------------

// Float pixels, +inf where there is no disparity (Middlebury's convention).
void WriteDisparityPfm(const std::filesystem::path& path, const Disparity& disparity);
// 16-bit PNG, value = round(256·d), 0 = none (KITTI's convention). Disparities <= 0 or >= 256
// cannot be represented and are written as 0 / clamped; the returned count says how many.
int WriteDisparityPng16(const std::filesystem::path& path, const Disparity& disparity);
// Colour-mapped 8-bit PNG for viewing; invalid pixels black. The range [dmin, dmax] px maps onto
// the colour map; dmax <= dmin means "the valid values' range".
void WriteDisparityColor(const std::filesystem::path& path, const Disparity& disparity,
                         double dmin = 0.0, double dmax = 0.0);
// Binary little-endian PLY of valid reprojected points (eq. 13) coloured by the left image; only
// points in the horopter when `horopter_only`. Needs a camera. Returns the number of points.
long WritePly(const std::filesystem::path& path, const Observation& observation,
              bool horopter_only);

// ---- text files ------------------------------------------------------------------------------

// The whole content of a small text file (read in binary mode: no newline translation). Throws
// IoError "cannot read ROLE 'PATH': no such file" (or "...: cannot open it"); `role` says what
// the file is for ("config", "--config"; empty: nothing).
std::string ReadTextFile(const std::filesystem::path& path, const std::string& role = "");

// ---- atomic writes -------------------------------------------------------------------------

// Calls write(tmp) with a temporary path in the same folder that has the same extension, then
// renames it onto `path`, so a reader never sees a half-written file. On failure the temporary
// is removed and the exception propagates.
void WriteAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::filesystem::path& tmp)>& write);
void WriteTextAtomically(const std::filesystem::path& path, const std::string& text);
// cv::imwrite through WriteAtomically; throws IoError when OpenCV cannot encode or write.
void WriteImageAtomically(const std::filesystem::path& path, const cv::Mat& image);

// Creates `dir` (and parents) and checks it is writable; throws IoError saying which.
void EnsureOutputDirectory(const std::filesystem::path& dir);

}  // namespace stereoloop
