#include "stereoloop/adaptive_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "stereoloop/error.h"
#include "stereoloop/loop.h"
#include "stereoloop/observation.h"
#include "stereoloop/plugin_module.h"
#include "stereoloop/registry.h"

namespace stereoloop {

namespace {

// Weight of the newest sample in the running estimate of the adaptation time.
constexpr double kEstimateWeight = 0.2;
// The share of adaptive.max_overhead the searches' account grants (see AccountOverhead).
constexpr double kOverheadShare = 2.0 / 3.0;

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

std::string AtKey(const std::string& key) { return "AdaptiveMatcher: key '" + key + "': "; }

}  // namespace

AdaptiveMatcher::AdaptiveMatcher(const RunConfig& config) : config_(config) {
  LoadDefaultPluginModules();
  CheckConfig(config_, "AdaptiveMatcher config");
  matcher_ = MatcherRegistry::Instance().Create(config_.matcher);
  const ParameterSpec& spec = matcher_->Spec();

  const bool adaptive = config_.adaptive.mode == AdaptiveConfig::Mode::kAdaptive;
  LoopSpec loop_spec;
  try {
    loop_spec = LoopSpecFromConfig(config_);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(std::string("AdaptiveMatcher: ") + e.what());
  }
  horopter_ = loop_spec.horopter;
  if (adaptive) {
    // No loop part configured: the matcher's recommended online preset, as `track` uses.
    try {
      ResolvePreset(&loop_spec, LoopMode::kOnline, nullptr);
    } catch (const NotFound& e) {
      throw InvalidArgument(AtKey("preset") + e.what());
    }
  }
  // The loop's names as every other face resolves them (loop.h); fixed mode runs no controller
  // step, so it needs no online mode.
  LoopRequest request;
  try {
    request = PrepareLoop(loop_spec, adaptive ? LoopMode::kOnline : LoopMode::kOffline);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(AtKey("controller") + e.what() + "; or set adaptive.mode: fixed");
  }
  for (const auto& text : request.actuators) actuators_.push_back(Actuator::Parse(text, spec));
  default_objective_ = !request.objective;
  objective_ = default_objective_ ? Objective::Parse(kDefaultObjectiveMetric, request.constraints)
                                  : std::move(*request.objective);
  if (request.penalty_weight) objective_.set_penalty_weight(*request.penalty_weight);
  initial_objective_ = objective_;
  controller_name_ = request.controller_name;
  controller_ = std::move(request.controller);

  // The plant provides the actuators' normalisation and lattice (it measures nothing here); its
  // construction also checks the fixed values and that no metric needs ground truth, which
  // frames from a camera do not have.
  placeholder_.name = "frames";
  searches_ = adaptive && controller_->SearchesEachFrame();
  MatcherPlant::Options plant_options;
  plant_options.horopter = horopter_;
  // A controller that searches each frame measures on the plant (set to each frame); the others
  // use it for the actuators' normalisation only.
  plant_options.budget.max_evaluations = searches_ ? std::numeric_limits<int>::max() / 2 : 1;
  plant_options.extra_metrics = config_.adaptive.metrics;
  try {
    plant_ = std::make_unique<MatcherPlant>(placeholder_, matcher_->Clone(), config_.parameters,
                                            actuators_, objective_, plant_options);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(std::string("AdaptiveMatcher: ") + e.what());
  }
  plant_->set_keep_trace(false);  // Nothing grows with the frames.
  if (searches_) search_matcher_ = plant_->matcher().Clone();
  std::string why;
  if (!controller_->IsValid(*plant_, &why)) {
    throw InvalidArgument(AtKey("controller_options") + "controller '" + controller_name_ +
                          "' cannot run this loop: " + why);
  }

  if (adaptive) metric_names_ = objective_.MetricNames();
  if (adaptive && default_objective_) metric_names_.push_back("voxel-count");
  for (const auto& m : config_.adaptive.metrics) {
    bool have = false;
    for (const auto& n : metric_names_) have = have || n == m;
    if (!have) metric_names_.push_back(m);
  }
  for (const auto& m : metric_names_) {
    auto metric = MetricRegistry::Instance().Create(m);
    if (metric->Info().needs_ground_truth) {
      throw InvalidArgument(AtKey("adaptive.metrics") + "metric '" + m +
                            "' needs ground truth, which camera frames do not have");
    }
    metrics_.push_back(std::move(metric));
  }
  // Searching controllers measure on the plant's matcher (search_matcher_); the plain one then
  // runs the frames between searches without the cost features' right view.
  if (!searches_) EnableCostRightViewFor(*matcher_, metric_names_);
  Start();
}

AdaptiveMatcher::~AdaptiveMatcher() = default;

std::unique_ptr<AdaptiveMatcher> AdaptiveMatcher::FromFile(const std::filesystem::path& file) {
  LoadDefaultPluginModules();
  return std::make_unique<AdaptiveMatcher>(ReadConfig(file));
}

void AdaptiveMatcher::Start() {
  const std::vector<double> x0 = plant_->DefaultPoint();
  x_ = x0;
  if (searches_) {
    controller_->StartFrames(*plant_);
  } else if (config_.adaptive.mode == AdaptiveConfig::Mode::kAdaptive) {
    x_ = controller_->Start(*plant_, x0);
  }
  current_ = plant_->ToParameters(x_);
  last_good_.clear();
  size_ = cv::Size();
  if (default_objective_) {
    objective_ = Objective::Parse(kDefaultObjectiveMetric, config_.constraints);
    if (config_.penalty_weight) objective_.set_penalty_weight(*config_.penalty_weight);
  } else {
    objective_ = initial_objective_;  // Relative constraints are measured again.
  }
  if (searches_) plant_->SetObjective(objective_);
  frame_ = AdaptiveFrame();
  stats_ = AdaptiveStats();
  plain_frame_ms_ = 0.0;
  plain_frames_ = 0;
  overhead_credit_ms_ = 0.0;
  expected_search_overhead_ms_ = 0.0;
  sum_total_ms_ = 0.0;
  std::lock_guard<std::mutex> lock(snapshot_mutex_);
  snapshot_parameters_ = current_;
  snapshot_metrics_.clear();
  snapshot_stats_ = stats_;
}

void AdaptiveMatcher::Reset() { Start(); }

const cv::Mat& AdaptiveMatcher::Grey(const cv::Mat& image, cv::Mat* buffer,
                                     const char* which) const {
  if (image.empty())
    throw InvalidArgument(std::string("AdaptiveMatcher: the ") + which + " image is empty");
  if (image.type() == CV_8UC1) return image;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, *buffer, cv::COLOR_BGR2GRAY);  // Reuses the buffer at the same size.
    return *buffer;
  }
  if (image.type() == CV_8UC4) {
    cv::cvtColor(image, *buffer, cv::COLOR_BGRA2GRAY);
    return *buffer;
  }
  throw InvalidArgument(std::string("AdaptiveMatcher: the ") + which +
                        " image must be 8-bit grey (CV_8UC1) or BGR (CV_8UC3), got type " +
                        std::to_string(image.type()));
}

