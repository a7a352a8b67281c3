// A disparity map together with everything metrics share, computed once and on demand.
#pragma once

#include <optional>

#include <opencv2/core.hpp>

#include "stereoloop/confidence_model.h"
#include "stereoloop/disparity.h"
#include "stereoloop/horopter.h"
#include "stereoloop/matcher.h"
#include "stereoloop/parameter.h"
#include "stereoloop/stereo_pair.h"

namespace stereoloop {

// The matcher run that produced an observation's disparity, so that metrics can run it again
// (e.g. on the mirrored pair for a genuine left-right check).
struct MatchSource {
  const Matcher* matcher = nullptr;  // Not owned; must outlive the Observation. Only Clone()d.
  ParameterSet parameters;           // The parameters of the run (missing ones: defaults).
  // Optional, not owned: a Clone() of `matcher` that runs the mirrored pair
  // (Observation::RightDisparity) instead of a fresh clone per observation, so that its buffers
  // are reused (a fresh cv::StereoBM costs about a BM compute of allocation on its first run).
  // Used by one thread at a time; must outlive the Observation.
  Matcher* right_matcher = nullptr;
};

// Derived quantities are computed lazily on first use and cached, so ten metrics that all need
// the horopter mask segment the image once. Not thread-safe: use one Observation per thread.
// The pair must outlive the Observation.
class Observation {
 public:
  // Without a horopter, the segmentation band is every valid disparity (the whole search range).
  Observation(const StereoPair& pair, Disparity disparity,
              std::optional<Horopter> horopter = std::nullopt,
              std::optional<MatchSource> source = std::nullopt);

  const StereoPair& pair() const { return *pair_; }
  const Disparity& disparity() const { return disparity_; }
  const std::optional<Horopter>& horopter() const { return horopter_; }
  bool has_ground_truth() const { return pair_->ground_truth.has_value(); }
  bool has_camera() const { return pair_->camera.has_value(); }
  // The matcher run behind the disparity, when the caller gave it (see MatchSource).
  const std::optional<MatchSource>& source() const { return source_; }
  bool has_source() const { return source_.has_value() && source_->matcher != nullptr; }
  // Sets the source (clears a right disparity computed from an earlier one).
  void set_source(MatchSource source);

  // The evaluation ROI of the disparity clipped to the image (the whole image when it has none).
  cv::Rect EvaluationRegion() const;
  // Valid pixels inside the evaluation ROI, CV_8UC1 (255 = valid), full image size.
  const cv::Mat& ValidMask() const;
  // Depth Z [m], CV_32FC1, NaN where invalid. Needs a camera (throws InvalidArgument otherwise).
  const cv::Mat& Depth() const;
  // 3-D points by the paper's eq. 13, CV_32FC3 [m], NaN where invalid. Needs a camera.
  const cv::Mat& Points() const;
  // The horopter segmentation I_th: valid pixels in the ROI whose disparity lies in the horopter
  // band, CV_8UC1 (255 = segmented).
  const cv::Mat& HoropterMask() const;
  // Ground-truth pixels inside the ROI that GT metrics count (GroundTruth::EvaluationMask()).
  // Throws InvalidArgument when the pair has no ground truth.
  const cv::Mat& GroundTruthMask() const;
  // The right view's disparity in the same sign convention (right pixel xr matches left pixel
  // xr + d), from a Clone() of the source matcher with the same parameters on the swapped,
  // horizontally mirrored pair (mirrored right image as the left view, mirrored left as the
  // right), mirrored back. Mirroring maps a right-view disparity d onto a positive left-view
  // disparity d of the mirrored pair, so minDisparity and numDisparities keep their meaning and
  // range. The ROI is the left disparity's, mirrored. Computed once; throws InvalidArgument when
  // there is no source, and whatever the matcher throws.
  const Disparity& RightDisparity() const;
  // The learned per-pixel confidence P(|d - gt| <= 2 px) of the valid pixels
  // (stereoloop/confidence_model.h), computed once. Needs a source whose matcher has a
  // confidence family; throws InvalidArgument otherwise and IoError for a bad model file.
  const ConfidenceMap& Confidence() const;
  // The confidence of the source's undecided map (Matcher::Undecided: the same search with no
  // decision test applied), CV_32FC1, 0 where that map has no pixel: one value per pixel of the
  // search, the same whatever the decision parameters. Computed once (on a Clone() of the source
  // matcher, which for fast-bm shares its stage cache); needs a source whose matcher has batch
  // decisions and a confidence family, and throws InvalidArgument otherwise.
  const cv::Mat& UndecidedConfidence() const;

 private:
  const StereoPair* pair_;
  Disparity disparity_;
  std::optional<Horopter> horopter_;
  std::optional<MatchSource> source_;
  mutable std::optional<Disparity> right_disparity_;
  mutable std::optional<ConfidenceMap> confidence_;
  mutable cv::Mat undecided_confidence_;
  mutable cv::Mat valid_mask_, depth_, points_, horopter_mask_, gt_mask_;
};

}  // namespace stereoloop
