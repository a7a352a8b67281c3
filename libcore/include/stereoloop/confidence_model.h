// A learned per-pixel confidence: P(|d - gt| <= 2 px | features), from a model file trained by
// experiments/confidence/train. docs/metrics.md has the model, its features and its validation.
#pragma once

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "stereoloop/confidence_features.h"

namespace stereoloop {

class Matcher;
class Observation;

// The command that trains the shipped models; error messages point at it.
inline constexpr const char* kConfidenceTrainCommand = "experiments/confidence/train";

// An additive model over quantised features (boosted decision stumps, compiled to one table per
// feature) followed by an isotonic calibration of its score:
//
//   score(p) = bias + sum_j table_j[bin_j(p)],   P(p) = calibration(score(p)) in [0, 1].
//
// A pixel costs one table look-up per feature, so a 640x480 map is a few milliseconds.
class ConfidenceModel {
 public:
  // What the file says about its making, for reports and the docs.
  struct Provenance {
    std::string command;                   // The command line that trained it.
    std::vector<std::string> fit_scenes;   // Scenes the stumps were fitted on.
    std::vector<std::string> calibration_scenes;  // Held back from the fit; calibrated on.
    long seed = 0;
    long parameter_sets = 0;  // Matcher parameter sets per scene (across the controllers' box).
    long samples = 0;         // Pixels the stumps were fitted on.
    std::string version;      // stereoloop's version.
  };

  ConfidenceModel() = default;
  ConfidenceModel(std::string family, FeatureInputs inputs, std::vector<float> tables, float bias,
                  std::vector<float> calibration_scores,
                  std::vector<float> calibration_probabilities, Provenance provenance);

  // Reads a model file. A missing, truncated or foreign file, or one of another format or
  // feature version, throws IoError naming the file and the training command.
  static ConfidenceModel Load(const std::filesystem::path& path);
  // Writes it atomically (OpenCV FileStorage YAML).
  void Save(const std::filesystem::path& path) const;

  const std::string& family() const { return family_; }
  FeatureInputs inputs() const { return inputs_; }
  const Provenance& provenance() const { return provenance_; }
  int feature_count() const { return feature_count_; }

  // The uncalibrated score of quantised features (feature_count() bin indices).
  float Score(const int* bins) const;
  // The calibrated probability of a score (monotone non-decreasing). Inline: Predict calls it
  // once per pixel.
  float Calibrate(float score) const {
    const float t = (score - lookup_lo_) * lookup_scale_;
    return lookup_[static_cast<std::size_t>(std::clamp(t + 0.5f, 0.0f, kLookUpSize - 1.0f))];
  }

  // P(good) for every valid pixel of `features` (whose inputs must be this model's); 0 at
  // invalid pixels. CV_32FC1, full image size. Parallel over rows.
  cv::Mat Predict(const ConfidenceFeatures& features) const;

 private:
  // Calibration look-up resolution: the score range in this many steps.
  static constexpr int kLookUpSize = 4096;

  void BuildLookUp();

  std::string family_;
  FeatureInputs inputs_ = FeatureInputs::kDisparity;
  int feature_count_ = 0;  // Of inputs_ (ConfidenceFeatureNames).
  std::vector<float> tables_;  // feature_count() x kFeatureBins, row-major.
  float bias_ = 0.0f;
  // Isotonic calibration: probabilities_[k] for scores in [scores_[k], scores_[k+1]); ascending.
  std::vector<float> scores_, probabilities_;
  Provenance provenance_;
  // Calibration on a fine uniform grid of scores, for speed.
  std::vector<float> lookup_;
  float lookup_lo_ = 0.0f, lookup_scale_ = 0.0f;
};

// The model file for a matcher family and inputs: "confidence-bm.yml", "confidence-bm-costs.yml".
std::string ConfidenceModelFileName(const std::string& family, FeatureInputs inputs);

// Where model files are looked up: $STEREOLOOP_MODEL_DIR when set, else the source tree's
// models/ (a build tree), else <libdir>/../share/stereoloop/models of the installation, found
// relative to libstereoloop.so.
std::filesystem::path ConfidenceModelFolder();

// The shipped model for a family and inputs, loaded once per process (thread-safe); throws
// IoError (see Load) or NotFound when the family has no model.
std::shared_ptr<const ConfidenceModel> FindConfidenceModel(const std::string& family,
                                                           FeatureInputs inputs);

// The confidence of an observation: which model it used and the map.
struct ConfidenceMap {
  cv::Mat probability;  // CV_32FC1, P(|d - gt| <= 2 px) at valid pixels, 0 elsewhere.
  std::string model;    // The model file's name.
  FeatureInputs inputs = FeatureInputs::kDisparity;
};

// The inputs an observation allows: with costs when the disparity carries them and the family
// has a cost model.
bool ConfidenceApplicable(const Observation& observation, std::string* why);
ConfidenceMap EstimateConfidence(const Observation& observation);

}  // namespace stereoloop
