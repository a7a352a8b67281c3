#include "stereoloop/experiments/scene_options.h"

#include <cstdio>
#include <iostream>
#include <sstream>

#include "stereoloop/error.h"
#include "stereoloop/text.h"
#include "stereoloop/error.h"
#include "stereoloop/scene.h"

namespace stereoloop::experiments {

bool SceneOptions::IsValid(std::string* error, bool source_required) const {
  std::string why;
  const bool files = !left.empty() || !right.empty();
  if (!scene.empty() && files) {
    why = "give either --scene or --left/--right, not both";
  } else if (scene.empty() && !files && source_required) {
    why = "no scene: give --scene SPEC (a dataset folder or e.g. synthetic) or --left F --right F";
  } else if (files && left.empty()) {
    why = "--right needs --left (the left image of the pair)";
  } else if (files && right.empty()) {
    why = "--left needs --right (the right image of the pair)";
  } else if (!files && (!gt.empty() || !mask.empty() || !calib.empty())) {
    why = std::string(!gt.empty() ? "--gt" : !mask.empty() ? "--mask" : "--calib") +
          " goes with --left/--right; a --scene dataset brings its own";
  } else if (files && !frame.empty()) {
    why = "--frame goes with --scene (a dataset with several frames)";
  } else if (gt_scale && !(*gt_scale > 0.0)) {
    why = "--gt-scale " + std::to_string(*gt_scale) + ": must be > 0";
  } else if (!horopter_m.empty() && !horopter_px.empty()) {
    why = "give at most one of --horopter-m and --horopter-px";
  } else if (!roi.empty()) {
    try {
      ParseRoi(roi);
    } catch (const Error& e) {
      why = e.what();
    }
  }
  // The disparity band's syntax needs no camera, so it is checked before any file is read.
  if (why.empty() && !horopter_px.empty()) {
    try {
      Horopter::ParsePixels(horopter_px);
    } catch (const Error& e) {
      why = e.what();
    }
  }
  if (why.empty()) return true;
  if (error) *error = why;
  return false;
}

cv::Rect ParseRoi(const std::string& text) {
  std::istringstream in(text);
  int v[4];
  char sep[3];
  const bool ok = static_cast<bool>(in >> v[0] >> sep[0] >> v[1] >> sep[1] >> v[2] >> sep[2] >>
                                    v[3]) &&
                  sep[0] == ',' && sep[1] == ',' && sep[2] == ',' && (in >> std::ws).eof();
  if (!ok) throw UsageError("--roi '" + text + "': expected X,Y,W,H (four integers, e.g. 0,0,320,240)");
  if (v[0] < 0 || v[1] < 0 || v[2] <= 0 || v[3] <= 0) {
    throw UsageError("--roi '" + text + "': X and Y must be >= 0 and W, H > 0");
  }
  return {v[0], v[1], v[2], v[3]};
}

std::string Scene::DescribeHoropter() const {
  if (!horopter) return "none (every valid pixel is segmented)";
  return horopter->Describe() + " (" + horopter_origin + ")";
}

Scene LoadSceneFromOptions(const SceneOptions& options) {
  SceneRequest request;
  if (!options.frame.empty()) request.frame = options.frame;
  request.gt_scale = options.gt_scale;
  StereoPair pair;
  if (!options.scene.empty()) {
    pair = LoadScene(options.scene, request);
  } else {
    request.left = options.left;
    request.right = options.right;
    request.gt = options.gt;
    request.mask = options.mask;
    request.calib = options.calib;
    pair = LoadScene("files", request);
  }
  for (const auto& note : pair.notes) std::cerr << "note: " << note << "\n";
  return MakeScene(options, std::move(pair));
}

Scene MakeScene(const SceneOptions& options, StereoPair pair_in) {
  Scene scene;
  scene.pair = std::move(pair_in);
  const StereoPair& pair = scene.pair;
  if (!options.horopter_m.empty()) {
    scene.horopter = Horopter::ParseMetres(options.horopter_m,
                                           pair.camera ? &*pair.camera : nullptr);
    scene.horopter_from_flags = true;
    scene.horopter_origin = "--horopter-m";
  } else if (!options.horopter_px.empty()) {
    scene.horopter = Horopter::ParsePixels(options.horopter_px);
    scene.horopter_from_flags = true;
    scene.horopter_origin = "--horopter-px";
  } else if (pair.default_horopter_px) {
    scene.horopter = Horopter::FromPixels((*pair.default_horopter_px)[0],
                                          (*pair.default_horopter_px)[1]);
    scene.horopter_origin = "scene default";
  }

  const cv::Rect image(0, 0, pair.size().width, pair.size().height);
  scene.roi = options.roi.empty() ? image : ParseRoi(options.roi);
  if ((scene.roi & image) != scene.roi) {
    throw InvalidArgument("--roi " + options.roi + " does not lie inside the " +
                          std::to_string(image.width) + "x" + std::to_string(image.height) +
                          " image of scene '" + pair.name + "'");
  }
  return scene;
}

}  // namespace stereoloop::experiments
