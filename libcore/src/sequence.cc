#include "stereoloop/sequence.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <set>
#include <system_error>
#include <type_traits>
#include <utility>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "stereoloop/error.h"
#include "stereoloop/registry.h"
#include "stereoloop/text.h"

namespace fs = std::filesystem;

namespace stereoloop {

namespace {

// The largest blur a schedule takes [px]: beyond it every textured scene is flat.
constexpr double kMaxBlur = 50.0;

// All of `text` as a number of type T (finite for doubles); false otherwise.
template <class T>
bool ParseAll(const std::string& text, T* value) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, *value);
  if (ec != std::errc() || ptr != end) return false;
  if constexpr (std::is_floating_point_v<T>) return std::isfinite(*value);
  return true;
}

// "A:B" -> {A, B}; "A" -> {A, A} when `single_allowed`.
template <class A, class B>
bool ParsePair(const std::string& text, bool single_allowed, A* a, B* b) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    if (!single_allowed || !ParseAll(text, a)) return false;
    *b = static_cast<B>(*a);
    return true;
  }
  return ParseAll(text.substr(0, colon), a) && ParseAll(text.substr(colon + 1), b);
}

// Shortest text that reads back as the same double.
std::string FormatScheduleNumber(double v) {
  char buffer[32];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return std::string(buffer, ec == std::errc() ? ptr : buffer);
}

std::string FormatRange(double start, double end) {
  return start == end ? FormatScheduleNumber(start) : FormatScheduleNumber(start) + ":" + FormatScheduleNumber(end);
}

bool Positive(double v) { return std::isfinite(v) && v > 0.0; }

// 64-bit mix (splitmix64 finaliser) so that nearby (seed, t) give unrelated noise streams.
std::uint64_t Mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// gain * 255 * (I/255)^gamma + noise, clamped to 0..255. Gain and gamma go through one 256-entry
// table; with noise the table is float so the noise is added before the single rounding.
// Gaussian blur of `sigma` px (kernel +-3 sigma, edges replicated); the image itself at 0.
cv::Mat Blurred(const cv::Mat& image, double sigma) {
  if (sigma <= 0.0) return image;
  cv::Mat out;
  cv::GaussianBlur(image, out, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  return out;
}

cv::Mat Render(const cv::Mat& image, double gain, double gamma, double noise_sigma, cv::RNG* rng) {
  cv::Mat lut(1, 256, CV_32F);
  for (int i = 0; i < 256; ++i) {
    lut.at<float>(i) = static_cast<float>(gain * 255.0 * std::pow(i / 255.0, gamma));
  }
  cv::Mat out;
  if (noise_sigma <= 0.0) {
    cv::Mat lut8;
    lut.convertTo(lut8, CV_8U);  // Rounds and saturates.
    cv::LUT(image, lut8, out);
    return out;
  }
  cv::Mat value;
  cv::LUT(image, lut, value);
  cv::Mat noise(image.size(), CV_32F);
  rng->fill(noise, cv::RNG::NORMAL, 0.0, noise_sigma);
  value += noise;
  value.convertTo(out, CV_8U);
  return out;
}

}  // namespace

bool PhotometricSchedule::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error != nullptr) *error = "PhotometricSchedule::" + message;
    return false;
  };
  if (frames < 1) return fail("frames = " + std::to_string(frames) + "; must be >= 1");
  if (!Positive(exposure_start) || !Positive(exposure_end)) {
    return fail("exposure = " + FormatRange(exposure_start, exposure_end) + "; must be > 0");
  }
  if (!Positive(mismatch_start) || !Positive(mismatch_end)) {
    return fail("mismatch = " + FormatRange(mismatch_start, mismatch_end) + "; must be > 0");
  }
  if (gain_step_frame < -1 || gain_step_frame >= frames) {
    return fail("gain_step_frame = " + std::to_string(gain_step_frame) +
                "; must be -1 (no step) or a frame 0.." + std::to_string(frames - 1));
  }
  if (!Positive(gain_step)) return fail("gain_step = " + FormatScheduleNumber(gain_step) + "; must be > 0");
  if (!Positive(gamma)) return fail("gamma = " + FormatScheduleNumber(gamma) + "; must be > 0");
  if (!std::isfinite(noise_sigma) || noise_sigma < 0.0) {
    return fail("noise_sigma = " + FormatScheduleNumber(noise_sigma) + "; must be >= 0 grey levels");
  }
  if (!(blur_start >= 0.0 && blur_end >= 0.0 && blur_start <= kMaxBlur && blur_end <= kMaxBlur)) {
    return fail("blur = " + FormatRange(blur_start, blur_end) + "; must be 0.." +
                FormatScheduleNumber(kMaxBlur) + " px");
  }
  return true;
}

