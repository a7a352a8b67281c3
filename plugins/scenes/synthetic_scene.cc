// "synthetic": the embedded procedural scene with exact ground truth (see synthetic_render.h).
//
// Spec: synthetic[:key=value,...], keys listed in kKeys. At the default camera (640x480,
// f = 500 px, B = 0.12 m) the nearest surface is at Z = 1.05 m, so every disparity is below
// 58 px and OpenCV block matching's default numDisparities = 64 covers the whole scene; the
// background plane (Z = 1.97..2.56 m) lies at 23-31 px. The default horopter is the objects'
// depth band Z = 0.95..1.6 m, i.e. 37.5..63.2 px. The GT is exact disparities in pixels, so a
// GT scale override (--gt-scale) is refused rather than ignored.
#include "scenes/synthetic_scene.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "stereoloop/error.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"
#include "stereoloop/text.h"

namespace stereoloop::scenes {
namespace {

constexpr const char* kKeys =
    "width, height, focal, baseline, seed, objects, supersample, gain, gamma, noise, mismatch, "
    "offset";

[[noreturn]] void Bad(const std::string& key, const std::string& value,
                      const std::string& allowed) {
  throw InvalidArgument("synthetic: " + key + " = '" + value + "': " + allowed);
}

double ParseReal(const std::string& key, const std::string& value, double lo, double hi,
                 bool lo_open, const std::string& allowed) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(value.c_str(), &end);
  if (value.empty() || end != value.c_str() + value.size() || errno != 0 || !std::isfinite(v) ||
      v < lo || (lo_open && v == lo) || v > hi) {
    Bad(key, value, allowed);
  }
  return v;
}

long ParseInt(const std::string& key, const std::string& value, long lo, long hi,
              const std::string& allowed) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(value.c_str(), &end, 10);
  if (value.empty() || end != value.c_str() + value.size() || errno != 0 || v < lo || v > hi) {
    Bad(key, value, allowed);
  }
  return v;
}

// SplitMix64's finaliser: neighbouring seeds give unrelated cv::RNG states.
std::uint64_t MixSeed(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace

SyntheticOptions ParseSyntheticOptions(const std::string& args) {
  SyntheticOptions o;
  std::istringstream in(args);
  std::string item;
  while (std::getline(in, item, ',')) {
    item = Trim(item);
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string::npos) {
      throw InvalidArgument("synthetic: option '" + item +
                            "' has no value; write key=value "
                            "(keys: " +
                            std::string(kKeys) + ")");
    }
    const std::string key = Trim(item.substr(0, eq));
    const std::string value = Trim(item.substr(eq + 1));
    if (key == "width") {
      o.width = static_cast<int>(ParseInt(key, value, 64, 4096, "must be an integer 64..4096"));
    } else if (key == "height") {
      o.height = static_cast<int>(ParseInt(key, value, 48, 4096, "must be an integer 48..4096"));
    } else if (key == "focal") {
      o.focal_px = ParseReal(key, value, 0.0, 1e5, true, "must be a focal length > 0 px");
    } else if (key == "baseline") {
      o.baseline_m = ParseReal(key, value, 0.0, 10.0, true, "must be in (0, 10] m");
    } else if (key == "seed") {
      o.seed = static_cast<std::uint32_t>(
          ParseInt(key, value, 0, 4294967295L, "must be an integer 0..4294967295"));
    } else if (key == "objects") {
      o.objects = static_cast<int>(ParseInt(key, value, 0, 5, "must be an integer 0..5"));
    } else if (key == "supersample") {
      o.supersample = static_cast<int>(ParseInt(key, value, 1, 4, "must be an integer 1..4"));
    } else if (key == "gain") {
      o.gain = ParseReal(key, value, 0.0, 10.0, true, "must be in (0, 10]");
    } else if (key == "gamma") {
      o.gamma = ParseReal(key, value, 0.1, 10.0, false, "must be in 0.1..10");
    } else if (key == "noise") {
      o.noise = ParseReal(key, value, 0.0, 100.0, false, "must be a sigma 0..100 grey levels");
    } else if (key == "mismatch") {
      o.mismatch = ParseReal(key, value, 0.0, 10.0, true, "must be a right-view gain in (0, 10]");
    } else if (key == "offset") {
      o.offset = ParseReal(key, value, -255.0, 255.0, false, "must be -255..255 grey levels");
    } else {
      throw InvalidArgument("synthetic: unknown option '" + key +
                            "' (allowed: " + std::string(kKeys) + ")");
    }
  }
  return o;
}

