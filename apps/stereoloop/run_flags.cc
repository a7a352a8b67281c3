#include "run_flags.h"

#include "stereoloop/experiments/parameter_config.h"

namespace stereoloop::cli {

void AddSceneFlags(CLI::App* app, SceneOptions* options) {
  app->add_option("--scene", options->scene,
                  "Dataset folder (Middlebury, MiddEval3, KITTI layouts) or NAME[:ARGS] of a "
                  "scene source, e.g. synthetic or synthetic:seed=3");
  app->add_option("--frame", options->frame,
                  "Frame id inside a multi-frame dataset (KITTI: 000070)");
  app->add_option_function<double>(
      "--gt-scale", [options](double v) { options->gt_scale = v; },
      "Stored ground-truth value per pixel of disparity, overriding the loader's (e.g. 256)");
  app->add_option("--left", options->left, "Left rectified image (plain files; needs --right)");
  app->add_option("--right", options->right, "Right rectified image (plain files; needs --left)");
  app->add_option("--gt", options->gt,
                  "Ground-truth disparity for --left (PFM, or PNG with --gt-scale)");
  app->add_option("--mask", options->mask,
                  "Mask of pixels the ground truth is evaluated on (255 = yes)");
  app->add_option("--calib", options->calib, "Calibration file for --left/--right (camera model)");
  app->add_option("--horopter-m", options->horopter_m,
                  "Depth band of interest ZMIN:ZMAX in metres (needs a camera model)");
  app->add_option("--horopter-px", options->horopter_px,
                  "Depth band of interest as disparities DMIN:DMAX in pixels");
  app->add_option("--roi", options->roi,
                  "Fixed evaluation region X,Y,W,H in pixels (default: whole image)");
}

void AddMatcherFlags(CLI::App* app, MatcherOptions* options) {
  app->add_option("--matcher", options->matcher,
                  "Matcher name, e.g. opencv-bm (see 'stereoloop plugins')");
  app->add_option("--config", options->config,
                  "stereoloop config file (e.g. a tune's best_config.yaml: matcher, parameters, "
                  "loop, horopter, scene; flags given explicitly win over it) or an OpenCV "
                  "StereoBM/StereoSGBM file (cv::Algorithm::save)");
  app->add_option("--set", options->set,
                  "Parameter NAME=VALUE over the defaults and --config; repeatable")
      ->allow_extra_args(false);
}

void ApplyRunConfigToScene(const RunConfig& config, const CLI::App& app, SceneOptions* scene) {
  experiments::ApplyRunConfigToScene(
      config, app.count("--horopter-m") > 0 || app.count("--horopter-px") > 0, scene);
}

}  // namespace stereoloop::cli