PhotometricSchedule PhotometricSchedule::Parse(const std::string& text) {
  // Each key with the form its value must take.
  static const std::vector<std::pair<std::string, std::string>> kForms = {
      {"frames", "N, an integer >= 1 (e.g. frames=40)"},
      {"exposure", "START:END or one gain, numbers > 0 (e.g. exposure=1:0.4)"},
      {"mismatch", "START:END or one right/left gain ratio, numbers > 0 (e.g. mismatch=1:1.3)"},
      {"step",
       "FRAME:GAIN, a frame 0..frames-1 (or -1 for none) and a gain > 0 (e.g. "
       "step=20:1.5)"},
      {"gamma", "G, a number > 0 (e.g. gamma=1.2)"},
      {"noise", "SIGMA, Gaussian noise in grey levels >= 0 (e.g. noise=2)"},
      {"blur", "START:END or one sigma, Gaussian blur in px, 0..50 (e.g. blur=0:1.5)"},
      {"seed", "N, an unsigned integer (e.g. seed=3)"},
  };
  PhotometricSchedule s;
  const std::string context = "schedule '" + text + "'";
  if (Trim(text).empty()) return s;
  std::string known;
  for (const auto& [key, form] : kForms) known += (known.empty() ? "" : ", ") + key;
  std::set<std::string> seen;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = Trim(text.substr(start, comma - start));
    start = comma + 1;
    const auto eq = item.find('=');
    if (eq == std::string::npos) {
      throw InvalidArgument(context + ": '" + item + "' is not KEY=VALUE (keys: " + known + ")");
    }
    const std::string key = Trim(item.substr(0, eq));
    const std::string value = Trim(item.substr(eq + 1));
    const auto form =
        std::find_if(kForms.begin(), kForms.end(), [&](const auto& f) { return f.first == key; });
    if (form == kForms.end()) {
      throw InvalidArgument(context + ": unknown key '" + key + "' in " + item +
                            " (keys: " + known + ")");
    }
    auto bad = [&](const std::string& why) {
      return InvalidArgument(context + ": " + key + "=" + value + " " + why + "; expected " + key +
                             "=" + form->second);
    };
    if (!seen.insert(key).second) throw bad("gives '" + key + "' a second time");
    bool ok = false;
    if (key == "frames") {
      ok = ParseAll(value, &s.frames) && s.frames >= 1;
    } else if (key == "exposure") {
      ok = ParsePair(value, true, &s.exposure_start, &s.exposure_end) &&
           Positive(s.exposure_start) && Positive(s.exposure_end);
    } else if (key == "mismatch") {
      ok = ParsePair(value, true, &s.mismatch_start, &s.mismatch_end) &&
           Positive(s.mismatch_start) && Positive(s.mismatch_end);
    } else if (key == "step") {
      ok = ParsePair(value, false, &s.gain_step_frame, &s.gain_step) && s.gain_step_frame >= -1 &&
           Positive(s.gain_step);
    } else if (key == "gamma") {
      ok = ParseAll(value, &s.gamma) && Positive(s.gamma);
    } else if (key == "noise") {
      ok = ParseAll(value, &s.noise_sigma) && s.noise_sigma >= 0.0;
    } else if (key == "blur") {
      ok = ParsePair(value, true, &s.blur_start, &s.blur_end) && s.blur_start >= 0.0 &&
           s.blur_end >= 0.0 && s.blur_start <= kMaxBlur && s.blur_end <= kMaxBlur;
    } else if (key == "seed") {
      ok = ParseAll(value, &s.seed);
    }
    if (!ok) throw bad("is not valid");
  }
  if (s.gain_step_frame >= s.frames) {
    throw InvalidArgument(context + ": step=" + std::to_string(s.gain_step_frame) + ":" +
                          FormatScheduleNumber(s.gain_step) + " is past the last frame " +
                          std::to_string(s.frames - 1) + "; expected step=" + kForms[3].second);
  }
  std::string error;
  if (!s.IsValid(&error)) throw InvalidArgument(context + ": " + error);
  return s;
}

std::string PhotometricSchedule::ToString() const {
  return "frames=" + std::to_string(frames) +
         ",exposure=" + FormatRange(exposure_start, exposure_end) +
         ",mismatch=" + FormatRange(mismatch_start, mismatch_end) +
         ",step=" + std::to_string(gain_step_frame) + ":" + FormatScheduleNumber(gain_step) +
         ",gamma=" + FormatScheduleNumber(gamma) + ",noise=" + FormatScheduleNumber(noise_sigma) +
         ",blur=" + FormatRange(blur_start, blur_end) + ",seed=" + std::to_string(seed);
}