namespace {

// Renderings depend on the geometry, the texture seed and the sampling only; photometry is
// applied per call. Photometric sweeps (illumination experiments, schedules over frames) load
// the same scene many times with other gains or noise, so the last few renderings are kept.
// Entries are shared read-only: pairs get copies of the GT and new images.
class RenderingCache {
 public:
  std::shared_ptr<const SyntheticRendering> Get(const SyntheticOptions& o) {
    const Key key{o.width, o.height, o.Focal(), o.baseline_m, o.seed, o.objects, o.supersample};
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& [k, r] : entries_) {
        if (k == key) return r;
      }
    }
    // Render outside the lock; two threads asking for the same scene at once both render it.
    auto rendering = std::make_shared<const SyntheticRendering>(RenderSyntheticScene(o));
    std::lock_guard<std::mutex> lock(mutex_);
    entries_.emplace_front(key, rendering);
    if (entries_.size() > kCapacity) entries_.pop_back();
    return rendering;
  }

 private:
  // About 6 MB per entry at 640x480.
  static constexpr std::size_t kCapacity = 4;
  using Key = std::tuple<int, int, double, double, std::uint32_t, int, int>;
  std::mutex mutex_;
  std::deque<std::pair<Key, std::shared_ptr<const SyntheticRendering>>> entries_;
};

RenderingCache& Cache() {
  static RenderingCache cache;
  return cache;
}

}  // namespace

StereoPair MakeSyntheticPair(const SyntheticOptions& options, const std::string& args) {
  const std::shared_ptr<const SyntheticRendering> rendering = Cache().Get(options);
  const SyntheticRendering& r = *rendering;
  StereoPair pair;
  pair.name = args.empty() ? "synthetic" : "synthetic:" + args;
  // Distinct noise streams for the two views, both fixed by the seed.
  pair.left = ApplyPhotometry(r.left_radiance, options.gain, options.gamma, 1.0, 0.0, options.noise,
                              MixSeed(2ull * options.seed));
  pair.right = ApplyPhotometry(r.right_radiance, options.gain, options.gamma, options.mismatch,
                               options.offset, options.noise, MixSeed(2ull * options.seed + 1));
  pair.camera = r.camera;
  GroundTruth gt;
  gt.disparity = r.disparity.clone();
  gt.valid = r.valid.clone();
  gt.nonoccluded = r.nonoccluded.clone();
  double max_d = 0.0;
  cv::minMaxLoc(gt.disparity, nullptr, &max_d, nullptr, nullptr, gt.valid);
  pair.ground_truth = std::move(gt);
  pair.max_disparity_hint = max_d;
  pair.default_horopter_px = cv::Vec2d(r.camera.DisparityFromDepth(kSyntheticObjectsFarZ),
                                       r.camera.DisparityFromDepth(kSyntheticObjectsNearZ));
  return pair;
}

namespace {

class SyntheticSource : public SceneSource {
 public:
  StereoPair Load(const SceneRequest& request) const override {
    // The GT is computed in pixels, not stored with a scale: an override could only be a
    // mistake, and ignoring it would hide that.
    if (request.gt_scale) {
      throw InvalidArgument(
          "synthetic: --gt-scale does not apply: the synthetic scene's ground "
          "truth is exact, in pixels; drop --gt-scale (or gt_scale)");
    }
    return MakeSyntheticPair(ParseSyntheticOptions(request.args), request.args);
  }
};

}  // namespace
}  // namespace stereoloop::scenes

STEREOLOOP_REGISTER_SCENE(stereoloop::scenes::SyntheticSource, "synthetic",
                          "procedural scene with exact GT (default); keys: width, height, focal, "
                          "baseline, seed, objects, supersample, gain, gamma, noise, mismatch, "
                          "offset")
