// "kitti": a KITTI stereo 2012 or 2015 training (or testing) folder.
//
// Views, in order of preference:
//  - image_0 / image_1: 2012 grey cameras, calibrated by P0/P1;
//  - colored_0 / colored_1: 2012 colour images of the same rectified views (they coincide with
//    image_0/1 pixel for pixel), also P0/P1;
//  - image_2 / image_3: 2015 colour cameras, calibrated by P2/P3 or P_rect_02/P_rect_03.
// Frames are <frame>_10.png (the _11 files are the next frame of the sequence, for flow).
// GT: disp_occ[_0] (all pixels) and disp_noc[_0] (non-occluded), 16-bit PNG, value / 256,
// 0 = no GT; the GT is disp_occ when present (with disp_noc's values where it has them), and
// non-occluded = valid in disp_noc.
// Calibration: calib/<frame>.txt (2012: P0..P3) or calib_cam_to_cam/<frame>.txt (2015).
#include <algorithm>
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

constexpr double kKittiGtScale = 256.0;
constexpr const char* kFrameSuffix = "_10.png";

struct ViewFolders {
  const char* left;
  const char* right;
  KittiPair calibration;
  bool is2015;
};
constexpr ViewFolders kViewFolders[] = {
    {"image_0", "image_1", KittiPair::kGrey, false},
    {"colored_0", "colored_1", KittiPair::kGrey, false},
    {"image_2", "image_3", KittiPair::kColour, true},
};

bool IsDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

const ViewFolders* FindViews(const fs::path& dir) {
  for (const auto& v : kViewFolders) {
    if (IsDir(dir / v.left) && IsDir(dir / v.right)) return &v;
  }
  return nullptr;
}

// Frame ids ("000070") with a <frame>_10.png in `folder`, sorted.
std::vector<std::string> Frames(const fs::path& folder) {
  std::vector<std::string> frames;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    const std::size_t n = std::char_traits<char>::length(kFrameSuffix);
    if (name.size() > n && name.compare(name.size() - n, n, kFrameSuffix) == 0) {
      frames.push_back(name.substr(0, name.size() - n));
    }
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

// "000070", "000070_10" and "000070_10.png" all name frame 000070.
std::string NormaliseFrame(std::string frame) {
  if (frame.size() > 4 && frame.compare(frame.size() - 4, 4, ".png") == 0)
    frame.resize(frame.size() - 4);
  if (frame.size() > 3 && frame.compare(frame.size() - 3, 3, "_10") == 0)
    frame.resize(frame.size() - 3);
  return frame;
}

std::string ChooseFrame(const SceneRequest& request, const fs::path& left_dir) {
  const std::vector<std::string> frames = Frames(left_dir);
  if (request.frame) {
    const std::string frame = NormaliseFrame(*request.frame);
    if (std::find(frames.begin(), frames.end(), frame) == frames.end()) {
      throw IoError("KITTI frame '" + *request.frame + "' not found: '" +
                    (left_dir / (frame + kFrameSuffix)).string() + "' does not exist" +
                    (frames.empty() ? std::string(" (the folder has no *_10.png frames)")
                                    : "; the folder has " + std::to_string(frames.size()) +
                                          " frames, e.g. " + frames.front()));
    }
    return frame;
  }
  if (frames.size() == 1) return frames.front();
  if (frames.empty()) {
    throw IoError("KITTI folder '" + left_dir.string() + "' has no <frame>_10.png images");
  }
  std::string some;
  for (std::size_t i = 0; i < frames.size() && i < 5; ++i) some += (i ? ", " : "") + frames[i];
  throw InvalidArgument("KITTI folder '" + left_dir.parent_path().string() + "' has " +
                        std::to_string(frames.size()) + " frames (" + some +
                        (frames.size() > 5 ? ", ..." : "") + "); choose one with --frame ID");
}

// The 16-bit GT of `frame` in the first of `folders` that has it; empty if none.
cv::Mat ReadGt(const fs::path& dir, std::initializer_list<const char*> folders,
               const std::string& frame, cv::Size size, fs::path* used) {
  for (const char* folder : folders) {
    const fs::path path = dir / folder / (frame + kFrameSuffix);
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) continue;
    cv::Mat coded = ReadUnchanged(path);
    if (coded.type() != CV_16UC1) {
      throw IoError("KITTI ground truth '" + path.string() +
                    "' must be a one-channel 16-bit PNG (disparity · 256)");
    }
    RequireSize(coded, size, path, "ground truth");
    *used = path;
    return coded;
  }
  return {};
}

class KittiSource : public SceneSource {
 public:
  bool Detect(const fs::path& dir) const override { return FindViews(dir) != nullptr; }

