// "middeval3": a Middlebury 2014 / MiddEval3 scene folder.
//
// Layout: im0.png (left) / im1.png (right), calib.txt (camera), and for training scenes
// disp0GT.pfm (float disparities [px], +inf = unknown) and mask0nocc.png (255 non-occluded,
// 128 occluded, 0 no GT). Test scenes have no GT; that is not an error.
#include "scenes/calibration.h"
#include "scenes/scene_loading.h"
#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace fs = std::filesystem;

namespace stereoloop::scenes {
namespace {

class MiddEval3Source : public SceneSource {
 public:
  bool Detect(const fs::path& dir) const override {
    return HasFile(dir, "im0.png") && HasFile(dir, "im1.png") && HasFile(dir, "calib.txt");
  }

  StereoPair Load(const SceneRequest& request) const override {
    const fs::path dir = RequireFolder(request, "middeval3");
    const fs::path left_path = RequireFile(dir, "im0.png", "left image",
                                           "a MiddEval3 folder has im0.png, im1.png, calib.txt");
    const fs::path right_path =
        RequireFile(dir, "im1.png", "right image", "a MiddEval3 pair needs im0.png and im1.png");
    const fs::path calib_path =
        RequireFile(dir, "calib.txt", "calibration",
                    "a MiddEval3 folder has calib.txt (cam0, cam1, doffs, baseline, ndisp)");
    StereoPair pair;
    pair.name = "middeval3/" + FolderName(dir);
    pair.left = ReadGrayImage(left_path, &pair.notes);
    pair.right = ReadGrayImage(right_path, &pair.notes);
    RequireSameSize(pair.left, pair.right, left_path, right_path);

    const Calibration calib = ReadMiddEval3Calib(calib_path);
    if (calib.image_size && *calib.image_size != pair.left.size()) {
      throw IoError("calibration '" + calib_path.string() + "' is for " +
                    std::to_string(calib.image_size->width) + "x" +
                    std::to_string(calib.image_size->height) + " images but '" +
                    left_path.string() + "' is " + std::to_string(pair.left.cols) + "x" +
                    std::to_string(pair.left.rows) +
                    "; use the calib.txt of the same resolution (F, H or Q)");
    }
    pair.camera = calib.camera;

    if (HasFile(dir, "disp0GT.pfm")) {
      const fs::path gt_path = dir / "disp0GT.pfm";
      cv::Mat disparity = ReadPfm(gt_path);
      if (disparity.type() != CV_32FC1) {
        throw IoError("ground truth '" + gt_path.string() +
                      "' has three channels; a disparity PFM must be one-channel (\"Pf\")");
      }
      RequireSize(disparity, pair.left.size(), gt_path, "ground truth");
      if (const auto s = ScaleOverride(request)) disparity /= *s;
      GroundTruth gt = GroundTruthFromFloat(disparity);
      if (HasFile(dir, "mask0nocc.png")) {
        const fs::path mask_path = dir / "mask0nocc.png";
        const cv::Mat mask = ReadGray8(mask_path);
        RequireSize(mask, pair.left.size(), mask_path, "occlusion mask");
        gt.nonoccluded = MaskOf255(mask);
      }
      pair.max_disparity_hint = MaxKnownDisparity(gt);
      pair.ground_truth = std::move(gt);
    }
    // Without GT, the calibration's largest scene disparity, else the benchmark's search range.
    if (!pair.max_disparity_hint) pair.max_disparity_hint = calib.vmax ? calib.vmax : calib.ndisp;
    return pair;
  }
};

}  // namespace
}  // namespace stereoloop::scenes

STEREOLOOP_REGISTER_SCENE(stereoloop::scenes::MiddEval3Source, "middeval3",
                          "Middlebury 2014 / MiddEval3 folder (im0/im1 + calib.txt, "
                          "disp0GT.pfm + mask0nocc.png when present)")