void AdaptiveMatcher::Measure(const Observation& observation, AdaptiveFrame* frame) {
  for (std::size_t i = 0; i < metrics_.size(); ++i) {
    std::string why;
    if (!metrics_[i]->Applicable(observation, &why)) {
      frame->metrics[metric_names_[i]] = MetricValue::Undefined("not applicable: " + why);
      continue;
    }
    frame->metrics[metric_names_[i]] = metrics_[i]->Evaluate(observation);
  }
}

const AdaptiveFrame& AdaptiveMatcher::Compute(const cv::Mat& left, const cv::Mat& right) {
  const Clock::time_point t0 = Clock::now();
  const cv::Mat& l = Grey(left, &grey_left_, "left");
  const cv::Mat& r = Grey(right, &grey_right_, "right");
  if (l.size() != r.size()) {
    throw InvalidArgument("AdaptiveMatcher: left and right differ in size (" +
                          std::to_string(l.cols) + "x" + std::to_string(l.rows) + " vs " +
                          std::to_string(r.cols) + "x" + std::to_string(r.rows) + ")");
  }
  std::string restart_note;
  if (!size_.empty() && l.size() != size_) {
    restart_note = "the frame size changed from " + std::to_string(size_.width) + "x" +
                   std::to_string(size_.height) + " to " + std::to_string(l.cols) + "x" +
                   std::to_string(l.rows) + ": the adaptation restarted from the start point";
    Start();  // As Reset(): what was learnt on the other images does not carry over.
  }
  pair_.left = l;
  pair_.right = r;
  pair_.camera = config_.camera;
  if (size_.empty()) {
    pair_.name = "frames";
    // The configured start point must suit the image (e.g. blockSize <= height); later points
    // that break a rule are handled per frame.
    matcher_->Spec().CheckValid(current_, l.size());
    size_ = l.size();
  }

  AdaptiveFrame& f = frame_;
  f.frame = stats_.frames;
  // f.metrics keeps its entries (same names every frame) so that assigning reuses them.
  f.cost = std::numeric_limits<double>::quiet_NaN();
  f.adapted = false;
  f.skipped.clear();
  f.note = restart_note;
  f.parameters = current_;
  bool rule_broken = false;
  // A frame the controller searches runs on the plant's matcher (the cost features' right view
  // on, when the objective reads it), whose search the plant's points then share; other frames
  // on the plain matcher, at its own cost.
  bool search_frame = searches_ && controller_->SearchesNextFrame();
  std::string held;
  if (search_frame && config_.adaptive.max_overhead > 0.0 && stats_.frames > 0 &&
      overhead_credit_ms_ < expected_search_overhead_ms_) {
    // The searches may add max_overhead of the matcher's time on average: not yet.
    search_frame = false;
    held = "adaptive.max_overhead: the time saved up for searches (" +
           std::to_string(overhead_credit_ms_) + " ms) does not cover one (" +
           std::to_string(expected_search_overhead_ms_) + " ms)";
  }
  Matcher* const run = search_frame ? search_matcher_.get() : matcher_.get();
  Disparity disparity;
  try {
    disparity = run->Compute(pair_, current_);
    last_good_ = current_;
  } catch (const InvalidArgument&) {
    // A controller may probe a point that breaks a rule between parameters: the frame is served
    // with the last parameters that worked, and the point gets the degenerate cost.
    if (last_good_.empty()) throw;
    rule_broken = true;
    f.parameters = last_good_;
    disparity = run->Compute(pair_, last_good_);
  }
  const Clock::time_point t1 = Clock::now();
  f.matcher_ms = Ms(t0, t1);

  const bool adaptive = config_.adaptive.mode == AdaptiveConfig::Mode::kAdaptive;
  const double budget = config_.adaptive.frame_budget_ms;
  const bool measure = !metrics_.empty();
  // The first frame always adapts: it sets the estimate (and the default objective's bound).
  if (measure && budget > 0.0 && stats_.frames > 0 &&
      f.matcher_ms + stats_.expected_adaptation_ms > budget) {
    f.skipped = "time budget: matcher " + std::to_string(f.matcher_ms) + " ms + adaptation " +
                std::to_string(stats_.expected_adaptation_ms) + " ms > " + std::to_string(budget) +
                " ms";
  }

  // With its source, so that metrics which run the matcher again (lr-consistency, the learned
  // confidence's right-view run) work online as offline.
  if (!right_matcher_) right_matcher_ = matcher_->Clone();
  std::optional<Observation> observation;
  observation.emplace(pair_, std::move(disparity), horopter_,
                      MatchSource{run, f.parameters, right_matcher_.get()});
  if (!measure || !f.skipped.empty() || searches_) f.metrics.clear();
  if (measure && f.skipped.empty()) {
    // A controller that searches measures its points on the plant; the frame's own map is
    // measured only on the first frame, where the objective's bounds come from.
    const bool first = stats_.frames == 0;
    if (!searches_ || (first && (default_objective_ || objective_.HasRelativeConstraints()))) {
      Measure(*observation, &f);
    }
    if (adaptive) {
      if (default_objective_ && first) {
        // As `stereoloop tune`: the segmentation may not shrink below half the first frame's.
        const std::optional<Constraint> c = DefaultVoxelConstraint(f.metrics.at("voxel-count"));
        if (c) {
          std::vector<std::string> constraints = config_.constraints;
          constraints.insert(constraints.begin(), c->ToString());
          objective_ = Objective::Parse(kDefaultObjectiveMetric, constraints);
          if (config_.penalty_weight) objective_.set_penalty_weight(*config_.penalty_weight);
        }
      }
      // Bounds relative to the start ("predicted-err-2<=start") come from the first frame.
      if (first && objective_.HasRelativeConstraints()) {
        objective_.ResolveRelativeConstraints(f.metrics, nullptr);
      }
      if (searches_ && !held.empty()) {
        f.skipped = held;
      } else if (searches_) {
        plant_->SetFrame(pair_, f.frame);
        if (first) {
          plant_->SetObjective(objective_);
        } else if (initial_objective_.HasRelativeConstraints()) {
          // Bounds relative to the start come from the start point on this very frame, as
          // `track` sets them: no more (predicted) outliers than the fixed parameters would give
          // now, however the light has changed since the first frame.
          const Evaluation start = plant_->Evaluate(plant_->DefaultPoint());
          objective_ = initial_objective_;
          objective_.ResolveRelativeConstraints(start.metrics, nullptr);
          plant_->SetObjective(objective_);
        }
        // The decision grid on this frame's search, and now and then a structural neighbour
        // (Controller::AdaptFrame); the frame then runs with the point chosen, a stage-3
        // recompute on the cached search.
        const std::optional<Evaluation> chosen = controller_->AdaptFrame(*plant_, x_);
        if (chosen) {  // Otherwise the frame keeps the point, measured nowhere.
          x_ = chosen->x;
          current_ = plant_->ToParameters(x_);
          f.cost = chosen->cost.value;
          f.metrics = chosen->metrics;
          f.adapted = true;
          if (!chosen->cost.degenerate) {
            f.parameters = current_;
            last_good_ = current_;
            observation.emplace(pair_, search_matcher_->Compute(pair_, current_), horopter_,
                                MatchSource{search_matcher_.get(), f.parameters,
                                            right_matcher_.get()});
          }
        }
      } else {
        Objective::Cost cost;
        if (rule_broken) {
          cost.degenerate = true;
          cost.value = Objective::kDegenerateCost;
        } else {
          cost = objective_.Evaluate(f.metrics, static_cast<double>(size_.area()));
        }
        f.cost = cost.value;
        x_ = controller_->Step(cost.value);
        current_ = plant_->ToParameters(x_);
        f.adapted = true;
      }
    }
  }
  // Invalid pixels read NaN, in a map of the frame's own: the matcher's may be shared with its
  // caches (Disparity is read-only), and a caller may keep earlier frames.
  f.disparity = observation->disparity();
  cv::Mat value(size_, CV_32FC1, cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
  f.disparity.value.copyTo(value, f.disparity.valid);
  f.disparity.value = value;
  const Clock::time_point t2 = Clock::now();
  f.adaptation_ms = measure && f.skipped.empty() ? Ms(t1, t2) : 0.0;
  f.total_ms = Ms(t0, t2);

  if (searches_ && config_.adaptive.max_overhead > 0.0) AccountOverhead(f);
  ++stats_.frames;
  if (f.adapted) ++stats_.adapted;
  if (!f.skipped.empty()) ++stats_.skipped;
  if (measure && f.skipped.empty()) {
    stats_.expected_adaptation_ms = stats_.frames == 1
                                        ? f.adaptation_ms
                                        : (1.0 - kEstimateWeight) * stats_.expected_adaptation_ms +
                                              kEstimateWeight * f.adaptation_ms;
  }
  sum_total_ms_ += f.total_ms;
  stats_.mean_total_ms = sum_total_ms_ / stats_.frames;

  std::lock_guard<std::mutex> lock(snapshot_mutex_);
  snapshot_parameters_ = current_;
  if (f.skipped.empty()) snapshot_metrics_ = f.metrics;
  snapshot_stats_ = stats_;
  return f;
}

void AdaptiveMatcher::AccountOverhead(const AdaptiveFrame& f) {
  // What a frame costs without a search: the running mean of such frames, and until there is one
  // the first frame's matcher run (it always searches).
  if (!f.adapted) {
    plain_frame_ms_ = plain_frames_ == 0 ? f.total_ms
                                         : (1.0 - kEstimateWeight) * plain_frame_ms_ +
                                               kEstimateWeight * f.total_ms;
    ++plain_frames_;
  } else if (plain_frames_ == 0) {
    plain_frame_ms_ = f.matcher_ms;
  }
  // A third of the allowance is held back for what the account does not see (the frames after a
  // search run slower on the caches it left cold): with all of it granted, the bench rows
  // OnlineFrame against OpenLoopFrame came out at 1.14-1.16 for a max_overhead of 0.15, with
  // five sixths at 1.11-1.15.
  overhead_credit_ms_ += kOverheadShare * config_.adaptive.max_overhead * plain_frame_ms_;
  if (f.adapted) {
    // What the search added to the frame.
    const double overhead = std::max(0.0, f.total_ms - plain_frame_ms_);
    overhead_credit_ms_ -= overhead;
    expected_search_overhead_ms_ =
        expected_search_overhead_ms_ <= 0.0
            ? overhead
            : (1.0 - kEstimateWeight) * expected_search_overhead_ms_ + kEstimateWeight * overhead;
  }
  // No more than one search's worth saved up, so that a long wait does not buy a burst.
  overhead_credit_ms_ = std::min(overhead_credit_ms_, expected_search_overhead_ms_);
}

ParameterSet AdaptiveMatcher::Parameters() const {
  std::lock_guard<std::mutex> lock(snapshot_mutex_);
  return snapshot_parameters_;
}

std::map<std::string, MetricValue> AdaptiveMatcher::LastMetrics() const {
  std::lock_guard<std::mutex> lock(snapshot_mutex_);
  return snapshot_metrics_;
}

AdaptiveStats AdaptiveMatcher::Stats() const {
  std::lock_guard<std::mutex> lock(snapshot_mutex_);
  return snapshot_stats_;
}

}  // namespace stereoloop
