// Target "opencv-yaml": --config files in OpenCV's FileStorage style (what cv::StereoBM::write
// and cv::Algorithm::save produce), read by ReadParameterConfig and applied onto the named
// matcher's defaults as `match --config` does. Oracle: the applied parameters are inside their
// domains. Seeds are written by OpenCV itself.
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>

#include "fuzz_input.h"
#include "fuzz_target.h"
#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/experiments/parameter_config.h"
#include "stereoloop/matcher.h"
#include "stereoloop/registry.h"

namespace stereoloop::fuzz {

void FuzzOpenCvYaml(std::string_view input) {
  const auto file = WriteFile(FreshScratchFolder(), "matcher.yaml", input);
  const experiments::ParameterConfig config = experiments::ReadParameterConfig(file, "opencv-bm");
  const std::string matcher = config.matcher.empty() ? "opencv-bm" : config.matcher;
  const auto instance = MatcherRegistry::Instance().Create(matcher);
  ParameterSet params = instance->Spec().Defaults();
  experiments::ApplyParameterConfig(config, matcher, instance->Spec(), &params);
  experiments::CheckDomains(instance->Spec(), params);
  for (const auto& [name, value] : params) {
    if (!instance->Spec().Get(name).Accepts(value)) {
      throw std::logic_error("an imported value of " + name + " is outside its domain");
    }
  }
}

std::vector<Seed> OpenCvYamlSeeds() {
  const auto written = [](const cv::Ptr<cv::StereoMatcher>& m, bool wrap) {
    cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
    if (wrap) fs << "matcher" << "{";
    m->write(fs);
    if (wrap) fs << "}";
    return fs.releaseAndGetString();
  };
  const auto bm = cv::StereoBM::create(64, 21);
  bm->setUniquenessRatio(15);
  bm->setPreFilterType(cv::StereoBM::PREFILTER_XSOBEL);
  const auto sgbm = cv::StereoSGBM::create(0, 64, 5, 200, 800, 1, 63, 10, 100, 2,
                                           cv::StereoSGBM::MODE_HH);
  return {
      {"stereobm.yaml", written(bm, false)},
      {"stereobm-wrapped.yaml", written(bm, true)},
      {"stereosgbm.yaml", written(sgbm, false)},
      {"stereobm-even-block.yaml",
       "%YAML:1.0\n---\nname: \"StereoMatcher.BM\"\nblockSize: 20\n", false},
      {"stereobm-unknown-key.yaml",
       "%YAML:1.0\n---\nname: \"StereoMatcher.BM\"\nblokSize: 21\n", false},
  };
}

}  // namespace stereoloop::fuzz
