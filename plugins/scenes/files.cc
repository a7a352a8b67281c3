// "files": a pair from plain image files (--left/--right, optional --gt, --mask, --calib), or a
// folder holding exactly one <name>L.<ext> / <name>R.<ext> pair (as OpenCV's samples ship
// aloeL.jpg / aloeR.jpg / aloeGT.png), whose <name>GT.<ext> and calib.txt are used when present.
//
// GT scale (stored value per pixel of disparity) when --gt-scale is not given: PFM and other
// float images as they are (1), 16-bit PNG 256 (KITTI's convention), 8-bit 1; a note says which
// was assumed. Unknown GT: 0 in integer images, +inf / NaN / <= 0 in float ones.
#include <algorithm>
#include <set>
#include <system_error>
#include <vector>

#include "scenes/calibration.h"
#include "scenes/scene_loading.h"
#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace fs = std::filesystem;

namespace stereoloop::scenes {
namespace {

const std::set<std::string> kImageExtensions = {".png", ".jpg", ".jpeg", ".ppm",  ".pgm",
                                                ".pnm", ".bmp", ".tif",  ".tiff", ".webp"};

std::string LowerExtension(const fs::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

struct FolderPair {
  std::string name;  // The <name> of <name>L.<ext>.
  fs::path left, right;
};

// Every <name>L.<ext> with a <name>R.<ext> beside it. The stem "im" is left out: imL/imR is the
// Middlebury 2001/2003 layout, which "middlebury2003" owns.
std::vector<FolderPair> FindPairs(const fs::path& dir) {
  std::vector<FolderPair> pairs;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const fs::path& p = entry.path();
    if (kImageExtensions.count(LowerExtension(p)) == 0) continue;
    const std::string stem = p.stem().string();
    if (stem.empty() || stem.back() != 'L') continue;
    const std::string name = stem.substr(0, stem.size() - 1);
    if (name == "im") continue;
    const fs::path right = dir / (name + "R" + p.extension().string());
    if (fs::is_regular_file(right, ec)) pairs.push_back({name, p, right});
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const FolderPair& a, const FolderPair& b) { return a.left < b.left; });
  return pairs;
}

// <name>GT.<ext> beside the pair, any image extension or .pfm.
std::optional<fs::path> FindFolderGt(const fs::path& dir, const std::string& name) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const fs::path& p = entry.path();
    const std::string ext = LowerExtension(p);
    if (p.stem().string() == name + "GT" && (kImageExtensions.count(ext) != 0 || ext == ".pfm") &&
        entry.is_regular_file(ec)) {
      return p;
    }
  }
  return std::nullopt;
}

GroundTruth ReadGt(const fs::path& path, const SceneRequest& request, StereoPair* pair) {
  const std::optional<double> override_scale = ScaleOverride(request);
  const auto assumed = [&](double scale, const std::string& why) {
    if (override_scale) return *override_scale;
    pair->notes.push_back("GT '" + path.string() + "': assumed scale " + FormatNumber(scale) +
                          " (" + why + "); --gt-scale overrides");
    return scale;
  };
  if (LowerExtension(path) == ".pfm") {
    cv::Mat d = ReadPfm(path);
    if (d.channels() != 1) {
      throw IoError("ground truth '" + path.string() +
                    "' is a three-channel PFM; give a "
                    "one-channel (\"Pf\") disparity map");
    }
    RequireSize(d, pair->left.size(), path, "ground truth");
    d /= assumed(1.0, "PFM holds disparities in pixels");
    return GroundTruthFromFloat(d);
  }
  cv::Mat raw = ReadUnchanged(path);
  if (raw.depth() == CV_8U) {
    raw = ReadGray8(path);  // Palette PNGs decode to three channels unless read as grey.
  } else if (raw.channels() != 1) {
    throw IoError("ground truth '" + path.string() + "' has " + std::to_string(raw.channels()) +
                  " channels; give a one-channel disparity map");
  }
  RequireSize(raw, pair->left.size(), path, "ground truth");
  switch (raw.depth()) {
    case CV_8U:
      return GroundTruthFromCoded(raw, assumed(1.0, "8-bit image"));
    case CV_16U:
      return GroundTruthFromCoded(raw, assumed(256.0, "16-bit image, KITTI's convention"));
    case CV_32F: {
      cv::Mat d = raw / assumed(1.0, "float image holds disparities in pixels");
      return GroundTruthFromFloat(d);
    }
    default:
      throw IoError("ground truth '" + path.string() +
                    "' has an unsupported pixel type; give an 8- or 16-bit PNG or a PFM");
  }
}

