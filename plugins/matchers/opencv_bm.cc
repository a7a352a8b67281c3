// "opencv-bm": cv::StereoBM (Konolige's block matching) behind the Matcher interface.
//
// Every parameter of cv::StereoBM is exposed with OpenCV 4.6's names, checks and create()
// defaults. Bounds that OpenCV does not impose are ours, chosen so that a controller has a finite
// box; each help line says which is which. Not exposed:
//  - smallerBlockSize: OpenCV 4.6 ignores it (the setter does nothing, the getter returns 0);
//  - ROI1/ROI2: rectification ROIs, a property of the images rather than a tuning knob; left
//    empty (whole image), as after StereoBM::read.
#include <algorithm>
#include <memory>
#include <opencv2/calib3d.hpp>

#include "matchers/fast_bm.h"
#include "matchers/opencv_common.h"
#include "matchers/opencv_export.h"
#include "stereoloop/error.h"
#include "stereoloop/matcher.h"
#include "stereoloop/registry.h"

namespace stereoloop::matchers {
namespace {

constexpr const char* kOpenCvBmName = "opencv-bm";

const ParameterSpec& BmSpec() {
  static const ParameterSpec spec = MakeBmSpec(kOpenCvBmName);
  return spec;
}

// Sets every parameter of the spec on `bm` (`v` complete and valid).
void Configure(const ParameterSet& v, cv::StereoBM* bm) {
  bm->setMinDisparity(IntValue(v, "minDisparity"));
  bm->setNumDisparities(IntValue(v, "numDisparities"));
  bm->setBlockSize(IntValue(v, "blockSize"));
  bm->setSpeckleWindowSize(IntValue(v, "speckleWindowSize"));
  bm->setSpeckleRange(IntValue(v, "speckleRange"));
  bm->setDisp12MaxDiff(IntValue(v, "disp12MaxDiff"));
  bm->setPreFilterType(IntValue(v, "preFilterType"));
  bm->setPreFilterSize(IntValue(v, "preFilterSize"));
  bm->setPreFilterCap(IntValue(v, "preFilterCap"));
  bm->setTextureThreshold(IntValue(v, "textureThreshold"));
  bm->setUniquenessRatio(IntValue(v, "uniquenessRatio"));
}

// OpenCV's own threads are left as they are: a parallel sweep runs one matcher per TBB worker,
// and OpenCV's parallel_for_ then runs nested, i.e. serially, inside each worker.
class OpenCvBm final : public Matcher {
 public:
  OpenCvBm() : bm_(cv::StereoBM::create()) {}

  const ParameterSpec& Spec() const override { return BmSpec(); }

  Disparity Compute(const StereoPair& pair, const ParameterSet& params) override {
    const ParameterSpec& spec = Spec();
    const ParameterSet v = spec.Complete(params);
    CheckPairForOpenCv(kOpenCvBmName, pair);
    spec.CheckValid(v, pair.size());

    // Every setter on every call: the instance carries no configuration between calls.
    Configure(v, bm_.get());

    // 16-bit fixed-point output: float output together with the speckle filter throws in BM.
    //
    // OpenCV 4.6's BM writes minDisparity columns past the end of each row when minDisparity > 0.
    // In a continuous output those land on the next row's first columns, and on the row below
    // the valid region nothing overwrites them: spurious disparities at the left border. The
    // output is therefore a view into rows padded by minDisparity columns, which take the spill.
    const int min_disparity = IntValue(v, "minDisparity");
    cv::Mat padded(pair.size().height, pair.size().width + std::max(0, min_disparity), CV_16SC1);
    cv::Mat disp16 = padded.colRange(0, pair.size().width);
    try {
      bm_->compute(pair.left, pair.right, disp16);
    } catch (const cv::Exception& e) {
      throw ComputeError(ComputeErrorMessage(kOpenCvBmName, pair, spec, v, e.what()));
    }
    if (disp16.type() != CV_16SC1 || disp16.size() != pair.size() || disp16.data != padded.data) {
      throw ComputeError(ComputeErrorMessage(kOpenCvBmName, pair, spec, v,
                                             "OpenCV did not write into the output buffer given"));
    }
    Disparity out = Disparity::FromFixedPoint(disp16, min_disparity);
    if (twin_) AttachTwinCosts(pair, v, &out);
    return out;
  }

