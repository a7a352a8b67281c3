#include "fuzz_target.h"

#include <cstdlib>
#include <exception>
#include <typeinfo>

#include "fuzz_input.h"
#include "stereoloop/error.h"
#include "stereoloop/registry.h"

namespace stereoloop::fuzz {

namespace {

constexpr Target kTargets[] = {
    {"pfm", "PFM decoder (ground truth, disparity files)", FuzzPfm, PfmSeeds},
    {"calibration", "MiddEval3 calib.txt and KITTI calibration parsers", FuzzCalibration,
     CalibrationSeeds},
    {"scene-folder", "dataset folder loaders (MiddEval3, KITTI 2012/2015, Middlebury 2003/2006)",
     FuzzSceneFolder, SceneFolderSeeds},
    {"config", "stereoloop config YAML (--config, FuzzConfig)", FuzzConfig, ConfigSeeds},
    {"experiment", "experiment files of `stereoloop compare`", FuzzExperiment, ExperimentSeeds},
    {"cli-value",
     "--set, --actuator (sweep and tune), --objective, --constraint, --horopter-*, --roi, "
     "--shard, --controller-option values",
     FuzzCliValue, CliValueSeeds},
    {"opencv-yaml", "OpenCV FileStorage YAML import (--config of cv::StereoBM::write files)",
     FuzzOpenCvYaml, OpenCvYamlSeeds},
    {"confidence-model", "learned confidence model files (models/confidence-*.yml)",
     FuzzConfidenceModel, ConfidenceModelSeeds},
};

}  // namespace

std::span<const Target> Targets() { return kTargets; }

const Target* FindTarget(std::string_view name) {
  for (const Target& t : kTargets) {
    if (name == t.name) return &t;
  }
  return nullptr;
}

std::string RunGuarded(const Target& target, std::string_view input, std::string* rejection) {
  try {
    target.run(input);
  } catch (const Error& e) {
    if (rejection) *rejection = e.what();
  } catch (const std::exception& e) {
    return std::string(typeid(e).name()) + ": " + e.what();
  } catch (...) {
    return "an exception of unknown type";
  }
  return "";
}

void Initialize() { CheckRegistrations(); }

}  // namespace stereoloop::fuzz
