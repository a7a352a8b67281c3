#include "stereoloop/experiments/run_fingerprint.h"

#include <opencv2/core.hpp>

#include "stereoloop/experiments/evaluation_journal.h"

namespace stereoloop::experiments {

namespace {

// Type, size and pixels row by row (a Mat need not be continuous); null for an empty one.
Json ImageHash(const cv::Mat& image) {
  if (image.empty()) return nullptr;
  const int header[3] = {image.type(), image.rows, image.cols};
  std::uint64_t h = Fnv1a(header, sizeof header);
  const std::size_t row_bytes = image.cols * image.elemSize();
  for (int r = 0; r < image.rows; ++r) h = Fnv1a(image.ptr(r), row_bytes, h);
  return Hex64(h);
}

}  // namespace

Json SceneFingerprintJson(const SceneOptions& options, const Scene& scene) {
  const StereoPair& pair = scene.pair;
  Json out = {{"name", pair.name},
              {"image_size", {pair.size().width, pair.size().height}},
              {"left", ImageHash(pair.left)},
              {"right", ImageHash(pair.right)}};
  if (pair.ground_truth) {
    out["ground_truth"] = {{"disparity", ImageHash(pair.ground_truth->disparity)},
                           {"valid", ImageHash(pair.ground_truth->valid)},
                           {"nonoccluded", ImageHash(pair.ground_truth->nonoccluded)}};
  } else {
    out["ground_truth"] = nullptr;
  }
  if (pair.camera) {
    const Camera& c = *pair.camera;
    out["camera"] = {{"focal_px", EvaluationJournal::Number(c.focal_px)},
                     {"baseline_m", EvaluationJournal::Number(c.baseline_m)},
                     {"cx", EvaluationJournal::Number(c.cx)},
                     {"cy", EvaluationJournal::Number(c.cy)},
                     {"doffs_px", EvaluationJournal::Number(c.doffs_px)}};
  } else {
    out["camera"] = nullptr;
  }
  out["max_disparity_hint"] =
      pair.max_disparity_hint ? EvaluationJournal::Number(*pair.max_disparity_hint) : Json();
  out["horopter"] = HoropterJson(scene);
  out["roi"] = RoiJson(scene.roi);
  out["frame"] = options.frame;
  out["gt_scale"] = options.gt_scale ? EvaluationJournal::Number(*options.gt_scale) : Json();
  return out;
}

Json FramesFingerprintJson(const std::vector<StereoPair>& frames) {
  Json out = Json::array();
  for (const StereoPair& f : frames) {
    out.push_back({{"left", ImageHash(f.left)},
                   {"right", ImageHash(f.right)},
                   {"ground_truth", f.ground_truth ? ImageHash(f.ground_truth->disparity) : Json()}});
  }
  return out;
}

}  // namespace stereoloop::experiments