  // The OpenCV object holds only scratch buffers besides the parameters, which Compute() sets
  // anew each call, so a fresh instance is an exact copy; the cost twin, when on, is cloned
  // (sharing its stage cache).
  std::unique_ptr<Matcher> Clone() const override {
    auto clone = std::make_unique<OpenCvBm>();
    if (twin_) clone->twin_.reset(static_cast<FastBm*>(twin_->Clone().release()));
    return clone;
  }

  std::string ConfidenceFamily() const override { return "bm"; }

  // cv::StereoBM keeps no costs, but fast-bm computes its maps bit for bit (the parity test)
  // from costs it keeps. With the cost view on, each Compute also runs fast-bm with the same
  // parameters (its cost right view on) and, where the two maps agree exactly, hands over its
  // cost maps: the confidence then reads the cost model, which ranks BM's pixels better than
  // the disparity-only one (docs/results.md, Study 6), and needs no mirrored second run: an
  // evaluation with the confidence costs about what it did with that run, 2.3 to 2.9 BM
  // computes (docs/performance.md), less in a tune, where the twin's stage cache serves
  // decision-only moves. Should the maps ever differ, the costs are left out and the
  // confidence falls back to the disparity-only model.
  bool SetCostRightView(bool on) override {
    if (!on) {
      twin_.reset();
    } else if (!twin_) {
      twin_ = std::make_unique<FastBm>();
      twin_->SetCostRightView(true);
    }
    return true;
  }
  bool ProvidesUniquenessMargin() const override { return twin_ != nullptr; }

  // A fresh cv::StereoBM with every parameter set, as cv::Algorithm::save writes it.
  bool WriteOpenCvYaml(const ParameterSet& params,
                       const std::filesystem::path& path) const override {
    const ParameterSet v = Spec().Complete(params);
    Spec().CheckValid(v, cv::Size());
    const cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create();
    Configure(v, bm.get());
    WriteAlgorithmYaml(*bm, path);
    return true;
  }

  // stereo_image_proc runs BM with OpenCV's defaults for what it does not expose: preFilterType
  // stays XSOBEL and disp12MaxDiff -1 (its disp12_max_diff reaches SGBM only), so those two have
  // no counterpart here; with XSOBEL, prefilter_size is unused, as preFilterSize is here.
  std::vector<RosParameter> Ros2Parameters(const ParameterSet& params) const override {
    const ParameterSet v = Spec().Complete(params);
    Spec().CheckValid(v, cv::Size());
    std::vector<RosParameter> out = RosSharedParameters(kRosBlockMatching, v);
    out.push_back(RosInteger("prefilter_size", IntValue(v, "preFilterSize")));
    out.push_back(RosInteger("texture_threshold", IntValue(v, "textureThreshold")));
    return out;
  }

 private:
  // The cost maps of fast-bm's run with `v` on `pair`, when its map is OpenCV's `out` exactly.
  void AttachTwinCosts(const StereoPair& pair, const ParameterSet& v, Disparity* out) {
    Disparity twin = twin_->Compute(pair, v);
    if (!SameMap(twin, *out) || !twin.HasCostMaps()) return;
    out->uniqueness_margin = twin.uniqueness_margin;
    out->best_cost = twin.best_cost;
    out->cost_curvature = twin.cost_curvature;
    out->cost_right_disparity = twin.cost_right_disparity;
  }

  // The same pixels valid, with the same values.
  static bool SameMap(const Disparity& a, const Disparity& b) {
    if (a.size() != b.size() || a.valid.size() != b.valid.size()) return false;
    cv::Mat differs;
    cv::compare(a.valid, b.valid, differs, cv::CMP_NE);
    if (cv::countNonZero(differs) > 0) return false;
    cv::compare(a.value, b.value, differs, cv::CMP_NE);
    differs &= a.valid;
    return cv::countNonZero(differs) == 0;
  }

  cv::Ptr<cv::StereoBM> bm_;
  std::unique_ptr<FastBm> twin_;  // The cost twin: set while the cost view is on.
};

}  // namespace
}  // namespace stereoloop::matchers

STEREOLOOP_REGISTER_MATCHER(stereoloop::matchers::OpenCvBm, "opencv-bm",
                            "OpenCV 4.6 StereoBM block matching (all parameters)")
