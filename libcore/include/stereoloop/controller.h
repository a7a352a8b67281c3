// The controller plugin interface: offline minimisation over a Plant, and (where it makes sense)
// online adaptation one evaluation per frame.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "stereoloop/plant.h"
#include "stereoloop/summary.h"

namespace stereoloop {

// What a callback tells the controller after an iteration.
enum class CallbackReturn { kContinue, kStopSuccess, kAbort };

struct MinimizeOptions {
  // Start point in [0, 1]^n; empty = the plant's DefaultPoint() (the matcher's defaults).
  std::vector<double> x0;
  std::uint64_t seed = 1;  // For every random choice a controller makes.
  // Called after every iteration; may stop the run (USER_SUCCESS) or abort it (USER_FAILURE).
  std::function<CallbackReturn(const IterationRecord&)> callback;
};

// A controller option for `stereoloop plugins`: name, default (as text) and meaning.
struct OptionInfo {
  std::string name;
  std::string default_value;
  std::string help;  // Meaning, unit, range.
};

class Controller {
 public:
  virtual ~Controller() = default;

  // The options this controller takes (--option KEY=VALUE). Controllers implement this and
  // SetOptions from one declaration per option (OptionBinder, controller_options.h).
  virtual std::vector<OptionInfo> OptionList() const = 0;
  // Sets options from KEY=VALUE text; throws InvalidArgument for an unknown key (listing the
  // known ones), a malformed value or one out of range, and then changes nothing.
  virtual void SetOptions(const std::map<std::string, std::string>& options) = 0;
  // Checks the options against the plant (e.g. a dither smaller than one lattice step), with a
  // message naming the violated constraint.
  virtual bool IsValid(const Plant& plant, std::string* error) const;

  // Offline: minimise the plant's cost within its budget. Never throws for a bad configuration
  // (returns a FAILURE summary with the reason); runtime errors from the plant propagate.
  virtual Summary Minimize(Plant& plant, const MinimizeOptions& options) = 0;

  // Online mode, one plant evaluation per frame. Controllers that support it override all three.
  virtual bool SupportsOnline() const { return false; }
  // Starts (or restarts) adaptation at x0 (normalised); returns the first point to evaluate.
  virtual std::vector<double> Start(const Plant& plant, const std::vector<double>& x0);
  // Takes the cost measured at the last returned point, returns the next point.
  virtual std::vector<double> Step(double cost);

  // Online mode with a search on every frame, the other kind: instead of one evaluation per frame
  // (Start / Step), the controller measures as many points as it needs on each frame's plant,
  // whose cached stages make decision-only points cheap (Plant::IsDecisionAxis), and picks the
  // point the frame runs with. Controllers that can return true and implement the three below;
  // `track` and AdaptiveMatcher then call StartFrames once, and AdaptFrame on every frame.
  virtual bool SearchesEachFrame() const { return false; }
  // Starts (or restarts) the adaptation: no frame seen yet.
  virtual void StartFrames(const Plant& plant);
  // `plant` is set to the frame (Plant::BeginFrame: no memo) with a budget of at least
  // FrameEvaluations(plant) measurements; `x` is the snapped point the frame before ran with (the
  // start on the first). Returns the evaluation, on this frame, of the point it runs with; or
  // nothing when this frame keeps `x` without measuring anything (a search every few frames).
  virtual std::optional<Evaluation> AdaptFrame(Plant& plant, const std::vector<double>& x);
  // Whether the next AdaptFrame measures (searches) rather than keeping its point: a caller that
  // needs nothing measured otherwise runs such frames at the matcher's own cost (AdaptiveMatcher
  // then skips the cost features' right view).
  virtual bool SearchesNextFrame() const { return true; }
  // The most measurements AdaptFrame takes on one frame of `plant`.
  virtual int FrameEvaluations(const Plant& plant) const;
};

// A controller whose configuration is one Options struct (with IsValid(std::string*)): the
// stored options and their accessors, so that each controller writes only what is its own.
template <typename OptionsT>
class ControllerWithOptions : public Controller {
 public:
  using Options = OptionsT;

  const Options& options() const { return options_; }
  void set_options(const Options& options) { options_ = options; }

 protected:
  Options options_;
};

// The start a Minimize uses: options.x0, or the plant's DefaultPoint() when it is empty. False,
// with why ("x0 has 3 coordinates; the plant has 2 actuators", "x0 is not finite"), for a start
// the plant cannot take; controllers then return a FAILURE summary with that message.
bool ResolveStart(const Plant& plant, const MinimizeOptions& options, std::vector<double>* x0,
                  std::string* why);

// controller.Minimize(plant, options) with Summary::measuring_seconds (the plant's measuring time
// during the call) and Summary::controller_seconds (the rest of its wall time) filled in. Every
// face runs its controllers through it.
Summary RunController(Controller& controller, Plant& plant, const MinimizeOptions& options);

// Parses ["k=v", ...] into a map; malformed entries and repeated keys throw InvalidArgument.
std::map<std::string, std::string> ParseOptionList(const std::vector<std::string>& items);

// Parse one option value or throw InvalidArgument naming the option ("es option gain = 'x': not a
// number"), for options parsed by hand; OptionBinder parses declared options the same way.
double ParseOptionDouble(const std::string& controller, const std::string& key,
                         const std::string& value);
int ParseOptionInt(const std::string& controller, const std::string& key, const std::string& value);
bool ParseOptionBool(const std::string& controller, const std::string& key,
                     const std::string& value);

}  // namespace stereoloop
