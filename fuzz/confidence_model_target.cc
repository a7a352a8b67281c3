// Target "confidence-model": learned confidence model files (models/confidence-*.yml), read by
// ConfidenceModel::Load as every command that uses the confidence metrics does. Oracle: a loaded
// model's scores are finite and its calibrated probabilities lie in [0, 1].
#include <cmath>
#include <stdexcept>
#include <vector>

#include "fuzz_input.h"
#include "fuzz_target.h"
#include "stereoloop/confidence_model.h"
#include "stereoloop/io.h"

namespace stereoloop::fuzz {

void FuzzConfidenceModel(std::string_view input) {
  const auto file = WriteFile(FreshScratchFolder(), "confidence-bm.yml", input);
  const ConfidenceModel model = ConfidenceModel::Load(file);
  std::vector<int> bins(static_cast<std::size_t>(model.feature_count()), 0);
  for (int b : {0, kFeatureBins / 2, kFeatureBins - 1}) {
    for (int& v : bins) v = b;
    const float score = model.Score(bins.data());
    const float p = model.Calibrate(score);
    if (!std::isfinite(score) || !(p >= 0.0f && p <= 1.0f)) {
      throw std::logic_error("a loaded confidence model gives a score or probability out of range");
    }
  }
}

namespace {

// A model file as ConfidenceModel::Save writes it, for `inputs`.
std::string ModelText(FeatureInputs inputs) {
  const int n = static_cast<int>(ConfidenceFeatureNames(inputs).size());
  std::vector<float> tables(static_cast<std::size_t>(n * kFeatureBins), 0.0f);
  for (int b = 0; b < kFeatureBins; ++b) tables[static_cast<std::size_t>(b)] = -0.1f * b;
  ConfidenceModel::Provenance provenance;
  provenance.command = "seed";
  provenance.fit_scenes = {"a"};
  provenance.calibration_scenes = {"b"};
  const ConfidenceModel model("bm", inputs, tables, 1.0f, {-2.0f, 0.0f, 0.5f},
                              {0.1f, 0.6f, 0.95f}, provenance);
  const auto path = FreshScratchFolder() / "seed.yml";
  model.Save(path);
  return ReadTextFile(path);
}

}  // namespace

std::vector<Seed> ConfidenceModelSeeds() {
  const std::string text = ModelText(FeatureInputs::kDisparity);
  return {
      {"model.yml", text},
      {"model-costs.yml", ModelText(FeatureInputs::kDisparityAndCosts)},
      {"truncated.yml", text.substr(0, text.size() / 2), false},
      {"foreign.yml", "%YAML:1.0\n---\nopencv_ml_boost:\n   format: 3\n", false},
  };
}

}  // namespace stereoloop::fuzz
