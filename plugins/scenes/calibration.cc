#include "scenes/calibration.h"

#include <cmath>
#include <sstream>
#include <vector>

#include "stereoloop/text.h"
#include "stereoloop/error.h"
#include "stereoloop/io.h"

namespace fs = std::filesystem;

namespace stereoloop::scenes {

namespace {

// All numbers in `text`, with '[', ']' and ';' read as separators. Returns false when a token is
// not a number.
bool ParseNumbers(std::string text, std::vector<double>* values) {
  for (char& c : text) {
    if (c == '[' || c == ']' || c == ';' || c == ',') c = ' ';
  }
  std::istringstream in(text);
  std::string token;
  values->clear();
  while (in >> token) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size() || !std::isfinite(v)) return false;
    values->push_back(v);
  }
  return true;
}

// "key=value" lines of a MiddEval3 calib.txt.
std::map<std::string, std::string> KeyValues(const std::string& text) {
  std::map<std::string, std::string> result;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    result[Trim(line.substr(0, eq))] = Trim(line.substr(eq + 1));
  }
  return result;
}

// Largest image side a calibration may state [px]; far above any camera, it keeps the
// conversion to int in range.
constexpr double kMaxImageSide = 1 << 20;

// A size field: a whole number of pixels in 1..kMaxImageSide (KITTI writes them as floats).
bool IsWholePixelCount(double x) { return x >= 1.0 && x <= kMaxImageSide && x == std::floor(x); }

bool HasLineStarting(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (Trim(line).rfind(prefix, 0) == 0) return true;
  }
  return false;
}

}  // namespace

Calibration ParseMiddEval3Calib(const std::string& text, const std::string& what) {
  const auto kv = KeyValues(text);
  const auto bad = [&](const std::string& why) {
    return IoError("calibration '" + what + "': " + why +
                   " (MiddEval3 calib.txt has cam0=[f 0 cx; 0 f cy; 0 0 1], doffs=, "
                   "baseline= in mm)");
  };
  const auto matrix = [&](const std::string& key) {
    std::vector<double> v;
    const auto it = kv.find(key);
    if (it == kv.end()) throw bad("no '" + key + "=' line");
    if (!ParseNumbers(it->second, &v) || v.size() != 9) {
      throw bad("'" + key + "=" + it->second + "' is not a 3x3 matrix");
    }
    return v;
  };
  const auto number = [&](const std::string& key) -> std::optional<double> {
    const auto it = kv.find(key);
    if (it == kv.end()) return std::nullopt;
    std::vector<double> v;
    if (!ParseNumbers(it->second, &v) || v.size() != 1) {
      throw bad("'" + key + "=" + it->second + "' is not a number");
    }
    return v[0];
  };

  const std::vector<double> cam0 = matrix("cam0");
  Calibration calib;
  calib.description = "MiddEval3 calib.txt";
  calib.camera.focal_px = cam0[0];
  calib.camera.cx = cam0[2];
  calib.camera.cy = cam0[5];
  const std::optional<double> baseline_mm = number("baseline");
  if (!baseline_mm) throw bad("no 'baseline=' line");
  calib.camera.baseline_m = *baseline_mm / 1000.0;
  if (const auto doffs = number("doffs")) {
    calib.camera.doffs_px = *doffs;
  } else if (kv.count("cam1") != 0) {
    calib.camera.doffs_px = matrix("cam1")[2] - cam0[2];
  }
  const auto width = number("width");
  const auto height = number("height");
  for (const auto& [key, value] : {std::pair{"width", width}, std::pair{"height", height}}) {
    if (value && !IsWholePixelCount(*value)) {
      throw bad(std::string("'") + key + "=" + kv.at(key) + "' is not a whole number of pixels in 1.." +
                std::to_string(static_cast<int>(kMaxImageSide)));
    }
  }
  if (width && height) {
    calib.image_size = cv::Size(static_cast<int>(*width), static_cast<int>(*height));
  }
  calib.ndisp = number("ndisp");
  calib.vmax = number("vmax");
  std::string why;
  if (!calib.camera.IsValid(&why)) throw bad(why);
  return calib;
}

Calibration ReadMiddEval3Calib(const fs::path& path) {
  return ParseMiddEval3Calib(ReadTextFile(path), path.string());
}

KittiProjections ParseKittiProjections(const std::string& text, const std::string& what) {
  KittiProjections result;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = Trim(line.substr(0, colon));
    std::vector<double> v;
    if (!ParseNumbers(line.substr(colon + 1), &v)) continue;  // e.g. "calib_time: 09-Jan-2012".
    if (v.size() == 12) {
      cv::Matx34d p;
      for (int i = 0; i < 12; ++i) p.val[i] = v[i];
      result.matrices[key] = p;
    } else if (v.size() == 2 && key.rfind("S_rect_", 0) == 0) {
      if (!IsWholePixelCount(v[0]) || !IsWholePixelCount(v[1])) {
        throw IoError("calibration '" + what + "': " + key + " must be a width and a height in " +
                      "whole pixels (1.." + std::to_string(static_cast<int>(kMaxImageSide)) +
                      "), e.g. 'S_rect_02: 1.242000e+03 3.750000e+02'");
      }
      result.sizes[key] = cv::Size(static_cast<int>(v[0]), static_cast<int>(v[1]));
    }
  }
  return result;
}

