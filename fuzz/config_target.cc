// Target "config": ParseConfig on arbitrary YAML text (the --config file and the Python and C++
// embedding format). Oracle: an accepted config survives FormatConfig + ParseConfig unchanged.
#include <stdexcept>

#include "fuzz_target.h"
#include "stereoloop/config.h"
#include "stereoloop/matcher.h"
#include "stereoloop/registry.h"

namespace stereoloop::fuzz {

void FuzzConfig(std::string_view input) {
  const RunConfig config = ParseConfig(std::string(input), "fuzz config");
  const std::string text = FormatConfig(config);
  if (!(ParseConfig(text, "re-formatted config") == config)) {
    throw std::logic_error("an accepted config changes through FormatConfig + ParseConfig:\n" +
                           text);
  }
}

std::vector<Seed> ConfigSeeds() {
  std::vector<Seed> seeds;
  // Written by FormatConfig from configs of each kind.
  RunConfig bm;
  bm.matcher = "opencv-bm";
  bm.parameters = MatcherRegistry::Instance().Create("opencv-bm")->Spec().Defaults();
  bm.parameters["blockSize"] = 13;
  bm.parameters["numDisparities"] = 48;
  bm.actuators = {{"uniquenessRatio", 0.0, 60.0}, {"blockSize", std::nullopt, std::nullopt}};
  bm.objective = "0.7*p8-entropy+0.3*density";
  bm.constraints = {"voxel-count>=1423"};
  bm.penalty_weight = 4.5;
  bm.controller = "es";
  bm.controller_options = {{"preset", "paper"}};
  bm.max_evaluations = 37;
  bm.time_limit_seconds = 2.5;
  bm.threads = 1;
  bm.seed = 12345678901ULL;
  bm.horopter_px = std::make_pair(20.0, 60.25);
  seeds.push_back({"opencv-bm-full.yaml", FormatConfig(bm)});

  RunConfig sgbm;
  sgbm.matcher = "opencv-sgbm";
  sgbm.parameters = MatcherRegistry::Instance().Create("opencv-sgbm")->Spec().Defaults();
  sgbm.controller = "nlopt:LN_SBPLX";
  sgbm.horopter_m = std::make_pair(0.7, 1.5);
  seeds.push_back({"opencv-sgbm.yaml", FormatConfig(sgbm)});

  // Hand-written forms a user types.
  seeds.push_back({"minimal.yaml", "matcher: opencv-bm\n"});
  seeds.push_back({"flow.yaml",
                   "version: 1\nmatcher: fast-bm\nparameters: {blockSize: 21, uniquenessRatio: 15}\n"
                   "actuators: [uniquenessRatio=0:50, blockSize]\nobjective: density+2*lr-consistency\n"});
  seeds.push_back({"unknown-key.yaml", "matcher: opencv-bm\nbloksize: 9\n", false});
  seeds.push_back({"wrong-type.yaml", "matcher: opencv-bm\nparameters: [1, 2]\n", false});
  seeds.push_back({"not-yaml.yaml", "matcher: [opencv-bm\n", false});
  return seeds;
}

}  // namespace stereoloop::fuzz
