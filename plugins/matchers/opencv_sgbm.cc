// "opencv-sgbm": cv::StereoSGBM (semi-global block matching) behind the Matcher interface.
//
// Every parameter of cv::StereoSGBM is exposed with OpenCV 4.6's names and create() defaults.
// SGBM checks almost nothing itself; it silently replaces values it cannot use (see each help
// line). Our bounds keep a controller inside a finite box; the help says where they come from.
// P1 = P2 = 0 is OpenCV's default and stands for its built-in penalties P1 = 2, P2 = 5; the
// usual recipe is P1 = 8·blockSize², P2 = 32·blockSize² for grey images.
#include <memory>
#include <opencv2/calib3d.hpp>

#include "matchers/opencv_common.h"
#include "matchers/opencv_export.h"
#include "stereoloop/error.h"
#include "stereoloop/matcher.h"
#include "stereoloop/registry.h"

namespace stereoloop::matchers {
namespace {

constexpr const char* kOpenCvSgbmName = "opencv-sgbm";

ParameterSpec MakeSgbmSpec() {
  std::vector<Parameter> p = {
      IntegerParameter("minDisparity", -256, 256, 0,
                       "smallest disparity searched [px]; bounds ours (OpenCV has none)"),
      MultipleOfParameter("numDisparities", 16, 16, 512, 16,
                          "width of the disparity search range [px]; OpenCV: a positive "
                          "multiple of 16; upper bound ours (mode HH needs "
                          "O(width*height*numDisparities) memory)"),
      OddParameter("blockSize", 1, 31, 3,
                   "side of the matched block [px]; OpenCV: odd >= 1 (3..11 advised); upper "
                   "bound ours: costs are 16-bit sums over the block"),
      IntegerParameter("speckleWindowSize", 0, 1000, 0,
                       "largest connected region [px] the speckle filter removes; 0 disables the "
                       "filter; upper bound ours"),
      IntegerParameter("speckleRange", 0, 16, 0,
                       "largest disparity step inside a speckle region [px] (OpenCV multiplies "
                       "it by 16); used only with speckleWindowSize > 0; bounds ours"),
      IntegerParameter("disp12MaxDiff", 0, 128, 0,
                       "largest left-right disagreement [px] kept; OpenCV uses 1 for values <= 0 "
                       "(SGBM's check cannot be turned off); upper bound ours"),
      IntegerParameter("preFilterCap", 0, 63, 0,
                       "x-derivative clip; OpenCV uses max(preFilterCap, 15) rounded up to odd; "
                       "upper bound ours, as BM's"),
      IntegerParameter("uniquenessRatio", 0, 100, 0,
                       "margin [%] by which the best cost must beat the others; 0 disables; "
                       "100 rejects nearly everything; bounds ours (OpenCV: negative means 10)"),
      IntegerParameter("P1", 0, 8000, 0,
                       "penalty for a disparity change of 1 between neighbours; 0 with P2 = 0 "
                       "selects OpenCV's built-in 2; upper bound ours (8*31^2)"),
      IntegerParameter("P2", 0, 32000, 0,
                       "penalty for a disparity change of more than 1; must exceed P1; 0 with "
                       "P1 = 0 selects OpenCV's built-in 5; upper bound ours (32*31^2)"),
      ChoiceParameter("mode", {{0, "SGBM"}, {1, "HH"}, {2, "SGBM_3WAY"}, {3, "HH4"}}, 0,
                      "StereoSGBM::MODE_*: 5-direction single pass, full 8-direction two-pass "
                      "(memory-hungry), 3-way parallel, or 4-direction"),
  };

  std::vector<ParameterRule> rules;
  rules.push_back(
      {"P2 > P1 > 0, or P1 = P2 = 0 (OpenCV's built-in penalties)",
       [](const ParameterSet& v, cv::Size, std::string* why) {
         // OpenCV replaces P1 <= 0 by 2 and P2 by max(P2 > 0 ? P2 : 5, P1 + 1) without a word;
         // only the pairs it uses unchanged are legal, plus its own default.
         const int p1 = IntValue(v, "P1");
         const int p2 = IntValue(v, "P2");
         if ((p1 == 0 && p2 == 0) || (p1 > 0 && p2 > p1)) return true;
         *why = "P1 = " + std::to_string(p1) + ", P2 = " + std::to_string(p2) +
                ": need 0 < P1 < P2 (OpenCV would silently change this pair), or P1 = P2 = 0 "
                "for OpenCV's built-in penalties P1 = 2, P2 = 5";
         return false;
       }});
  rules.push_back({"blockSize <= min(image width, image height)",
                   [](const ParameterSet& v, cv::Size image, std::string* why) {
                     // Not an OpenCV check: a block larger than the image would match border
                     // replicas only.
                     if (image.empty()) return true;
                     const int block = IntValue(v, "blockSize");
                     if (block <= std::min(image.width, image.height)) return true;
                     *why = "blockSize = " + std::to_string(block) +
                            ": must not exceed the image's width " + "and height (" +
                            SizeText(image) + ")";
                     return false;
                   }});
  rules.push_back({"the image is wide enough for the disparity range to leave a valid column",
                   [](const ParameterSet& v, cv::Size image, std::string* why) {
                     if (image.empty()) return true;
                     const int min_d = IntValue(v, "minDisparity");
                     const int num_d = IntValue(v, "numDisparities");
                     const int needed = MinWidthForSgbm(min_d, num_d);
                     if (image.width >= needed) return true;
                     *why = "minDisparity = " + std::to_string(min_d) +
                            ", numDisparities = " + std::to_string(num_d) + ": no column of a " +
                            std::to_string(image.width) +
                            " px wide image can get a disparity (needs a width of at least " +
                            std::to_string(needed) + " px); lower numDisparities";
                     return false;
                   }});
  return ParameterSpec(kOpenCvSgbmName, std::move(p), std::move(rules));
}

const ParameterSpec& SgbmSpec() {
  static const ParameterSpec spec = MakeSgbmSpec();
  return spec;
}

// Sets every parameter of the spec on `sgbm` (`v` complete and valid).
void Configure(const ParameterSet& v, cv::StereoSGBM* sgbm) {
  sgbm->setMinDisparity(IntValue(v, "minDisparity"));
  sgbm->setNumDisparities(IntValue(v, "numDisparities"));
  sgbm->setBlockSize(IntValue(v, "blockSize"));
  sgbm->setSpeckleWindowSize(IntValue(v, "speckleWindowSize"));
  sgbm->setSpeckleRange(IntValue(v, "speckleRange"));
  sgbm->setDisp12MaxDiff(IntValue(v, "disp12MaxDiff"));
  sgbm->setPreFilterCap(IntValue(v, "preFilterCap"));
  sgbm->setUniquenessRatio(IntValue(v, "uniquenessRatio"));
  sgbm->setP1(IntValue(v, "P1"));
  sgbm->setP2(IntValue(v, "P2"));
  sgbm->setMode(IntValue(v, "mode"));
}

// OpenCV's own threads are left as they are: a parallel sweep runs one matcher per TBB worker,
// and OpenCV's parallel_for_ then runs nested, i.e. serially, inside each worker.
class OpenCvSgbm final : public Matcher {
 public:
  OpenCvSgbm() : sgbm_(cv::StereoSGBM::create()) {}

