// The `es` controller: discrete-time perturbation-based extremum seeking (Ariyur and Krstić 2003)
// over a Plant, offline (Minimize on a fixed pair) and online (Start / Step, one evaluation per
// frame). Both modes run the same state machine (es_core.h): Minimize is a loop of Step over
// Plant::Evaluate. One iteration is one sample: one plant call (memo hits included) or one frame.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "controllers/es_core.h"
#include "stereoloop/controller.h"

namespace stereoloop::controllers {

class ExtremumSeeking : public ControllerWithOptions<EsOptions> {
 public:
  // The options of `preset=paper`: the paper's SISO loop (uniquenessRatio 0..100, p8 entropy of
  // the horopter segmentation), tuned on the I/O curve of the synthetic scene
  // (docs/controllers.md).
  static Options PaperPreset();

  std::vector<OptionInfo> OptionList() const override;
  // Keys are the Options fields plus `preset` (paper | default), which is applied first so that
  // the other keys given with it override it.
  void SetOptions(const std::map<std::string, std::string>& options) override;
  // Options::IsValid plus what depends on the plant: one frequency per actuator, the high-pass
  // below every dither frequency, and an explicit dither of at least one lattice step.
  bool IsValid(const Plant& plant, std::string* error) const override;
  Summary Minimize(Plant& plant, const MinimizeOptions& options) override;

  bool SupportsOnline() const override { return true; }
  // Online start with the phases of seed 1 (MinimizeOptions' default); throws InvalidArgument for
  // invalid options or a bad x0 (empty = plant.DefaultPoint()).
  std::vector<double> Start(const Plant& plant, const std::vector<double>& x0) override;
  std::vector<double> Start(const Plant& plant, const std::vector<double>& x0, std::uint64_t seed);
  // Throws InvalidArgument before Start or for a non-finite cost.
  std::vector<double> Step(double cost) override;

  // The running state machine (estimate, amplitudes, settling) for inspection.
  const EsCore& core() const { return core_; }

 private:
  EsCore core_;
};

}  // namespace stereoloop::controllers
