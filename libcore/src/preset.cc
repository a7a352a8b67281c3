#include "stereoloop/preset.h"

#include <algorithm>
#include <mutex>

#include "stereoloop/error.h"
#include "stereoloop/objective.h"

namespace stereoloop {

namespace {

std::vector<Preset> BuiltInPresets() {
  std::vector<Preset> presets = {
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
       {},
       {}},
      {"bm-expected-error",
       "Study 6's loop for block matching (docs/results.md): bayes (Study 8's most "
       "sample-efficient controller) on uniquenessRatio 0..50, blockSize 7..35, "
       "textureThreshold 0..20 and speckleWindowSize 0..200 (speckleRange 4), minimising the "
       "learned confidence's predicted-bad-2 subject to predicted-err-2 and predicted-wrong-2 no "
       "higher than at the start",
       {"uniquenessRatio=0:50", "blockSize=7:35", "textureThreshold=0:20",
        "speckleWindowSize=0:200"},
       "predicted-bad-2",
       // The count bound since the cost model reads the window (feature version 5): with the rate
       // bound alone the loop bought density with outliers on 1 of the 8 training scenes
       // (tsukuba, +0.4 points of gt-err-2; Study 6, docs/results.md).
       {"predicted-err-2<=start", "predicted-wrong-2<=start"},
       "bayes",
       {},
       {"speckleRange=4"},
       {"opencv-bm", "fast-bm"},
       {}},
      {"sgbm-expected-error",
       "Study 6's loop for semi-global matching: bayes from OpenCV's sample parameters "
       "(samples/cpp/stereo_match.cpp) on blockSize 3..15, P1 50..1000, P2 400..4000, "
       "uniquenessRatio 0..30, speckleWindowSize 0..200, speckleRange 1..4, disp12MaxDiff 0..5 "
       "and preFilterCap 5..63, minimising predicted-bad-2 subject to predicted-err-2 no higher "
       "and lr-consistency no lower than at the start; tune's default for opencv-sgbm (on "
       "Study 6's test scenes it dominates OpenCV's sample on 8 of 9)",
       {"blockSize=3:15", "P1=50:1000", "P2=400:4000", "uniquenessRatio=0:30",
        "speckleWindowSize=0:200", "speckleRange=1:4", "disp12MaxDiff=0:5",
        "preFilterCap=5:63"},
       "predicted-bad-2",
       // The left-right bound: on the training scenes the loop otherwise switched SGBM's own
       // tests off (uniquenessRatio 0, disp12MaxDiff 5), adding wrong pixels the disparity-only
       // model cannot tell (Study 6: 6 of 8 dominated with it, 5 of 8 without).
       {"predicted-err-2<=start", "lr-consistency>=start"},
       "bayes",
       {},
       {"blockSize=5", "P1=200", "P2=800", "uniquenessRatio=10", "speckleWindowSize=100",
        "speckleRange=2", "disp12MaxDiff=1", "preFilterCap=63", "mode=0"},
       {"opencv-sgbm"},
       {}},
      {"bm-online",
       "track's and AdaptiveMatcher's loop for fast-bm (Study 7, docs/results.md): "
       "frame-search on every frame over uniquenessRatio 0..50 and speckleWindowSize 0..200 "
       "(speckleRange 4), decided in one batch on the frame's search and refined around the "
       "best point, with blockSize 7..35 probed one step away on every search, minimising "
       "search-predicted-bad-2 subject to search-predicted-wrong-2 no higher than at the start "
       "point on the same frame",
       {"uniquenessRatio=0:50", "blockSize=7:35", "speckleWindowSize=0:200"},
       "search-predicted-bad-2",
       {"search-predicted-wrong-2<=start"},
       "frame-search",
       {},
       {"speckleRange=4"},
       {},
       {"fast-bm"}},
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
       {},
       {}},
  };
  std::sort(presets.begin(), presets.end(),
            [](const Preset& a, const Preset& b) { return a.name < b.name; });
  return presets;
}

struct PresetTable {
  std::mutex mutex;
  std::vector<Preset> presets = BuiltInPresets();  // Sorted by name.
};

PresetTable& Table() {
  static PresetTable table;
  return table;
}

}  // namespace

std::vector<Preset> Presets() {
  PresetTable& table = Table();
  std::lock_guard<std::mutex> lock(table.mutex);
  return table.presets;
}

Preset FindPreset(const std::string& name) {
  std::string known;
  for (const auto& p : Presets()) {
    if (p.name == name) return p;
    known += (known.empty() ? "" : ", ") + p.name;
  }
  throw NotFound("unknown preset '" + name + "' (known: " + known + ")");
}

namespace {

// The first preset whose list `field` names `matcher`.
bool PresetListing(const std::string& matcher, std::vector<std::string> Preset::*field,
                   Preset* preset) {
  for (const auto& p : Presets()) {
    const std::vector<std::string>& names = p.*field;
    if (std::find(names.begin(), names.end(), matcher) != names.end()) {
      if (preset) *preset = p;
      return true;
    }
  }
  return false;
}

}  // namespace

bool RecommendedPreset(const std::string& matcher, Preset* preset) {
  return PresetListing(matcher, &Preset::recommended_for, preset);
}

bool RecommendedOnlinePreset(const std::string& matcher, Preset* preset) {
  return PresetListing(matcher, &Preset::recommended_online_for, preset);
}

void AddPreset(Preset preset) {
  if (preset.name.empty()) throw Error("a preset needs a name");
  PresetTable& table = Table();
  std::lock_guard<std::mutex> lock(table.mutex);
  for (const auto& p : table.presets) {
    if (p.name == preset.name) throw Error("preset '" + preset.name + "' is already registered");
  }
  table.presets.push_back(std::move(preset));
  std::sort(table.presets.begin(), table.presets.end(),
            [](const Preset& a, const Preset& b) { return a.name < b.name; });
}

}  // namespace stereoloop
