// The matcher plugin interface: a rectified pair and parameters in, a disparity map out.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "stereoloop/decision_batch.h"
#include "stereoloop/disparity.h"
#include "stereoloop/parameter.h"
#include "stereoloop/stereo_pair.h"

namespace stereoloop {

// One parameter of ROS 2 stereo_image_proc's disparity node, with the type ROS declares for it.
struct RosParameter {
  enum class Type { kInteger, kDouble, kBool };
  std::string name;  // e.g. "uniqueness_ratio"
  Type type = Type::kInteger;
  double value = 0.0;
};

class Matcher {
 public:
  virtual ~Matcher() = default;

  // The parameters this matcher accepts, with OpenCV's names, domains and defaults.
  virtual const ParameterSpec& Spec() const = 0;

  // Computes the left view's disparity. `params` may be partial: missing names take their
  // defaults. Validates against Spec() (including image-size rules) and throws InvalidArgument
  // naming the violated rule; OpenCV failures are rethrown as ComputeError with the parameters.
  // The result's roi is the whole image. Its maps may share memory with the matcher's caches
  // and with earlier results: read-only (see Disparity).
  // Not re-entrant: give each thread its own instance (Clone()).
  virtual Disparity Compute(const StereoPair& pair, const ParameterSet& params) = 0;

  // A fresh, independent instance with the same configuration.
  virtual std::unique_ptr<Matcher> Clone() const = 0;

  // Exports: the same parameters in the formats robot software reads. Matchers without such a
  // format keep the defaults (false / empty).
  //
  // Writes OpenCV FileStorage YAML that cv::Algorithm::load<cv::StereoBM> (or StereoSGBM) reads
  // back to exactly these parameters; returns false when the matcher has no OpenCV counterpart.
  virtual bool WriteOpenCvYaml(const ParameterSet& params,
                               const std::filesystem::path& path) const {
    (void)params;
    (void)path;
    return false;
  }
  // The parameters of ROS 2 stereo_image_proc's disparity node that reproduce these settings;
  // empty when there is no mapping.
  virtual std::vector<RosParameter> Ros2Parameters(const ParameterSet& params) const {
    (void)params;
    return {};
  }

  // True when Compute fills Disparity::uniqueness_margin (the matcher keeps its costs), so that
  // callers choosing metrics before any run (`match`, `sweep`: "every applicable metric") can
  // tell whether uniqueness-margin applies.
  virtual bool ProvidesUniquenessMargin() const { return false; }

  // The family of the learned confidence models that fit this matcher's maps ("bm" for
  // opencv-bm and fast-bm, whose maps are the same, "sgbm"); empty when none was trained
  // (then the confidence metrics do not apply). See stereoloop/confidence_model.h.
  virtual std::string ConfidenceFamily() const { return {}; }

  // Asks a matcher that keeps its costs to also take the right view's winner from them
  // (Disparity::cost_right_disparity) in later Computes, or to stop. It costs time in the search
  // (fast-bm: about 40 %, docs/performance.md), and saves the confidence's mirrored second run,
  // so callers turn it on when their metrics read it (MetricInfo::uses_cost_right_view;
  // EnableCostRightViewFor). Returns whether the matcher can; the default cannot.
  virtual bool SetCostRightView(bool on) {
    (void)on;
    return false;
  }

  // Batch decisions (stereoloop/decision_batch.h). The parameters that the points of one batch
  // may differ in: those the matcher's last stage reads, decided per pixel on a stored search
  // (fast-bm: uniquenessRatio, textureThreshold, disp12MaxDiff, speckleWindowSize,
  // speckleRange). Empty, the default: the matcher has no batch decisions.
  virtual std::vector<std::string> DecisionParameters() const { return {}; }
  // Decides `points` on `pair` together: one content hash and one look-up of the stored stages
  // for all of them; a point's map is then made when asked (DecisionBatch::Map), and a batch
  // whose points differ only in their masks sums per-pixel terms for all of them in one pass
  // (DecisionBatch::SumValid). The points may be partial (defaults fill them) and must agree on
  // every parameter outside DecisionParameters(); each is validated as Compute validates. Throws
  // InvalidArgument when they do not agree, when `points` is empty, or when the matcher has no
  // batch decisions (the default). Not re-entrant, as Compute; the batch must not outlive the
  // pair.
  virtual std::unique_ptr<DecisionBatch> DecideBatch(const StereoPair& pair,
                                                     const std::vector<ParameterSet>& points);
  // `params` with every decision parameter at the value that rejects no searched pixel (fast-bm:
  // no texture or uniqueness test, no left-right check, no speckle filter): the undecided map
  // whose pixels every point of a batch on that search selects from, with the same values.
  // Throws InvalidArgument when the matcher has no batch decisions (the default).
  virtual ParameterSet Undecided(const ParameterSet& params) const;
};

// The points of a batch as DecideBatch implementations check them: each completed with the spec's
// defaults and validated for `size` (InvalidArgument naming the point and the rule), and all
// agreeing on the parameters outside `matcher.DecisionParameters()` (InvalidArgument naming the
// first parameter that differs). Throws InvalidArgument for an empty batch.
std::vector<ParameterSet> CompleteBatchPoints(const Matcher& matcher, cv::Size size,
                                              const std::vector<ParameterSet>& points);

// Turns the cost right view on in `matcher` when one of the registered metrics `metric_names`
// reads it (MetricInfo::uses_cost_right_view). Returns whether it is on. Unknown names throw
// NotFound as MetricRegistry does.
bool EnableCostRightViewFor(Matcher& matcher, const std::vector<std::string>& metric_names);

}  // namespace stereoloop