  const ParameterSpec& Spec() const override { return SgbmSpec(); }

  Disparity Compute(const StereoPair& pair, const ParameterSet& params) override {
    const ParameterSpec& spec = Spec();
    const ParameterSet v = spec.Complete(params);
    CheckPairForOpenCv(kOpenCvSgbmName, pair);
    spec.CheckValid(v, pair.size());

    // Every setter on every call: the instance carries no configuration between calls.
    Configure(v, sgbm_.get());

    cv::Mat disp16;  // SGBM always writes CV_16S fixed point.
    try {
      sgbm_->compute(pair.left, pair.right, disp16);
    } catch (const cv::Exception& e) {
      throw ComputeError(ComputeErrorMessage(kOpenCvSgbmName, pair, spec, v, e.what()));
    }
    if (disp16.type() != CV_16SC1 || disp16.size() != pair.size()) {
      throw ComputeError(
          ComputeErrorMessage(kOpenCvSgbmName, pair, spec, v, "unexpected output type or size"));
    }
    return Disparity::FromFixedPoint(disp16, IntValue(v, "minDisparity"));
  }

  // The OpenCV object holds only scratch buffers besides the parameters, which Compute() sets
  // anew each call, so a fresh instance is an exact copy.
  std::unique_ptr<Matcher> Clone() const override { return std::make_unique<OpenCvSgbm>(); }

  std::string ConfidenceFamily() const override { return "sgbm"; }

  // A fresh cv::StereoSGBM with every parameter set, as cv::Algorithm::save writes it.
  bool WriteOpenCvYaml(const ParameterSet& params,
                       const std::filesystem::path& path) const override {
    const ParameterSet v = Spec().Complete(params);
    Spec().CheckValid(v, cv::Size());
    const cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create();
    Configure(v, sgbm.get());
    WriteAlgorithmYaml(*sgbm, path);
    return true;
  }

  // stereo_image_proc's SGBM takes every parameter here but the mode as full_dp: true is MODE_HH,
  // false MODE_SGBM; MODE_SGBM_3WAY and MODE_HH4 have no counterpart and are exported as false.
  // preFilterCap 0 is exported as 15: OpenCV uses max(preFilterCap, 15) | 1, so both run the
  // same, and the node's range starts at 1. P1 = P2 = 0 (OpenCV's built-in 2 and 5) stays 0.
  std::vector<RosParameter> Ros2Parameters(const ParameterSet& params) const override {
    const ParameterSet v = Spec().Complete(params);
    Spec().CheckValid(v, cv::Size());
    std::vector<RosParameter> out = RosSharedParameters(kRosSemiGlobal, v);
    for (auto& p : out) {
      if (p.name == "prefilter_cap" && p.value < 1.0) p.value = 15.0;
    }
    out.push_back(RosDouble("P1", IntValue(v, "P1")));
    out.push_back(RosDouble("P2", IntValue(v, "P2")));
    out.push_back(RosInteger("disp12_max_diff", IntValue(v, "disp12MaxDiff")));
    out.push_back(RosBool("full_dp", IntValue(v, "mode") == cv::StereoSGBM::MODE_HH));
    return out;
  }

 private:
  cv::Ptr<cv::StereoSGBM> sgbm_;
};

}  // namespace
}  // namespace stereoloop::matchers

STEREOLOOP_REGISTER_MATCHER(stereoloop::matchers::OpenCvSgbm, "opencv-sgbm",
                            "OpenCV 4.6 StereoSGBM semi-global matching (all parameters)")
