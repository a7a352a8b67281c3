// AdaptiveMatcher: the tuned or self-tuning matcher behind one call per frame, for programs that
// link the library (a robot's perception node).
//
//   stereoloop::AdaptiveMatcher matcher(stereoloop::ReadConfig("best_config.yaml"));
//   for (;;) {
//     const stereoloop::AdaptiveFrame& f = matcher.Compute(left, right);  // cv::Mat, 8-bit
//     use(f.disparity.value);  // CV_32FC1 [px], NaN where invalid (f.disparity.valid == 0)
//   }
//
// Fixed mode runs the configured matcher with the configured parameters. Adaptive mode runs one
// online controller step per frame (Controller::Start / Step, the `es` controller by default):
// the frame's objective is measured on the frame's own disparity and the controller moves the
// actuators for the next frame, so the parameters follow the scene and the lighting.
//
// Per-frame cost is bounded: no trace or memo grows (the state is fixed-size); a per-frame time
// budget skips the frame's measurement and controller step (the parameters are reused) when the
// matcher's time plus the expected adaptation time would exceed it. Steady-state allocation:
// the grey conversion and NaN-marking buffers, the frame's parameter and metric maps and the
// snapshots are reused between frames (same size, same keys); what still allocates per frame is
// outside this class's control: the matcher's and the metrics' output images (the plugin
// interfaces return them by value), and a few small vectors/maps in the controller step and the
// actuator mapping (Controller::Step, MatcherPlant::ToParameters).
//
// Threading: Compute() and Reset() must not run concurrently with each other (one instance per
// camera thread; give another thread its own instance). Parameters(), LastMetrics() and Stats()
// may be called from any thread at any time, also while Compute() runs: they return copies taken
// under a lock. The AdaptiveFrame returned by Compute() stays valid until the next Compute() or
// Reset() on the same instance.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "stereoloop/config.h"
#include "stereoloop/controller.h"
#include "stereoloop/disparity.h"
#include "stereoloop/horopter.h"
#include "stereoloop/matcher.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/metric.h"
#include "stereoloop/objective.h"
#include "stereoloop/stereo_pair.h"

namespace stereoloop {

// What one frame gave.
struct AdaptiveFrame {
  int frame = -1;  // 0-based count since construction or Reset().
  // value: CV_32FC1 [px], NaN where invalid; valid: CV_8UC1, 255 where the matcher produced one.
  Disparity disparity;
  ParameterSet parameters;  // Every matcher parameter this frame ran with.
  // The objective's metrics (adaptive mode) and adaptive.metrics, measured on this frame; empty
  // when the measurement was skipped.
  std::map<std::string, MetricValue> metrics;
  // The objective's cost on this frame (adaptive mode); NaN when not measured.
  double cost = 0.0;
  bool adapted = false;       // The controller took a step after this frame.
  std::string skipped;        // Why the measurement/step was skipped; empty otherwise.
  // Set on a frame whose size differs from the frame before it: what the controller had learnt
  // was on other images (another camera or crop), so the adaptation restarted from the start
  // point, as Reset() does (counters cleared), before this frame ran. Empty otherwise.
  std::string note;
  double matcher_ms = 0.0;    // Matcher run (grey conversion included) [ms].
  double adaptation_ms = 0.0; // Metrics, objective and controller step [ms].
  double total_ms = 0.0;      // The whole Compute() call [ms].
};

// Counters since construction or Reset().
struct AdaptiveStats {
  int frames = 0;
  int adapted = 0;  // Frames after which the controller stepped.
  // Frames whose measurement was skipped for the time budget (adaptive.frame_budget_ms), or whose
  // search waited for adaptive.max_overhead's account.
  int skipped = 0;
  double mean_total_ms = 0.0;
  double expected_adaptation_ms = 0.0;  // Running estimate the budget decision uses.
};

class AdaptiveMatcher {
 public:
  // Built from a config (see config.h): matcher and parameters (the start point), actuators
  // (default uniquenessRatio over its domain), objective and constraints (default p8-entropy with
  // voxel-count >= half the first frame's, as `stereoloop tune` does), controller (default es; it
  // must have an online mode) and options, horopter (px, or m with the camera), camera (attached
  // to every frame, for metrics that need one), adaptive.{mode, frame_budget_ms, metrics}.
  // Loads the default plugin modules first (LoadDefaultPluginModules). Throws NotFound /
  // InvalidArgument with the config's key for anything wrong.
  explicit AdaptiveMatcher(const RunConfig& config);
  // ReadConfig(file) and the above.
  static std::unique_ptr<AdaptiveMatcher> FromFile(const std::filesystem::path& file);
  ~AdaptiveMatcher();
  AdaptiveMatcher(const AdaptiveMatcher&) = delete;
  AdaptiveMatcher& operator=(const AdaptiveMatcher&) = delete;

