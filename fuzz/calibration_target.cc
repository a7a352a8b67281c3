// Target "calibration": the calibration parsers. The first line picks the entry point
// ("middeval3", "kitti-grey", "kitti-colour", or "file" for the content-sniffing file reader);
// the rest is the file's text. Oracle: an accepted calibration is a valid camera.
#include <stdexcept>

#include "fuzz_input.h"
#include "fuzz_target.h"
#include "scenes/calibration.h"

namespace stereoloop::fuzz {

namespace {

void RequireValid(const scenes::Calibration& calibration) {
  std::string why;
  if (!calibration.camera.IsValid(&why)) {
    throw std::logic_error("a calibration parser accepted an invalid camera: " + why);
  }
}

constexpr const char* kMiddEval3 =
    "cam0=[1733.74 0 792.27; 0 1733.74 541.89; 0 0 1]\n"
    "cam1=[1733.74 0 792.27; 0 1733.74 541.89; 0 0 1]\n"
    "doffs=0\nbaseline=536.62\nwidth=1920\nheight=1080\nndisp=170\nisint=0\nvmin=55\nvmax=142\n"
    "dyavg=0\ndymax=0\n";
constexpr const char* kKitti2012 =
    "P0: 7.070912e+02 0.000000e+00 6.018873e+02 0.000000e+00 0.000000e+00 7.070912e+02 "
    "1.831104e+02 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n"
    "P1: 7.070912e+02 0.000000e+00 6.018873e+02 -3.798145e+02 0.000000e+00 7.070912e+02 "
    "1.831104e+02 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n"
    "P2: 7.070912e+02 0.000000e+00 6.018873e+02 4.688783e+01 0.000000e+00 7.070912e+02 "
    "1.831104e+02 1.178601e-01 0.000000e+00 0.000000e+00 1.000000e+00 6.203223e-03\n"
    "P3: 7.070912e+02 0.000000e+00 6.018873e+02 -3.334597e+02 0.000000e+00 7.070912e+02 "
    "1.831104e+02 1.930130e+00 0.000000e+00 0.000000e+00 1.000000e+00 3.318498e-03\n";
constexpr const char* kKitti2015 =
    "calib_time: 09-Jan-2012 13:57:47\n"
    "S_rect_02: 1.242000e+03 3.750000e+02\n"
    "R_rect_02: 1 0 0 0 1 0 0 0 1\n"
    "P_rect_02: 7.215377e+02 0.000000e+00 6.095593e+02 4.485728e+01 0.000000e+00 7.215377e+02 "
    "1.728540e+02 2.163791e-01 0.000000e+00 0.000000e+00 1.000000e+00 2.745884e-03\n"
    "S_rect_03: 1.242000e+03 3.750000e+02\n"
    "P_rect_03: 7.215377e+02 0.000000e+00 6.095593e+02 -3.395242e+02 0.000000e+00 "
    "7.215377e+02 1.728540e+02 2.199936e+00 0.000000e+00 0.000000e+00 1.000000e+00 "
    "2.729905e-03\n";

}  // namespace

void FuzzCalibration(std::string_view input) {
  const auto [entry, text] = SplitFirstLine(input);
  const std::string body(text);
  if (entry == "middeval3") {
    RequireValid(scenes::ParseMiddEval3Calib(body, "fuzz calib.txt"));
  } else if (entry == "kitti-grey" || entry == "kitti-colour") {
    RequireValid(scenes::ParseKittiCalib(
        body, entry == "kitti-grey" ? scenes::KittiPair::kGrey : scenes::KittiPair::kColour,
        "fuzz calib"));
  } else if (entry == "file") {
    const auto path = WriteFile(FreshScratchFolder(), "calib.txt", body);
    RequireValid(scenes::ReadCalibrationFile(path, scenes::KittiPair::kColour));
  }
  // Any other first line: not an input of this target (the fuzzer learns the four above).
}

std::vector<Seed> CalibrationSeeds() {
  const std::string middeval3 = kMiddEval3, k2012 = kKitti2012, k2015 = kKitti2015;
  return {
      {"middeval3.txt", "middeval3\n" + middeval3},
      {"middeval3-file.txt", "file\n" + middeval3},
      {"kitti2012-grey.txt", "kitti-grey\n" + k2012},
      {"kitti2012-colour.txt", "kitti-colour\n" + k2012},
      {"kitti2015-colour.txt", "kitti-colour\n" + k2015},
      {"kitti2015-file.txt", "file\n" + k2015},
      {"kitti2015-no-grey.txt", "kitti-grey\n" + k2015, false},
      {"middeval3-no-baseline.txt", "middeval3\ncam0=[1 0 0; 0 1 0; 0 0 1]\n", false},
  };
}

}  // namespace stereoloop::fuzz
