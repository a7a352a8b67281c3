// The scene flags shared by every subcommand that works on a stereo pair.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "stereoloop/horopter.h"
#include "stereoloop/stereo_pair.h"

namespace stereoloop::experiments {

struct SceneOptions {
  // --scene: a dataset folder in any supported layout, or NAME[:ARGS] of a registered scene
  // source ("synthetic", "synthetic:seed=3"). Exclusive with --left/--right.
  std::string scene;
  // --frame: frame id inside a dataset that holds several ("000070" for KITTI); empty = the
  // loader's default.
  std::string frame;
  // --gt-scale: stored ground-truth value per pixel of disparity (> 0), overriding the loader's
  // inferred scale (e.g. 256 for KITTI, 4 for teddy).
  std::optional<double> gt_scale;
  // Plain files, loaded by the "files" scene source. --left and --right go together; --gt,
  // --mask and --calib need them.
  std::string left, right, gt, mask, calib;
  // --horopter-m ZMIN:ZMAX (metres, needs a camera) or --horopter-px DMIN:DMAX (disparities);
  // at most one. Neither: the scene's default band if it has one, else no horopter.
  std::string horopter_m, horopter_px;
  // --roi X,Y,W,H: fixed evaluation region [px], inside the image; empty = the whole image.
  std::string roi;

  // Checks flag combinations and syntax that need no file; false with a message otherwise.
  // `source_required` = false lets a command take its pairs elsewhere (track --sequence): then
  // giving no --scene or --left/--right is fine.
  bool IsValid(std::string* error, bool source_required = true) const;
  // True when --scene or --left/--right was given.
  bool HasSource() const { return !scene.empty() || !left.empty() || !right.empty(); }
};

// A loaded scene with the horopter and ROI the flags asked for.
struct Scene {
  StereoPair pair;
  std::optional<Horopter> horopter;
  bool horopter_from_flags = false;  // True when --horopter-m/--horopter-px gave it.
  std::string horopter_origin;       // "--horopter-px", "--horopter-m", "scene default" or "".
  cv::Rect roi;                      // Evaluation ROI, inside the image.

  // "d 20.0..60.0 px (scene default)" or "none (every valid pixel is segmented)".
  std::string DescribeHoropter() const;
};

// Loads the scene (printing the loader's notes as "note: ..." lines on stderr) and resolves the
// horopter and ROI. Throws stereoloop errors naming the problem.
Scene LoadSceneFromOptions(const SceneOptions& options);
// The horopter and ROI the flags ask for, resolved for a pair loaded elsewhere (a frame of a
// sequence); LoadSceneFromOptions ends with this. Throws like it.
Scene MakeScene(const SceneOptions& options, StereoPair pair);

// Parses "X,Y,W,H" (non-negative integers, W and H > 0); throws UsageError.
cv::Rect ParseRoi(const std::string& text);

}  // namespace stereoloop::experiments
