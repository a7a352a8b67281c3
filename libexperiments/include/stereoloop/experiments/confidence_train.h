// Training and validating the learned confidence (stereoloop/confidence_model.h): maps from
// across the controllers' parameter box on scenes with ground truth, labelled good where
// |d - gt| <= 2 px; boosted decision stumps (OpenCV's ml::Boost) compiled to per-feature tables;
// an isotonic calibration on scenes held back from the fit; AUC and calibration on test scenes.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "stereoloop/confidence_model.h"
#include "stereoloop/parameter.h"

namespace stereoloop::experiments {

// One scene of a split: a LoadScene spec and the matcher parameters it needs (numDisparities).
struct ConfidenceScene {
  std::string name;  // e.g. "teddy"
  std::string spec;  // e.g. "/data/middlebury2001_2003/teddy"
  ParameterSet parameters;
};

struct ConfidenceTrainOptions {
  std::string family;     // Model family, e.g. "bm" (see Matcher::ConfidenceFamily).
  std::string matcher;    // The registered matcher that makes the maps, e.g. "opencv-bm".
  FeatureInputs inputs = FeatureInputs::kDisparity;
  std::vector<ConfidenceScene> fit, calibration, test;
  // The box the maps are drawn from (actuator box texts, e.g. "uniquenessRatio=0:50") and
  // fixed values on top of each scene's parameters (e.g. speckleRange=4).
  std::vector<std::string> box;
  ParameterSet fixed;
  int parameter_sets = 24;     // Maps per scene: the matcher's defaults plus random box points.
  int pixels_per_map = 1500;   // Labelled pixels sampled per map (GT pixels with an estimate).
  int weak_count = 200;        // Boosted stumps.
  // How the calibration is fitted.
  //  kHeldOut: the stumps on the fit scenes; the calibration on the calibration scenes' scores.
  //  kCrossFitted: the stumps on fit and calibration scenes together; the calibration on
  //  out-of-fold scores, each scene scored by stumps fitted without it (leave one scene out),
  //  so that every score the calibration sees is of a scene held back from its fit, and the
  //  calibration sees every kind of scene of the training split, not two.
  enum class Calibration { kHeldOut, kCrossFitted };
  Calibration calibration_method = Calibration::kHeldOut;
  long seed = 1;
  std::string command;         // The command line, recorded in the model file.
  std::filesystem::path out;   // The model file.
  std::filesystem::path report;  // JSON report (validation); empty: none.

  bool IsValid(std::string* error) const;
};

// Per split of the report: the pixels' AUC of the sparsification curve against its optimum, and
// the calibration.
struct ConfidenceScore {
  long pixels = 0;
  double error_rate = 0.0;   // epsilon: share of bad pixels.
  double auc = 0.0;          // Area under the error rate of the most confident q, q in (0, 1].
  double optimal_auc = 0.0;  // epsilon + (1 - epsilon) ln(1 - epsilon).
  double ece = 0.0;          // Expected calibration error over 10 equal-width bins.
  std::vector<double> bin_predicted, bin_observed;  // Reliability diagram (10 bins).
  std::vector<long> bin_count;
};

struct ConfidenceTrainSummary {
  ConfidenceModel model;
  long fit_samples = 0, calibration_samples = 0;
  // The calibration split's score is of out-of-fold probabilities when cross-fitted.
  double compiled_max_difference = 0.0;  // |table score - Boost's raw output| over the fit set.
  ConfidenceScore fit, calibration, test;
  std::vector<std::pair<std::string, ConfidenceScore>> test_scenes;
  double seconds = 0.0;
};

// Trains, calibrates, validates and writes the model (and the report). `log` (may be null) gets
// one line per stage; a terminal gets a progress bar.
ConfidenceTrainSummary TrainConfidence(const ConfidenceTrainOptions& options, std::ostream* log);

// Reads ConfidenceTrainOptions from a JSON spec (experiments/confidence/*.json); scene paths are
// relative to `data_dir`. Throws InvalidArgument naming the bad key.
ConfidenceTrainOptions ReadConfidenceSpec(const std::filesystem::path& spec,
                                          const std::filesystem::path& data_dir);

// Pool-adjacent-violators: the non-decreasing step function of score that fits the 0/1 labels
// best in least squares. Returns the lower score bound of each step and its probability.
void FitIsotonic(std::vector<std::pair<float, float>> score_label, std::vector<float>* scores,
                 std::vector<float>* probabilities);

// Replaces a feature's kFeatureBins-entry score table by its least-squares straight line over the
// bins, each bin weighted by its sample count (`counts`, kFeatureBins entries); bins without
// samples take the line too. With no samples the table stays. Training applies it to the
// block-size table (docs/metrics.md, "Model").
void FitTableToLine(const std::vector<long>& counts, float* table);

// The sparsification AUC, its optimum and the calibration of probabilities against labels.
ConfidenceScore ScoreConfidence(const std::vector<float>& probability,
                                const std::vector<unsigned char>& good);

}  // namespace stereoloop::experiments
