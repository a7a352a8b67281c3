// "middlebury2006": the Middlebury 2005 and 2006 sets (Art, Books, ..., Aloe, Baby1, ...).
//
// Layout: view1.png (left) / view5.png (right), disp1.png (GT of view1) and disp5.png (GT of
// view5), 8-bit, 0 = unknown. The GT is stored in full-size pixels divided by the size factor,
// so the scale follows from the image width: full size (about 1240-1400 px) 1, half (620-700) 2,
// third (410-470) 3. --gt-scale overrides; a width in none of these bands needs it. Some archives
// also ship dmin.txt; the GT maps already hold the disparities between the images as stored, so
// it is not applied (it matters only for converting disparity to depth, and these sets have no
// metric calibration anyway).
//
// There are no occlusion masks: a left pixel x with disparity d counts as non-occluded when the
// right view's GT at x - d is known and agrees with d within kLeftRightTolerancePx.
#include <cmath>

#include "scenes/scene_loading.h"
#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace fs = std::filesystem;

namespace stereoloop::scenes {
namespace {

// Agreement needed between the left GT and the right GT it maps onto [px at the stored size].
constexpr double kLeftRightTolerancePx = 1.0;

const char* const k2005Scenes[] = {"Art",     "Books",   "Computer", "Dolls",   "Drumsticks",
                                   "Dwarves", "Laundry", "Moebius",  "Reindeer"};

// Non-occluded mask of the left view from a left-right check of the two GT maps.
cv::Mat LeftRightCheck(const GroundTruth& left, const GroundTruth& right) {
  cv::Mat mask = cv::Mat::zeros(left.disparity.size(), CV_8UC1);
  for (int r = 0; r < mask.rows; ++r) {
    const float* dl = left.disparity.ptr<float>(r);
    const uchar* vl = left.valid.ptr<uchar>(r);
    const float* dr = right.disparity.ptr<float>(r);
    const uchar* vr = right.valid.ptr<uchar>(r);
    uchar* out = mask.ptr<uchar>(r);
    for (int x = 0; x < mask.cols; ++x) {
      if (vl[x] == 0) continue;
      const int xr = static_cast<int>(std::lround(x - dl[x]));
      if (xr < 0 || xr >= mask.cols || vr[xr] == 0) continue;
      if (std::abs(dr[xr] - dl[x]) <= kLeftRightTolerancePx) out[x] = 255;
    }
  }
  return mask;
}

class Middlebury2006Source : public SceneSource {
 public:
  bool Detect(const fs::path& dir) const override {
    return HasFile(dir, "view1.png") && HasFile(dir, "view5.png");
  }

  StereoPair Load(const SceneRequest& request) const override {
    const fs::path dir = RequireFolder(request, "middlebury2006");
    const fs::path left_path = RequireFile(dir, "view1.png", "left image",
                                           "a Middlebury 2005/2006 folder has view1.png and "
                                           "view5.png");
    const fs::path right_path = RequireFile(dir, "view5.png", "right image",
                                            "a Middlebury 2005/2006 pair needs both views");
    StereoPair pair;
    const std::string scene = FolderName(dir);
    bool is2005 = false;
    for (const char* s : k2005Scenes) is2005 = is2005 || scene == s;
    pair.name = std::string(is2005 ? "middlebury2005/" : "middlebury2006/") + scene;
    pair.left = ReadGrayImage(left_path, &pair.notes);
    pair.right = ReadGrayImage(right_path, &pair.notes);
    RequireSameSize(pair.left, pair.right, left_path, right_path);

    if (!HasFile(dir, "disp1.png")) return pair;
    const double scale = GtScale(request, pair.left.cols, dir, &pair);
    const auto read_gt = [&](const char* name, const char* what) {
      const fs::path path = dir / name;
      cv::Mat coded = ReadGray8(path);
      RequireSize(coded, pair.left.size(), path, what);
      return GroundTruthFromCoded(coded, scale);
    };
    GroundTruth gt = read_gt("disp1.png", "ground truth");
    if (HasFile(dir, "disp5.png")) {
      gt.nonoccluded = LeftRightCheck(gt, read_gt("disp5.png", "right-view ground truth"));
    } else {
      pair.notes.push_back("no disp5.png in '" + dir.string() +
                           "': occluded pixels are not known and are evaluated too");
    }
    pair.max_disparity_hint = MaxKnownDisparity(gt);
    pair.ground_truth = std::move(gt);
    return pair;
  }

 private:
  static double GtScale(const SceneRequest& request, int width, const fs::path& dir,
                        StereoPair* pair) {
    if (const auto s = ScaleOverride(request)) return *s;
    double scale = 0.0;
    if (width >= 1100 && width <= 1500) {
      scale = 1.0;
    } else if (width >= 550 && width <= 750) {
      scale = 2.0;
    } else if (width >= 350 && width <= 500) {
      scale = 3.0;
    } else {
      throw InvalidArgument("ground truth '" + (dir / "disp1.png").string() +
                            "': cannot infer its scale from the image width " +
                            std::to_string(width) +
                            " px (full size ~1240-1400 -> 1, half ~620-700 -> 2, third "
                            "~410-470 -> 3); give it with --gt-scale");
    }
    pair->notes.push_back("GT scale " + FormatNumber(scale) + " inferred from the width " +
                          std::to_string(width) + " px; --gt-scale overrides");
    return scale;
  }
};

}  // namespace
}  // namespace stereoloop::scenes

STEREOLOOP_REGISTER_SCENE(stereoloop::scenes::Middlebury2006Source, "middlebury2006",
                          "Middlebury 2005/2006 folder (view1/view5 + disp1/disp5); GT scale from "
                          "the width, occlusions from a left-right check")