StereoPair ApplySchedule(const StereoPair& base, const PhotometricSchedule& schedule, int t) {
  std::string error;
  if (!schedule.IsValid(&error)) throw InvalidArgument(error);
  if (t < 0 || t >= schedule.frames) {
    throw InvalidArgument("frame " + std::to_string(t) + " is outside the schedule's frames 0.." +
                          std::to_string(schedule.frames - 1));
  }
  if (base.left.type() != CV_8UC1 || base.right.type() != CV_8UC1) {
    throw InvalidArgument("pair '" + base.name + "': a photometric schedule needs 8-bit grey "
                          "images (CV_8UC1)");
  }
  const double s = schedule.frames > 1 ? static_cast<double>(t) / (schedule.frames - 1) : 0.0;
  const double exposure =
      schedule.exposure_start + (schedule.exposure_end - schedule.exposure_start) * s;
  const double mismatch =
      schedule.mismatch_start + (schedule.mismatch_end - schedule.mismatch_start) * s;
  const double step =
      schedule.gain_step_frame >= 0 && t >= schedule.gain_step_frame ? schedule.gain_step : 1.0;
  const double gain_left = exposure * step;

  // One generator per (seed, t), left view drawn first: frame t never depends on other frames.
  cv::RNG rng(
      Mix((static_cast<std::uint64_t>(schedule.seed) << 32) ^ static_cast<std::uint32_t>(t)));
  StereoPair out = base;  // Camera, ground truth, hints and notes are kept.
  out.name = base.name + "#" + std::to_string(t);
  const double blur = schedule.blur_start + (schedule.blur_end - schedule.blur_start) * s;
  out.left = Render(Blurred(base.left, blur), gain_left, schedule.gamma, schedule.noise_sigma, &rng);
  out.right = Render(Blurred(base.right, blur), gain_left * mismatch, schedule.gamma,
                     schedule.noise_sigma, &rng);
  return out;
}

std::vector<StereoPair> LoadSequenceFolder(const fs::path& dir, const SceneRequest& request,
                                           std::vector<SkippedFrame>* bad) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw IoError("sequence folder '" + dir.string() + "' " +
                  (fs::exists(dir, ec) ? "is not a folder" : "does not exist") +
                  "; give a folder with one subfolder per frame");
  }
  std::vector<fs::path> subfolders;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    std::error_code entry_ec;  // A broken link is no frame, and no reason to stop listing.
    if (!name.empty() && name[0] != '.' && fs::is_directory(entry.path(), entry_ec)) {
      subfolders.push_back(entry.path());
    }
  }
  if (ec) throw IoError("cannot list sequence folder '" + dir.string() + "': " + ec.message());
  std::sort(subfolders.begin(), subfolders.end(),
            [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });

  // A subfolder in no known layout (notes, outputs) is not a frame; one that is in a layout but
  // fails to load is an error, so a broken frame never silently drops out of the sequence.
  const auto sources = SceneRegistry::Instance().Entries();
  auto in_known_layout = [&](const fs::path& folder) {
    return std::any_of(sources.begin(), sources.end(),
                       [&](const auto& source) { return source.factory()->Detect(folder); });
  };
  std::vector<StereoPair> frames;
  std::vector<std::string> skipped;
  for (const auto& folder : subfolders) {
    const std::string frame = folder.filename().string();
    if (!in_known_layout(folder)) {
      skipped.push_back(frame);
      continue;
    }
    try {
      frames.push_back(LoadScene(folder.string(), request));
    } catch (const IoError& e) {
      if (bad == nullptr) {
        throw IoError("sequence '" + dir.string() + "', frame '" + frame + "': " + e.what() +
                      " (--skip-bad-frames leaves such frames out)");
      }
      bad->push_back({frame, e.what()});
    } catch (const InvalidArgument& e) {
      if (bad == nullptr) {
        throw InvalidArgument("sequence '" + dir.string() + "', frame '" + frame + "': " +
                              e.what() + " (--skip-bad-frames leaves such frames out)");
      }
      bad->push_back({frame, e.what()});
    }
  }
  if (frames.empty() && bad != nullptr && !bad->empty()) {
    throw IoError("sequence folder '" + dir.string() + "': none of its " +
                  std::to_string(bad->size()) + " frames loads; the first, '" + bad->front().frame +
                  "': " + bad->front().reason);
  }
  if (frames.empty()) {
    constexpr std::size_t kListed = 10;  // Enough to recognise the folder; the rest are counted.
    std::string tried;
    for (std::size_t i = 0; i < std::min(skipped.size(), kListed); ++i) {
      tried += (i == 0 ? "" : ", ") + skipped[i];
    }
    if (skipped.size() > kListed) {
      tried += " and " + std::to_string(skipped.size() - kListed) + " more";
    }
    throw IoError("sequence folder '" + dir.string() + "' has no subfolder in a known dataset " +
                  "layout (one subfolder per frame, e.g. Middlebury imL.png/imR.png); tried: " +
                  (tried.empty() ? "none (no subfolders)" : tried));
  }
  return frames;
}

}  // namespace stereoloop
