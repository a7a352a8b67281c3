// Target "scene-folder": the dataset loaders. The input is a folder packed as sections
// ("--- im0.png" and so on, fuzz_input.h); sections are written only under the names the
// layouts use (any other name is dropped, so an input cannot write elsewhere), then LoadScene
// auto-detects the layout as for `--scene FOLDER`. A section "gt-scale" holds a --gt-scale
// value and "frame" a --frame value. Oracle: what loads has passed StereoPair::Validate (images
// of one size, GT and masks of that size) -- LoadScene guarantees it; the target checks again.
#include <array>
#include <cstdlib>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

#include "fuzz_input.h"
#include "fuzz_target.h"
#include "stereoloop/io.h"
#include "stereoloop/scene.h"

namespace stereoloop::fuzz {

namespace {

// Every file name the folder layouts look for (MiddEval3, KITTI 2012 and 2015 for frame 000000,
// Middlebury 2005/2006, Middlebury 2001/2003 in both namings).
constexpr std::array kLayoutFiles = {
    "im0.png", "im1.png", "calib.txt", "disp0GT.pfm", "mask0nocc.png",
    "image_0/000000_10.png", "image_1/000000_10.png", "colored_0/000000_10.png",
    "colored_1/000000_10.png", "image_2/000000_10.png", "image_3/000000_10.png",
    "disp_occ/000000_10.png", "disp_noc/000000_10.png", "disp_occ_0/000000_10.png",
    "disp_noc_0/000000_10.png", "calib/000000.txt", "calib_cam_to_cam/000000.txt",
    "view1.png", "view5.png", "disp1.png", "disp5.png",
    "imL.png", "imR.png", "groundtruth.png", "nonocc.png", "info.txt",
    "im2.png", "im6.png", "disp2.png", "im2.ppm", "im6.ppm", "disp2.pgm",
};

bool IsLayoutFile(const std::string& name) {
  for (const char* f : kLayoutFiles) {
    if (name == f) return true;
  }
  return false;
}

std::string Png(const cv::Mat& image) {
  std::vector<uchar> png;
  cv::imencode(".png", image, png);
  return std::string(png.begin(), png.end());
}

// A GT map of constant disparity `d` [px], stored as `type` times `scale`.
cv::Mat CodedGt(int w, int h, double d, double scale, int type) {
  return cv::Mat(h, w, type, cv::Scalar(d * scale));
}

}  // namespace

void FuzzSceneFolder(std::string_view input) {
  const auto folder = FreshScratchFolder();
  SceneRequest request;
  for (const auto& [name, body] : SplitSections(input)) {
    if (name == "gt-scale") {
      char* end = nullptr;
      const double v = std::strtod(body.c_str(), &end);
      if (end != body.c_str()) request.gt_scale = v;
    } else if (name == "frame") {
      request.frame = body;
    } else if (IsLayoutFile(name)) {
      WriteFile(folder, name, body);
    }
  }
  const StereoPair pair = LoadScene(folder.string(), request);
  pair.Validate();
  if (pair.left.empty() || pair.left.size() != pair.right.size()) {
    throw std::logic_error("LoadScene returned a pair of empty or unequal images");
  }
}

std::vector<Seed> SceneFolderSeeds() {
  constexpr int w = 40, h = 24;
  const std::string left = TexturePng(w, h, 1), right = TexturePng(w, h, 2);
  const std::string calib_m3 =
      "cam0=[50 0 20; 0 50 12; 0 0 1]\ncam1=[50 0 20; 0 50 12; 0 0 1]\ndoffs=0\nbaseline=100\n"
      "width=40\nheight=24\nndisp=16\nvmin=1\nvmax=8\n";
  const std::string kitti2012 =
      "P0: 50 0 20 0 0 50 12 0 0 0 1 0\nP1: 50 0 20 -25 0 50 12 0 0 0 1 0\n"
      "P2: 50 0 20 1 0 50 12 0 0 0 1 0\nP3: 50 0 20 -24 0 50 12 0 0 0 1 0\n";
  const std::string kitti2015 =
      "S_rect_02: 4.0e+01 2.4e+01\nP_rect_02: 50 0 20 1 0 50 12 0 0 0 1 0\n"
      "S_rect_03: 4.0e+01 2.4e+01\nP_rect_03: 50 0 20 -24 0 50 12 0 0 0 1 0\n";
  const std::string kitti_gt = Png(CodedGt(w, h, 5.0, 256.0, CV_16U));
  const std::string mask = Png(cv::Mat(h, w, CV_8U, cv::Scalar(255)));
  const std::string gt_pfm = EncodePfm(cv::Mat(h, w, CV_32F, cv::Scalar(5.0f)));
  std::vector<Seed> seeds = {
      {"middeval3",
       JoinSections({{"im0.png", left},
                     {"im1.png", right},
                     {"calib.txt", calib_m3},
                     {"disp0GT.pfm", gt_pfm},
                     {"mask0nocc.png", mask}})},
      {"middeval3-test-scene", JoinSections({{"im0.png", left}, {"im1.png", right},
                                              {"calib.txt", calib_m3}})},
      {"kitti2012",
       JoinSections({{"image_0/000000_10.png", left},
                     {"image_1/000000_10.png", right},
                     {"disp_occ/000000_10.png", kitti_gt},
                     {"disp_noc/000000_10.png", kitti_gt},
                     {"calib/000000.txt", kitti2012}})},
      {"kitti2015",
       JoinSections({{"image_2/000000_10.png", left},
                     {"image_3/000000_10.png", right},
                     {"disp_occ_0/000000_10.png", kitti_gt},
                     {"disp_noc_0/000000_10.png", kitti_gt},
                     {"calib_cam_to_cam/000000.txt", kitti2015},
                     {"frame", "000000"}})},
      {"middlebury2006",
       JoinSections({{"view1.png", left},
                     {"view5.png", right},
                     {"disp1.png", Png(CodedGt(w, h, 5.0, 2.0, CV_8U))},
                     {"gt-scale", "2"}})},
      {"middlebury2003",
       JoinSections({{"imL.png", left},
                     {"imR.png", right},
                     {"groundtruth.png", Png(CodedGt(w, h, 5.0, 8.0, CV_8U))},
                     {"nonocc.png", mask},
                     {"info.txt", "8\n16\n"}})},
      // Known rejections: GT of another size, a missing right view, a truncated image.
      {"middeval3-gt-of-another-size",
       JoinSections({{"im0.png", left},
                     {"im1.png", right},
                     {"calib.txt", calib_m3},
                     {"disp0GT.pfm", EncodePfm(cv::Mat(h + 1, w, CV_32F, cv::Scalar(5.0f)))}}),
       false},
      {"kitti-missing-right", JoinSections({{"image_0/000000_10.png", left},
                                            {"calib/000000.txt", kitti2012}}),
       false},
      {"middlebury2006-truncated-png",
       JoinSections({{"view1.png", left.substr(0, left.size() / 2)}, {"view5.png", right}}),
       false},
  };
  return seeds;
}

}  // namespace stereoloop::fuzz
