#include "presets.h"

#include "cli_common.h"
#include "stereoloop/error.h"
#include "stereoloop/objective.h"

namespace stereoloop::cli {

const std::vector<Preset>& Presets() {
  static const std::vector<Preset> presets = {
      {"bm-recommended",
       "the objective study's GT-free loop for block matching (docs/results.md): nlopt:LN_SBPLX "
       "on uniquenessRatio 0..50, blockSize 7..35, textureThreshold 0..20 and speckleWindowSize "
       "0..200 (speckleRange 4), maximising density and left-right consistency and minimising "
       "the outlier fraction",
       {"uniquenessRatio=0:50", "blockSize=7:35", "textureThreshold=0:20",
        "speckleWindowSize=0:200"},
       "density+2*lr-consistency+2*outlier-fraction",
       {},
       "nlopt:LN_SBPLX",
       {},
       {"speckleRange=4"},
       {"opencv-bm", "fast-bm"}},
      {"p8-voxels",
       "tune's defaults for matchers without a recommended preset, and track's: es on "
       "uniquenessRatio minimising the p8 entropy subject to voxel-count >= half the count at "
       "the start point",
       {kDefaultActuator},
       "",
       {},
       kDefaultController,
       {},
       {},
       {}},
      {"paper",
       "the paper's SISO loop: extremum seeking on uniquenessRatio (0..100) minimising the "
       "p8 entropy of the horopter segmentation, unconstrained",
       {"uniquenessRatio=0:100"},
       "p8-entropy",
       {},
       "es",
       {"preset=paper"},
       {},
       {}},
  };
  return presets;
}

const Preset* RecommendedPreset(const std::string& matcher) {
  for (const auto& p : Presets()) {
    for (const auto& m : p.recommended_for) {
      if (m == matcher) return &p;
    }
  }
  return nullptr;
}

const Preset& FindPreset(const std::string& name) {
  std::vector<std::string> known;
  for (const auto& p : Presets()) {
    if (p.name == name) return p;
    known.push_back(p.name);
  }
  throw NotFound("unknown preset '" + name + "' (known: " + Join(known) + ")");
}

}  // namespace stereoloop::cli
