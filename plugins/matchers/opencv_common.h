// Pieces shared by the adapters around OpenCV's stereo matchers (opencv-bm, opencv-sgbm).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "stereoloop/parameter.h"
#include "stereoloop/stereo_pair.h"

namespace stereoloop::matchers {

// Builders for the integral parameter kinds; `help` is one line: meaning, unit, effect, and
// where the bounds come from (OpenCV's check, or ours where OpenCV has none).
Parameter IntegerParameter(std::string name, int lo, int hi, int default_value, std::string help);
Parameter OddParameter(std::string name, int lo, int hi, int default_value, std::string help);
Parameter MultipleOfParameter(std::string name, int step, int lo, int hi, int default_value,
                              std::string help);
Parameter ChoiceParameter(std::string name, std::vector<std::pair<int, std::string>> choices,
                          int default_value, std::string help);

// values.at(name) as int. The values have passed ParameterSpec::CheckValid, so they are integral
// and inside bounds that fit an int.
int IntValue(const ParameterSet& values, const std::string& name);

// "WxH" for messages.
std::string SizeText(cv::Size size);

// Throws InvalidArgument unless both views are non-empty CV_8UC1 images of one size, which is
// what OpenCV's compute() would otherwise reject with an exception from inside the matcher.
void CheckPairForOpenCv(const std::string& matcher, const StereoPair& pair);

// The text of the ComputeError thrown when OpenCV fails:
// "opencv-bm failed on 'teddy' (450x375) with minDisparity=0 numDisparities=64 ...: <what>".
std::string ComputeErrorMessage(const std::string& matcher, const StereoPair& pair,
                                const ParameterSpec& spec, const ParameterSet& values,
                                const std::string& what);

// The smallest image width for which cv::StereoBM can give some pixel a disparity. Below it,
// BM either marks everything invalid or, worse, leaves the output unwritten (uninitialised
// memory that would read as disparities).
int MinWidthForBm(int min_disparity, int num_disparities, int block_size);
// The same for cv::StereoSGBM, every mode. Below it MODE_SGBM/HH/HH4 return an all-invalid map
// and MODE_SGBM_3WAY throws from a destructor, which terminates the process.
int MinWidthForSgbm(int min_disparity, int num_disparities);

// The parameter spec of cv::StereoBM (OpenCV 4.6 names, checks and create() defaults, plus the
// image rules that keep BM away from its traps), owned by `owner` in messages. opencv-bm and
// fast-bm share it: fast-bm computes exactly BM's map, so it accepts exactly BM's parameters.
ParameterSpec MakeBmSpec(const std::string& owner);

}  // namespace stereoloop::matchers
