#include "stereoloop/observation.h"

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "stereoloop/error.h"

namespace stereoloop {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::string SizeText(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

std::string SceneText(const StereoPair& pair) {
  return pair.name.empty() ? std::string("this stereo pair") : "scene '" + pair.name + "'";
}

// The evaluation ROI clipped to the image; an empty ROI means the whole image.
cv::Rect EvaluationRoi(const Disparity& disparity) {
  const cv::Rect image(0, 0, disparity.value.cols, disparity.value.rows);
  return disparity.roi.area() > 0 ? (disparity.roi & image) : image;
}

const Camera& RequireCamera(const StereoPair& pair, const char* what) {
  if (!pair.camera) {
    throw InvalidArgument(std::string(what) + " needs a camera model, and " + SceneText(pair) +
                          " has none: give a calibration (focal length, baseline), or use "
                          "metrics that work in disparity units");
  }
  return *pair.camera;
}

}  // namespace

Observation::Observation(const StereoPair& pair, Disparity disparity,
                         std::optional<Horopter> horopter, std::optional<MatchSource> source)
    : pair_(&pair),
      disparity_(std::move(disparity)),
      horopter_(std::move(horopter)),
      source_(std::move(source)) {
  const Disparity& d = disparity_;
  if (d.value.type() != CV_32FC1 || d.valid.type() != CV_8UC1 || d.value.size() != d.valid.size()) {
    throw InvalidArgument(
        "Observation: the disparity must be CV_32FC1 with a CV_8UC1 validity mask of the same "
        "size");
  }
  if (!pair.left.empty() && pair.size() != d.size()) {
    throw InvalidArgument("Observation: the disparity map is " + SizeText(d.size()) + " but " +
                          SceneText(pair) + " is " + SizeText(pair.size()) +
                          "; compute the disparity on the pair it is evaluated with");
  }
}

cv::Rect Observation::EvaluationRegion() const { return EvaluationRoi(disparity_); }

const cv::Mat& Observation::ValidMask() const {
  if (!valid_mask_.empty() || disparity_.value.empty()) return valid_mask_;
  const cv::Rect roi = EvaluationRoi(disparity_);
  cv::Mat mask = cv::Mat::zeros(disparity_.size(), CV_8UC1);
  // A pixel flagged valid with a non-finite value is a matcher bug; it is treated as missing so
  // that no metric sees a NaN disparity.
  for (int y = roi.y; y < roi.y + roi.height; ++y) {
    const float* v = disparity_.value.ptr<float>(y);
    const uchar* ok = disparity_.valid.ptr<uchar>(y);
    uchar* out = mask.ptr<uchar>(y);
    for (int x = roi.x; x < roi.x + roi.width; ++x) {
      out[x] = (ok[x] != 0 && std::isfinite(v[x])) ? 255 : 0;
    }
  }
  valid_mask_ = mask;
  return valid_mask_;
}

const cv::Mat& Observation::Depth() const {
  if (!depth_.empty()) return depth_;
  const Camera& camera = RequireCamera(*pair_, "depth");
  const cv::Mat& valid = ValidMask();
  cv::Mat depth(disparity_.size(), CV_32FC1, cv::Scalar(kNaN));
  for (int y = 0; y < depth.rows; ++y) {
    const float* d = disparity_.value.ptr<float>(y);
    const uchar* ok = valid.ptr<uchar>(y);
    float* z = depth.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      // +inf where d + doffs <= 0 (at or beyond infinity), as Camera::DepthFromDisparity says.
      if (ok[x]) z[x] = static_cast<float>(camera.DepthFromDisparity(d[x]));
    }
  }
  depth_ = depth;
  return depth_;
}

const cv::Mat& Observation::Points() const {
  if (!points_.empty()) return points_;
  const Camera& camera = RequireCamera(*pair_, "3-D points");
  const cv::Mat& valid = ValidMask();

  // Eq. 13 on the valid pixels only: [X Y Z W]^T = Q [x y d 1]^T, point = (X, Y, Z) / W.
  // Pixels with d + doffs <= 0 (W <= 0: at or beyond infinity) have no finite point.
  std::vector<cv::Point> pixels;
  std::vector<cv::Vec3d> homogeneous;
  pixels.reserve(cv::countNonZero(valid));
  homogeneous.reserve(pixels.capacity());
  for (int y = 0; y < valid.rows; ++y) {
    const float* d = disparity_.value.ptr<float>(y);
    const uchar* ok = valid.ptr<uchar>(y);
    for (int x = 0; x < valid.cols; ++x) {
      if (ok[x] && d[x] + camera.doffs_px > 0.0) {
        pixels.emplace_back(x, y);
        homogeneous.emplace_back(x, y, d[x]);
      }
    }
  }
  cv::Mat points(disparity_.size(), CV_32FC3, cv::Scalar::all(kNaN));
  if (!homogeneous.empty()) {
    std::vector<cv::Vec3d> reprojected;
    cv::perspectiveTransform(homogeneous, reprojected, cv::Mat(camera.Q()));
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      points.at<cv::Vec3f>(pixels[i]) = cv::Vec3f(reprojected[i]);
    }
  }
  points_ = points;
  return points_;
}