Camera CameraFromProjections(const cv::Matx34d& left, const cv::Matx34d& right,
                             const std::string& what) {
  const double f = left(0, 0);
  if (!(f > 0.0) || !(right(0, 0) > 0.0)) {
    throw IoError("calibration '" + what + "': focal length P[0][0] must be > 0");
  }
  if (std::abs(right(0, 0) - f) > 1e-6 * f || std::abs(right(1, 2) - left(1, 2)) > 1e-3) {
    throw IoError("calibration '" + what +
                  "': the two projection matrices have different focal lengths or principal "
                  "rows, so they are not a rectified pair");
  }
  const double tx_left = (left(0, 3) - left(0, 2) * left(2, 3)) / f;
  const double tx_right = (right(0, 3) - right(0, 2) * right(2, 3)) / right(0, 0);
  Camera camera;
  camera.focal_px = f;
  camera.cx = left(0, 2);
  camera.cy = left(1, 2);
  camera.baseline_m = tx_left - tx_right;
  camera.doffs_px = right(0, 2) - left(0, 2);
  if (!(camera.baseline_m > 0.0)) {
    throw IoError("calibration '" + what + "': baseline from the projection matrices is " +
                  std::to_string(camera.baseline_m) +
                  " m; the right camera must be to the right of the left one (swapped views?)");
  }
  return camera;
}

Calibration ParseKittiCalib(const std::string& text, KittiPair pair, const std::string& what) {
  const KittiProjections p = ParseKittiProjections(text, what);
  const bool grey = pair == KittiPair::kGrey;
  // 2012 names first, then 2015's.
  const std::vector<std::pair<std::string, std::string>> candidates =
      grey ? std::vector<std::pair<std::string, std::string>>{{"P0", "P1"},
                                                              {"P_rect_00", "P_rect_01"}}
           : std::vector<std::pair<std::string, std::string>>{{"P2", "P3"},
                                                              {"P_rect_02", "P_rect_03"}};
  for (const auto& [l, r] : candidates) {
    const auto li = p.matrices.find(l);
    const auto ri = p.matrices.find(r);
    if (li == p.matrices.end() || ri == p.matrices.end()) continue;
    Calibration calib;
    calib.camera = CameraFromProjections(li->second, ri->second, what);
    calib.description = "KITTI " + l + "/" + r;
    // P_rect_02 comes with S_rect_02, the rectified image size.
    if (l.rfind("P_rect_", 0) == 0) {
      const auto s = p.sizes.find("S_rect_" + l.substr(7));
      if (s != p.sizes.end()) calib.image_size = s->second;
    }
    return calib;
  }
  const std::string want =
      grey ? "P0/P1 (or P_rect_00/P_rect_01)" : "P2/P3 (or P_rect_02/P_rect_03)";
  throw IoError("calibration '" + what + "': no " + want +
                " projection matrices ('KEY: 12 "
                "numbers' lines) for the " +
                (grey ? "grey" : "colour") + " cameras");
}

Calibration ReadKittiCalib(const fs::path& path, KittiPair pair) {
  return ParseKittiCalib(ReadTextFile(path), pair, path.string());
}

Calibration ReadCalibrationFile(const fs::path& path, KittiPair preferred) {
  const std::string text = ReadTextFile(path);
  if (HasLineStarting(text, "cam0=") || HasLineStarting(text, "cam0 =")) {
    return ParseMiddEval3Calib(text, path.string());
  }
  const KittiProjections p = ParseKittiProjections(text, path.string());
  const auto has = [&](const char* a, const char* b) {
    return (p.matrices.count(a) != 0) || (p.matrices.count(b) != 0);
  };
  const bool grey = has("P1", "P_rect_01");
  const bool colour = has("P3", "P_rect_03");
  if (!grey && !colour) {
    throw IoError("calibration '" + path.string() +
                  "' is neither a MiddEval3 calib.txt (cam0=[...], baseline=...) nor a KITTI "
                  "calibration (P0: ... P3: or P_rect_00: ... lines with 12 numbers)");
  }
  KittiPair pair = preferred;
  if (pair == KittiPair::kGrey && !grey) pair = KittiPair::kColour;
  if (pair == KittiPair::kColour && !colour) pair = KittiPair::kGrey;
  return ParseKittiCalib(text, pair, path.string());
}

}  // namespace stereoloop::scenes