class FilesSource : public SceneSource {
 public:
  bool Detect(const fs::path& dir) const override { return FindPairs(dir).size() == 1; }

  StereoPair Load(const SceneRequest& request) const override {
    fs::path left = request.left, right = request.right, gt = request.gt, calib = request.calib;
    std::string name;
    if (left.empty() && right.empty() && !request.path.empty()) {
      std::error_code ec;
      if (!fs::is_directory(request.path, ec)) {
        throw IoError("cannot open files folder '" + request.path.string() + "': no such folder");
      }
      const auto pairs = FindPairs(request.path);
      if (pairs.size() != 1) {
        throw IoError("folder '" + request.path.string() + "' has " + std::to_string(pairs.size()) +
                      " <name>L/<name>R image pairs; the files source needs exactly one, or "
                      "give --left and --right");
      }
      left = pairs[0].left;
      right = pairs[0].right;
      name = pairs[0].name;
      if (gt.empty()) gt = FindFolderGt(request.path, name).value_or(fs::path());
      if (calib.empty() && HasFile(request.path, "calib.txt")) calib = request.path / "calib.txt";
    } else if (left.empty() || right.empty()) {
      if (!request.args.empty() && request.path.empty()) {
        throw IoError("cannot open folder '" + request.args + "': no such folder");
      }
      throw InvalidArgument(std::string("scene source 'files' needs --left and --right") +
                            (left.empty() && right.empty()
                                 ? " (or a folder with one <name>L.<ext>/<name>R.<ext> pair)"
                             : left.empty() ? ": --left is missing"
                                            : ": --right is missing"));
    } else {
      name = left.stem().string();
    }

    StereoPair pair;
    pair.name = "files/" + (name.empty() ? left.stem().string() : name);
    pair.left = ReadGrayImage(left, &pair.notes);
    const bool colour =
        !pair.notes.empty() && pair.notes.back().find("colour") != std::string::npos;
    pair.right = ReadGrayImage(right, &pair.notes);
    RequireSameSize(pair.left, pair.right, left, right);

    if (!calib.empty()) {
      const Calibration c =
          ReadCalibrationFile(calib, colour ? KittiPair::kColour : KittiPair::kGrey);
      if (c.image_size && *c.image_size != pair.left.size()) {
        throw IoError(
            "calibration '" + calib.string() + "' is for " + std::to_string(c.image_size->width) +
            "x" + std::to_string(c.image_size->height) + " images but '" + left.string() + "' is " +
            std::to_string(pair.left.cols) + "x" + std::to_string(pair.left.rows));
      }
      pair.camera = c.camera;
      if (c.description.rfind("KITTI", 0) == 0) {
        pair.notes.push_back("camera from the " + c.description + " matrices of '" +
                             calib.string() + "'");
      }
      pair.max_disparity_hint = c.vmax ? c.vmax : c.ndisp;
    }

    if (!gt.empty()) {
      GroundTruth truth = ReadGt(gt, request, &pair);
      if (!request.mask.empty()) {
        const cv::Mat mask = ReadGray8(request.mask);
        RequireSize(mask, pair.left.size(), request.mask, "mask");
        truth.nonoccluded = MaskOf255(mask);
      }
      if (const auto m = MaxKnownDisparity(truth)) pair.max_disparity_hint = m;
      pair.ground_truth = std::move(truth);
    } else if (!request.mask.empty()) {
      throw InvalidArgument("--mask '" + request.mask.string() +
                            "' selects GT pixels to evaluate; it needs --gt as well");
    }
    return pair;
  }
};

}  // namespace
}  // namespace stereoloop::scenes

STEREOLOOP_REGISTER_SCENE(stereoloop::scenes::FilesSource, "files",
                          "plain files: --left/--right [--gt --gt-scale --mask --calib], or a "
                          "folder with one <name>L/<name>R pair")