const cv::Mat& Observation::HoropterMask() const {
  if (!horopter_mask_.empty()) return horopter_mask_;
  const cv::Mat& valid = ValidMask();
  if (!horopter_) {
    horopter_mask_ = valid;  // Every valid disparity is inside the search range's band.
    return horopter_mask_;
  }
  cv::Mat mask = cv::Mat::zeros(valid.size(), CV_8UC1);
  for (int y = 0; y < valid.rows; ++y) {
    const float* d = disparity_.value.ptr<float>(y);
    const uchar* ok = valid.ptr<uchar>(y);
    uchar* out = mask.ptr<uchar>(y);
    for (int x = 0; x < valid.cols; ++x) {
      // Horopter::Contains compares in double, inclusive at both ends.
      out[x] = (ok[x] && horopter_->Contains(d[x])) ? 255 : 0;
    }
  }
  horopter_mask_ = mask;
  return horopter_mask_;
}

const cv::Mat& Observation::GroundTruthMask() const {
  if (!gt_mask_.empty()) return gt_mask_;
  if (!pair_->ground_truth) {
    throw InvalidArgument("ground-truth metrics need ground truth, and " + SceneText(*pair_) +
                          " has none: use a dataset scene with GT, or GT-free metrics");
  }
  const cv::Mat evaluation = pair_->ground_truth->EvaluationMask();
  if (evaluation.size() != disparity_.size()) {
    throw InvalidArgument("the ground truth of " + SceneText(*pair_) + " is " +
                          SizeText(evaluation.size()) + " but the disparity map is " +
                          SizeText(disparity_.size()));
  }
  const cv::Rect roi = EvaluationRoi(disparity_);
  cv::Mat mask = cv::Mat::zeros(evaluation.size(), CV_8UC1);
  evaluation(roi).copyTo(mask(roi));
  gt_mask_ = mask;
  return gt_mask_;
}

void Observation::set_source(MatchSource source) {
  source_ = std::move(source);
  right_disparity_.reset();
  confidence_.reset();
}

const Disparity& Observation::RightDisparity() const {
  if (right_disparity_) return *right_disparity_;
  if (!has_source()) {
    throw InvalidArgument(
        "the right view's disparity needs the matcher that produced the left one, and this "
        "observation of " + SceneText(*pair_) + " has none: build the Observation with a "
        "MatchSource (the matcher and its parameters)");
  }
  // The mirrored, swapped pair: only the images (no camera, no GT: they describe the left view).
  StereoPair mirrored;
  mirrored.name = pair_->name.empty() ? std::string("right view (mirrored)")
                                      : pair_->name + " (right view, mirrored)";
  cv::flip(pair_->right, mirrored.left, 1);
  cv::flip(pair_->left, mirrored.right, 1);
  std::unique_ptr<Matcher> fresh;
  Matcher* matcher = source_->right_matcher;
  if (matcher == nullptr) {
    fresh = source_->matcher->Clone();
    matcher = fresh.get();
  }
  const Disparity flipped = matcher->Compute(mirrored, source_->parameters);
  Disparity right;
  cv::flip(flipped.value, right.value, 1);
  cv::flip(flipped.valid, right.valid, 1);
  const cv::Rect roi = EvaluationRoi(disparity_);
  right.roi = cv::Rect(disparity_.value.cols - roi.x - roi.width, roi.y, roi.width, roi.height);
  right_disparity_ = std::move(right);
  return *right_disparity_;
}

const ConfidenceMap& Observation::Confidence() const {
  if (!confidence_) confidence_ = EstimateConfidence(*this);
  return *confidence_;
}

const cv::Mat& Observation::UndecidedConfidence() const {
  if (!undecided_confidence_.empty()) return undecided_confidence_;
  if (!has_source()) {
    throw InvalidArgument("the undecided map's confidence needs the matcher that produced the "
                          "disparity, and this observation has none");
  }
  const ParameterSet undecided = source_->matcher->Undecided(source_->parameters);
  const std::unique_ptr<Matcher> matcher = source_->matcher->Clone();
  Disparity dense = matcher->Compute(*pair_, undecided);
  dense.roi = disparity_.roi;
  const Observation o(*pair_, std::move(dense), horopter_,
                      MatchSource{matcher.get(), undecided, source_->right_matcher});
  undecided_confidence_ = o.Confidence().probability;
  return undecided_confidence_;
}

}  // namespace stereoloop
