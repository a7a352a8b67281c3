#include "scenes/scene_loading.h"

#include <cmath>
#include <sstream>
#include <system_error>

#include "stereoloop/error.h"

namespace fs = std::filesystem;

namespace stereoloop::scenes {

fs::path RequireFolder(const SceneRequest& request, const std::string& source) {
  if (!request.path.empty()) {
    std::error_code ec;
    if (!fs::is_directory(request.path, ec)) {
      throw IoError("cannot open " + source + " folder '" + request.path.string() +
                    "': no such folder");
    }
    return request.path;
  }
  if (!request.args.empty()) {
    throw IoError("cannot open " + source + " folder '" + request.args +
                  "': no such folder; give an existing scene folder");
  }
  throw InvalidArgument("scene source '" + source + "' needs a folder: --scene " + source +
                        ":/path/to/scene, or just --scene /path/to/scene to detect the layout");
}

bool HasFile(const fs::path& dir, const std::string& name) {
  std::error_code ec;
  return fs::is_regular_file(dir / name, ec);
}

std::optional<fs::path> FindFirst(const fs::path& dir, std::initializer_list<const char*> names) {
  for (const char* name : names) {
    if (HasFile(dir, name)) return dir / name;
  }
  return std::nullopt;
}

fs::path RequireFile(const fs::path& dir, const std::string& name, const std::string& what,
                     const std::string& fix) {
  const fs::path path = dir / name;
  if (!HasFile(dir, name)) throw IoError(what + " '" + path.string() + "' is missing; " + fix);
  return path;
}

std::string FolderName(const fs::path& dir) {
  std::error_code ec;
  fs::path p = fs::absolute(dir, ec).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

void RequireSize(const cv::Mat& image, cv::Size expected, const fs::path& file,
                 const std::string& what) {
  if (image.size() == expected) return;
  std::ostringstream os;
  os << what << " '" << file.string() << "' is " << image.cols << "x" << image.rows
     << " but the left image is " << expected.width << "x" << expected.height << "; use the "
     << what << " that belongs to these images (same size)";
  throw IoError(os.str());
}

void RequireSameSize(const cv::Mat& left, const cv::Mat& right, const fs::path& left_file,
                     const fs::path& right_file) {
  if (left.size() == right.size()) return;
  std::ostringstream os;
  os << "right image '" << right_file.string() << "' is " << right.cols << "x" << right.rows
     << " but left image '" << left_file.string() << "' is " << left.cols << "x" << left.rows
     << "; give a rectified pair of equal size";
  throw IoError(os.str());
}

GroundTruth GroundTruthFromCoded(const cv::Mat& coded, double scale) {
  GroundTruth gt;
  coded.convertTo(gt.disparity, CV_32F, 1.0 / scale);
  gt.valid = coded > 0;
  return gt;
}

GroundTruth GroundTruthFromFloat(const cv::Mat& disparity) {
  GroundTruth gt;
  gt.disparity = disparity.clone();
  gt.valid = cv::Mat::zeros(disparity.size(), CV_8UC1);
  for (int r = 0; r < disparity.rows; ++r) {
    float* d = gt.disparity.ptr<float>(r);
    uchar* v = gt.valid.ptr<uchar>(r);
    for (int c = 0; c < disparity.cols; ++c) {
      if (std::isfinite(d[c]) && d[c] > 0.0f) {
        v[c] = 255;
      } else {
        d[c] = 0.0f;  // Keep +inf and NaN out of arithmetic on the whole map.
      }
    }
  }
  return gt;
}

cv::Mat MaskOf255(const cv::Mat& mask) { return mask == 255; }

std::optional<double> MaxKnownDisparity(const GroundTruth& gt) {
  if (cv::countNonZero(gt.valid) == 0) return std::nullopt;
  double max_value = 0.0;
  cv::minMaxLoc(gt.disparity, nullptr, &max_value, nullptr, nullptr, gt.valid);
  return max_value;
}

std::optional<double> ScaleOverride(const SceneRequest& request) {
  if (!request.gt_scale) return std::nullopt;
  const double s = *request.gt_scale;
  if (!std::isfinite(s) || !(s > 0.0)) {
    throw InvalidArgument("--gt-scale = " + FormatNumber(s) +
                          ": must be > 0 (stored GT value per pixel of disparity, e.g. 4 for "
                          "teddy, 256 for KITTI)");
  }
  return s;
}

std::string FormatNumber(double value) {
  std::ostringstream os;
  os.precision(6);
  os << value;
  return os.str();
}

}  // namespace stereoloop::scenes
