// Sequences of stereo pairs for online adaptation (`stereoloop track`): a folder of pairs, or one
// scene under a photometric schedule (the plant for the paper's claim of robustness to variable
// illumination).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "stereoloop/scene.h"
#include "stereoloop/stereo_pair.h"

namespace stereoloop {

// How the images change over the frames of a synthetic sequence. Each effect is applied to the
// base pair's images (ground truth and camera stay), frame t = 0 .. frames-1, s = t / (frames-1):
//   left  = clamp(gain_L(t) * 255 * (B_t(I)/255)^gamma + noise),
//   right = clamp(gain_R(t) * 255 * (B_t(I)/255)^gamma + noise), with
//   gain_L(t) = exposure(t) * step(t),  gain_R(t) = gain_L(t) * mismatch(t),
// B_t a Gaussian blur of sigma blur(t) px (defocus, before the sensor's gain and noise; none at 0).
struct PhotometricSchedule {
  int frames = 30;                   // >= 1.
  double exposure_start = 1.0;       // Exposure ramp: gain from start to end, linear in s (> 0).
  double exposure_end = 1.0;
  int gain_step_frame = -1;          // Frame from which `gain_step` multiplies both views; -1 none.
  double gain_step = 1.0;            // > 0.
  double mismatch_start = 1.0;       // Right/left gain ratio drifting linearly (> 0).
  double mismatch_end = 1.0;
  double gamma = 1.0;                // > 0, applied to normalised intensities.
  double noise_sigma = 0.0;          // Gaussian noise [grey levels], >= 0, fresh per frame.
  double blur_start = 0.0;           // Gaussian blur sigma [px], >= 0, linear in s; 0 = none.
  double blur_end = 0.0;
  unsigned seed = 1;                 // Noise seed.

  bool IsValid(std::string* error) const;
  // "frames=40,exposure=1:0.4,mismatch=1:1.3,step=20:1.5,gamma=1,noise=2,blur=0:1.5,seed=3";
  // unknown keys or bad values throw InvalidArgument naming the key, the value and the allowed
  // form. An empty text gives the defaults; exposure, mismatch and blur also take one value
  // (constant).
  static PhotometricSchedule Parse(const std::string& text);
  std::string ToString() const;
};

// Frame t of `base` under `schedule` (name "<base name>#t"). Deterministic for a seed and t.
// Throws InvalidArgument for an invalid schedule or t outside [0, frames).
StereoPair ApplySchedule(const StereoPair& base, const PhotometricSchedule& schedule, int t);

// A frame of a sequence folder that did not load, and why.
struct SkippedFrame {
  std::string frame;   // The subfolder's name.
  std::string reason;  // The loader's message (a missing or unreadable image, views of two sizes).
};

// A folder of pairs: every subfolder (sorted by name) is one frame, loaded with LoadScene
// (`request` carries GT scale etc.). Subfolders in no known dataset layout are not frames. One
// in a layout that fails to load (an image missing or unreadable, left and right of different
// sizes) is an error naming the frame, or, when `skipped` is given, left out and listed there.
// Frames may differ in size from each other (the consumer decides: `track` restarts its
// adaptation). Throws IoError when the folder is missing or has no loadable subfolder.
std::vector<StereoPair> LoadSequenceFolder(const std::filesystem::path& dir,
                                           const SceneRequest& request = {},
                                           std::vector<SkippedFrame>* skipped = nullptr);

}  // namespace stereoloop
