#include "matchers/opencv_common.h"

#include <algorithm>
#include <cmath>

#include "stereoloop/error.h"

namespace stereoloop::matchers {

namespace {

Parameter Integral(std::string name, ParameterKind kind, int step, int lo, int hi,
                   int default_value, std::string help) {
  Parameter p;
  p.name = std::move(name);
  p.kind = kind;
  p.lo = lo;
  p.hi = hi;
  p.step = step;
  p.default_value = default_value;
  p.help = std::move(help);
  return p;
}

}  // namespace

Parameter IntegerParameter(std::string name, int lo, int hi, int default_value, std::string help) {
  return Integral(std::move(name), ParameterKind::kInteger, 1, lo, hi, default_value,
                  std::move(help));
}

Parameter OddParameter(std::string name, int lo, int hi, int default_value, std::string help) {
  return Integral(std::move(name), ParameterKind::kOdd, 1, lo, hi, default_value, std::move(help));
}

Parameter MultipleOfParameter(std::string name, int step, int lo, int hi, int default_value,
                              std::string help) {
  return Integral(std::move(name), ParameterKind::kMultipleOf, step, lo, hi, default_value,
                  std::move(help));
}

Parameter ChoiceParameter(std::string name, std::vector<std::pair<int, std::string>> choices,
                          int default_value, std::string help) {
  Parameter p =
      Integral(std::move(name), ParameterKind::kChoice, 1, 0, 0, default_value, std::move(help));
  p.choices = std::move(choices);
  return p;
}

int IntValue(const ParameterSet& values, const std::string& name) {
  return static_cast<int>(std::lround(values.at(name)));
}

std::string SizeText(cv::Size size) {
  return std::to_string(size.width) + "x" + std::to_string(size.height);
}

void CheckPairForOpenCv(const std::string& matcher, const StereoPair& pair) {
  const std::string what = matcher + " on '" + pair.name + "': ";
  if (pair.left.empty() || pair.right.empty()) {
    throw InvalidArgument(what + "the left or right image is empty");
  }
  if (pair.left.type() != CV_8UC1 || pair.right.type() != CV_8UC1) {
    throw InvalidArgument(what +
                          "both images must be 8-bit grey (CV_8UC1); load them with "
                          "ReadGrayImage");
  }
  if (pair.left.size() != pair.right.size()) {
    throw InvalidArgument(what + "the left image is " + SizeText(pair.left.size()) +
                          " but the right one is " + SizeText(pair.right.size()));
  }
}

std::string ComputeErrorMessage(const std::string& matcher, const StereoPair& pair,
                                const ParameterSpec& spec, const ParameterSet& values,
                                const std::string& what) {
  return matcher + " failed on '" + pair.name + "' (" + SizeText(pair.left.size()) + ") with " +
         FormatParameters(spec, values) + ": " + what;
}

// From StereoBM in OpenCV 4.6, with maxD = minD + numDisparities - 1 and h = blockSize/2:
//  - compute() returns early, all invalid, unless width >= max(0, -maxD) + numDisparities;
//  - the matching loop writes the columns [max(maxD, 0), width + minD) (clipped to the image);
//  - only [max(maxD, 0) + h, width - h) survive (getValidDisparityROI); the rest is set invalid,
//    or not written at all when this range is empty.
// Some column is valid iff both ranges overlap and the early return is not taken.
int MinWidthForBm(int min_disparity, int num_disparities, int block_size) {
  const int max_d = min_disparity + num_disparities - 1;
  const int first = std::max(0, max_d);
  const int half = block_size / 2;
  return std::max({first + 2 * half + 1, first + half - min_disparity + 1,
                   std::max(0, -max_d) + num_disparities});
}

// From StereoSGBM in OpenCV 4.6: the columns [max(maxD, 0), width + min(minD, 0)) with
// maxD = minD + numDisparities (exclusive) get a disparity.
int MinWidthForSgbm(int min_disparity, int num_disparities) {
  return std::max(min_disparity + num_disparities, 0) - std::min(min_disparity, 0) + 1;
}

// cv::StereoBM's parameters (shared by opencv-bm and fast-bm, which computes the same map).
ParameterSpec MakeBmSpec(const std::string& owner) {
  std::vector<Parameter> p = {
      IntegerParameter("minDisparity", -256, 256, 0,
                       "smallest disparity searched [px]; bounds ours (OpenCV has none)"),
      MultipleOfParameter(
          "numDisparities", 16, 16, 512, 64,
          "width of the disparity search range [px]; OpenCV: a positive multiple of 16 "
          "(create()'s 0 becomes 64); upper bound ours"),
      OddParameter("blockSize", 5, 255, 21,
                   "side of the square SAD window [px]; OpenCV: odd, 5..255, below the image "
                   "width and height"),
      IntegerParameter("speckleWindowSize", 0, 1000, 0,
                       "largest connected region [px] the speckle filter removes; 0 disables the "
                       "filter; upper bound ours"),
      IntegerParameter("speckleRange", 0, 256, 0,
                       "largest disparity step inside a speckle region, in 1/16 px (16 = 1 px); "
                       "used only with speckleWindowSize > 0; bounds ours (16 px)"),
      IntegerParameter("disp12MaxDiff", -1, 128, -1,
                       "largest left-right disagreement [px] kept; -1 disables the check; upper "
                       "bound ours"),
      ChoiceParameter("preFilterType", {{0, "NORMALIZED_RESPONSE"}, {1, "XSOBEL"}}, 1,
                      "pre-filter: local mean-normalised response or horizontal Sobel "
                      "(StereoBM::PREFILTER_*)"),
      OddParameter("preFilterSize", 5, 255, 9,
                   "window of the NORMALIZED_RESPONSE pre-filter [px]; unused with XSOBEL; "
                   "OpenCV: odd, 5..255"),
      IntegerParameter("preFilterCap", 1, 63, 31,
                       "pre-filtered values are clipped to +-preFilterCap; OpenCV: 1..63"),
      IntegerParameter("textureThreshold", 0, 10000, 10,
                       "pixels whose window texture (sum of |pre-filtered|) is below this are "
                       "invalid; 0 disables; OpenCV: >= 0, upper bound ours"),
      IntegerParameter("uniquenessRatio", 0, 100, 15,
                       "margin [%] by which the best SAD must beat every SAD outside best+-1; 0 "
                       "disables; OpenCV: >= 0, upper bound ours"),
  };

  std::vector<ParameterRule> rules;
  rules.push_back({"blockSize < min(image width, image height)",
                   [](const ParameterSet& v, cv::Size image, std::string* why) {
                     if (image.empty()) return true;
                     const int block = IntValue(v, "blockSize");
                     if (block < std::min(image.width, image.height)) return true;
                     *why = "blockSize = " + std::to_string(block) +
                            ": must be smaller than the image's " + "width and height (" +
                            SizeText(image) + "), as OpenCV's StereoBM requires";
                     return false;
                   }});
  rules.push_back({"preFilterSize <= image height with NORMALIZED_RESPONSE",
                   [](const ParameterSet& v, cv::Size image, std::string* why) {
                     // OpenCV's normalised pre-filter reads preFilterSize/2 rows without clamping
                     // them to the image; it has no check of its own.
                     if (image.empty() || IntValue(v, "preFilterType") != 0) return true;
                     const int size = IntValue(v, "preFilterSize");
                     if (size <= image.height) return true;
                     *why = "preFilterSize = " + std::to_string(size) +
                            ": must not exceed the image height " + std::to_string(image.height) +
                            " with preFilterType = NORMALIZED_RESPONSE";
                     return false;
                   }});
  rules.push_back(
      {"the image is wide enough for the disparity range and block to leave a valid column",
       [](const ParameterSet& v, cv::Size image, std::string* why) {
         if (image.empty()) return true;
         const int min_d = IntValue(v, "minDisparity");
         const int num_d = IntValue(v, "numDisparities");
         const int block = IntValue(v, "blockSize");
         const int needed = MinWidthForBm(min_d, num_d, block);
         if (image.width >= needed) return true;
         *why = "minDisparity = " + std::to_string(min_d) +
                ", numDisparities = " + std::to_string(num_d) +
                ", blockSize = " + std::to_string(block) + ": no column of a " +
                std::to_string(image.width) +
                " px wide image can get a disparity (needs a width of at least " +
                std::to_string(needed) + " px); lower numDisparities or blockSize";
         return false;
       }});
  return ParameterSpec(owner, std::move(p), std::move(rules));
}

}  // namespace stereoloop::matchers