  StereoPair Load(const SceneRequest& request) const override {
    const fs::path dir = RequireFolder(request, "kitti");
    const ViewFolders* views = FindViews(dir);
    if (views == nullptr) {
      throw IoError("folder '" + dir.string() +
                    "' is not a KITTI stereo folder: it needs image_0 and image_1 (2012), "
                    "colored_0 and colored_1, or image_2 and image_3 (2015)");
    }
    const std::string frame = ChooseFrame(request, dir / views->left);
    const std::string file = frame + kFrameSuffix;
    const fs::path left_path = dir / views->left / file;
    const fs::path right_path = dir / views->right / file;
    if (!HasFile(dir / views->right, file)) {
      throw IoError("right image '" + right_path.string() + "' is missing for frame " + frame +
                    "; a KITTI pair needs the same frame in " + views->left + " and " +
                    views->right);
    }
    const bool is2015 = views->is2015 || IsDir(dir / "disp_occ_0") || IsDir(dir / "disp_noc_0");
    StereoPair pair;
    pair.name = std::string(is2015 ? "kitti2015/" : "kitti2012/") + frame;
    pair.left = ReadGrayImage(left_path, &pair.notes);
    pair.right = ReadGrayImage(right_path, &pair.notes);
    RequireSameSize(pair.left, pair.right, left_path, right_path);

    LoadCalibration(dir, frame, *views, &pair);

    const double scale = ScaleOverride(request).value_or(kKittiGtScale);
    fs::path occ_path, noc_path;
    const cv::Mat occ = ReadGt(dir, {"disp_occ_0", "disp_occ"}, frame, pair.left.size(), &occ_path);
    const cv::Mat noc = ReadGt(dir, {"disp_noc_0", "disp_noc"}, frame, pair.left.size(), &noc_path);
    if (!occ.empty()) {
      GroundTruth gt = GroundTruthFromCoded(occ, scale);
      if (!noc.empty()) {
        // Where both maps have GT they agree to within 0.4 px (a few hundred pixels differ per
        // frame); take disp_noc's values there, so that evaluating the non-occluded pixels
        // is KITTI's "noc" evaluation exactly. Pixels without any GT count as occluded; they
        // are not evaluated either way.
        gt.nonoccluded = noc > 0;
        const GroundTruth noc_gt = GroundTruthFromCoded(noc, scale);
        noc_gt.disparity.copyTo(gt.disparity, gt.nonoccluded);
        gt.valid |= gt.nonoccluded;
      }
      pair.ground_truth = std::move(gt);
    } else if (!noc.empty()) {
      GroundTruth gt = GroundTruthFromCoded(noc, scale);
      gt.nonoccluded = gt.valid.clone();
      pair.notes.push_back("only non-occluded KITTI GT ('" + noc_path.string() +
                           "'): occluded pixels have no GT");
      pair.ground_truth = std::move(gt);
    }
    if (pair.ground_truth) pair.max_disparity_hint = MaxKnownDisparity(*pair.ground_truth);
    return pair;
  }

 private:
  static void LoadCalibration(const fs::path& dir, const std::string& frame,
                              const ViewFolders& views, StereoPair* pair) {
    const fs::path candidates[] = {dir / "calib" / (frame + ".txt"),
                                   dir / "calib_cam_to_cam" / (frame + ".txt")};
    for (const fs::path& path : candidates) {
      std::error_code ec;
      if (!fs::is_regular_file(path, ec)) continue;
      const Calibration calib = ReadKittiCalib(path, views.calibration);
      if (calib.image_size && *calib.image_size != pair->left.size()) {
        // KITTI's S_rect sizes and the stored frames can differ by a pixel or so; worth
        // knowing, not fatal.
        pair->notes.push_back("calibration '" + path.string() + "' states a rectified size of " +
                              std::to_string(calib.image_size->width) + "x" +
                              std::to_string(calib.image_size->height) + " but frame " + frame +
                              " is " + std::to_string(pair->left.cols) + "x" +
                              std::to_string(pair->left.rows));
      }
      pair->camera = calib.camera;
      return;
    }
    pair->notes.push_back("no KITTI calibration for frame " + frame + " (" +
                          candidates[0].string() + " or " + candidates[1].string() +
                          "): no metric camera, depth-based metrics are unavailable");
  }
};

}  // namespace
}  // namespace stereoloop::scenes

STEREOLOOP_REGISTER_SCENE(stereoloop::scenes::KittiSource, "kitti",
                          "KITTI 2012/2015 stereo folder (image_0/1, colored_0/1 or image_2/3; "
                          "disp_occ/noc, calib); --frame picks <frame>_10.png")