  // One rectified pair, CV_8UC1 grey or CV_8UC3 BGR (converted to grey), same size for both.
  // A pair of another size than the frame before restarts the adaptation (AdaptiveFrame::note
  // says so). Throws InvalidArgument for empty images, another type, left and right of
  // different sizes, or parameters the image size does not allow.
  const AdaptiveFrame& Compute(const cv::Mat& left, const cv::Mat& right);

  // Back to the configured start point: controller restarted, frame count and stats cleared.
  void Reset();

  // Thread-safe snapshots (see the threading contract above).
  ParameterSet Parameters() const;  // What the next frame will run with.
  std::map<std::string, MetricValue> LastMetrics() const;
  AdaptiveStats Stats() const;

  const RunConfig& config() const { return config_; }
  AdaptiveConfig::Mode mode() const { return config_.adaptive.mode; }
  const std::string& matcher_name() const { return config_.matcher; }
  const std::vector<Actuator>& actuators() const { return actuators_; }
  const Objective& objective() const { return objective_; }

 private:
  void Start();
  const cv::Mat& Grey(const cv::Mat& image, cv::Mat* buffer, const char* which) const;
  void Measure(const Observation& observation, AdaptiveFrame* frame);
  // Books frame `f` in adaptive.max_overhead's account (before stats_ counts it).
  void AccountOverhead(const AdaptiveFrame& f);

  RunConfig config_;
  std::unique_ptr<Matcher> matcher_;
  std::unique_ptr<Matcher> right_matcher_;  // A clone of matcher_ for the right view's runs.
  // With a searching controller: a clone of the plant's matcher (sharing its caches and its
  // cost right view) that runs the frames the controller searches.
  std::unique_ptr<Matcher> search_matcher_;
  std::vector<Actuator> actuators_;
  Objective objective_;
  Objective initial_objective_;  // As configured (relative constraints unresolved).
  bool default_objective_ = false;
  std::unique_ptr<Controller> controller_;
  std::string controller_name_;
  // The controller searches each frame (Controller::SearchesEachFrame): it measures its points on
  // plant_, set to each frame, instead of stepping once per frame.
  bool searches_ = false;
  std::optional<Horopter> horopter_;
  StereoPair placeholder_;                // The plant's pair: the plant is used for its space only.
  // Normalisation and lattice of the actuators; the frames' measurements when searches_.
  std::unique_ptr<MatcherPlant> plant_;
  std::vector<std::string> metric_names_;
  std::vector<std::unique_ptr<Metric>> metrics_;

  StereoPair pair_;              // Headers onto the current frame (or the grey buffers).
  cv::Mat grey_left_, grey_right_;
  std::vector<double> x_;        // The controller's current normalised point.
  ParameterSet current_;         // Parameters at x_.
  ParameterSet last_good_;       // Last parameters the matcher accepted.
  cv::Size size_;
  AdaptiveFrame frame_;
  AdaptiveStats stats_;
  double sum_total_ms_ = 0.0;
  // adaptive.max_overhead's account (searching controllers): a frame's time without a search
  // [ms, running mean], the time saved up for searches [ms], and what one adds [ms, running mean].
  double plain_frame_ms_ = 0.0;
  int plain_frames_ = 0;  // Frames without a search so far.
  double overhead_credit_ms_ = 0.0;
  double expected_search_overhead_ms_ = 0.0;

  mutable std::mutex snapshot_mutex_;
  ParameterSet snapshot_parameters_;
  std::map<std::string, MetricValue> snapshot_metrics_;
  AdaptiveStats snapshot_stats_;
};

}  // namespace stereoloop
