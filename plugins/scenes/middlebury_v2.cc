// "middlebury2003": the Middlebury 2001 and 2003 stereo sets (tsukuba, venus, teddy, cones, ...).
//
// Two naming schemes are accepted:
//  - the v2 evaluation names: imL.png / imR.png, groundtruth.png, nonocc.png (and all.png,
//    disc.png, info.txt whose line 1 is the GT scale and line 2 the disparity count);
//  - the original archive names: im2 / im6 (.png or .ppm) with disp2 (.png or .pgm) as the left
//    GT, and tsukuba's scene1.row3.col3.ppm / scene1.row3.col4.ppm with truedisp.row3.col3.pgm.
// GT values are disparities times a per-scene scale, 0 = unknown. The scale comes from
// --gt-scale, else line 1 of info.txt, else the scene's folder name for the four classic scenes
// at their published size: tsukuba 384 px wide -> 16, venus 434 -> 8, teddy and cones 450 -> 4
// (the quarter-size 2003 images). Any other scene or size has to be told (--gt-scale), because a
// wrong guess would silently scale every disparity.
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "scenes/scene_loading.h"
#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace fs = std::filesystem;

namespace stereoloop::scenes {
namespace {

struct V2Naming {
  std::vector<const char*> left, right, gt;
};

// In order of preference; the v2 evaluation names first.
const std::vector<V2Naming>& Namings() {
  static const std::vector<V2Naming> kNamings = {
      {{"imL.png"}, {"imR.png"}, {"groundtruth.png"}},
      {{"im2.png", "im2.ppm"}, {"im6.png", "im6.ppm"}, {"disp2.png", "disp2.pgm"}},
      {{"scene1.row3.col3.ppm"}, {"scene1.row3.col4.ppm"}, {"truedisp.row3.col3.pgm"}},
  };
  return kNamings;
}

std::optional<fs::path> First(const fs::path& dir, const std::vector<const char*>& names) {
  for (const char* n : names) {
    if (HasFile(dir, n)) return dir / n;
  }
  return std::nullopt;
}

struct KnownScene {
  const char* name;
  int width;  // [px] at the size the scale belongs to.
  double scale;
  const char* year;
};
constexpr KnownScene kKnownScenes[] = {
    {"tsukuba", 384, 16.0, "2001"},
    {"venus", 434, 8.0, "2001"},
    {"teddy", 450, 4.0, "2003"},
    {"cones", 450, 4.0, "2003"},
};

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Lines 1 and 2 of info.txt when they are numbers.
struct Info {
  std::optional<double> scale, ndisp;
};
Info ReadInfo(const fs::path& dir) {
  Info info;
  if (!HasFile(dir, "info.txt")) return info;
  std::ifstream in(dir / "info.txt");
  std::string line;
  const auto number = [](const std::string& text) -> std::optional<double> {
    std::istringstream is(text);
    double v = 0.0;
    if (is >> v && v > 0.0) return v;
    return std::nullopt;
  };
  if (std::getline(in, line)) info.scale = number(line);
  if (std::getline(in, line)) info.ndisp = number(line);
  return info;
}

class MiddleburyV2Source : public SceneSource {
 public:
  bool Detect(const fs::path& dir) const override {
    for (const auto& n : Namings()) {
      if (First(dir, n.left) && First(dir, n.right)) return true;
    }
    return false;
  }

  StereoPair Load(const SceneRequest& request) const override {
    const fs::path dir = RequireFolder(request, "middlebury2003");
    const V2Naming* naming = nullptr;
    for (const auto& n : Namings()) {
      if (First(dir, n.left)) {
        naming = &n;
        break;
      }
    }
    if (naming == nullptr) {
      throw IoError("folder '" + dir.string() +
                    "' has no Middlebury 2001/2003 left image (imL.png, im2.png/.ppm or "
                    "scene1.row3.col3.ppm)");
    }
    const fs::path left_path = *First(dir, naming->left);
    const auto right_path = First(dir, naming->right);
    if (!right_path) {
      throw IoError("right image '" + (dir / naming->right.front()).string() +
                    "' is missing beside '" + left_path.filename().string() +
                    "'; a Middlebury pair needs both views");
    }

    StereoPair pair;
    const std::string scene = FolderName(dir);
    const KnownScene* known = nullptr;
    for (const auto& k : kKnownScenes) {
      if (Lower(scene) == k.name) known = &k;
    }
    pair.name = std::string("middlebury") + (known ? known->year : "2003") + "/" + scene;
    pair.left = ReadGrayImage(left_path, &pair.notes);
    pair.right = ReadGrayImage(*right_path, &pair.notes);
    RequireSameSize(pair.left, pair.right, left_path, *right_path);

    const Info info = ReadInfo(dir);
    if (const auto gt_path = First(dir, naming->gt)) {
      const double scale = GtScale(request, info, known, scene, pair.left.cols, *gt_path, &pair);
      // Palette PNGs (tsukuba) decode as three channels unless read as grey.
      const cv::Mat coded = ReadGray8(*gt_path);
      RequireSize(coded, pair.left.size(), *gt_path, "ground truth");
      GroundTruth gt = GroundTruthFromCoded(coded, scale);
      if (const auto mask = FindFirst(dir, {"nonocc.png"})) {
        const cv::Mat m = ReadGray8(*mask);
        RequireSize(m, pair.left.size(), *mask, "occlusion mask");
        gt.nonoccluded = MaskOf255(m);
      }
      pair.max_disparity_hint = MaxKnownDisparity(gt);
      pair.ground_truth = std::move(gt);
    }
    if (!pair.max_disparity_hint && info.ndisp) pair.max_disparity_hint = info.ndisp;
    return pair;
  }

 private:
  static double GtScale(const SceneRequest& request, const Info& info, const KnownScene* known,
                        const std::string& scene, int width, const fs::path& gt_path,
                        StereoPair* pair) {
    if (const auto s = ScaleOverride(request)) return *s;
    if (info.scale) return *info.scale;
    if (known != nullptr && known->width == width) {
      pair->notes.push_back("GT scale " + FormatNumber(known->scale) + " assumed for scene '" +
                            scene + "' (no info.txt); --gt-scale overrides");
      return known->scale;
    }
    throw InvalidArgument("ground truth '" + gt_path.string() +
                          "': its scale (stored value per pixel of "
                          "disparity) is unknown: there is no info.txt and '" +
                          scene + "' (" + std::to_string(width) +
                          " px wide) is not one of tsukuba (384, 16), venus (434, 8), "
                          "teddy or cones (450, 4); give it with --gt-scale");
  }
};

}  // namespace
}  // namespace stereoloop::scenes

STEREOLOOP_REGISTER_SCENE(stereoloop::scenes::MiddleburyV2Source, "middlebury2003",
                          "Middlebury 2001/2003 folder (imL/imR + groundtruth.png, or im2/im6 + "
                          "disp2); GT scale from info.txt or the scene name")
