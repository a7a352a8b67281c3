// The nlopt:<ALGORITHM> controllers: NLopt's derivative-free algorithms over a Plant.
//
// One controller is registered per algorithm under "nlopt:" + NLopt's own name ("nlopt:LN_SBPLX",
// "nlopt:GN_DIRECT_L", ...). NLopt searches the normalised box [0, 1]^n; the objective it sees is
// the Plant's cost at the snapped point, so integer actuators become plateaus that the Plant's memo
// serves for free. Budgets belong to the Plant: NLopt's own call limit (max_calls) only guards
// against endless memo hits on a plateau.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "stereoloop/controller.h"

namespace stereoloop::controllers {

struct NloptOptions {
  // Initial step of local algorithms, in normalised units, (0, 1]. Raised per axis to one
  // lattice step, since a smaller step cannot change the snapped point.
  double initial_step = 0.1;
  // Stop when a step changes every coordinate by less than xtol_rel * |x| (NLopt's xtol_rel),
  // >= 0; 0 = off.
  double xtol_rel = 1e-4;
  // Absolute x tolerance on lattice axes, as a fraction of one lattice step, >= 0; 0 = off.
  // Moves shorter than half a step rarely change the snapped point, so 0.5 ends a local search
  // once it has resolved the lattice.
  double xtol_lattice = 0.5;
  // Stop when one step changes the cost by less than ftol_rel * |cost| (>= 0; 0 = off).
  double ftol_rel = 0.0;
  // Stop when one step changes the cost by less than ftol_abs (cost units, >= 0; 0 = off).
  double ftol_abs = 0.0;
  // Stop as soon as a cost <= stopval is found (cost units); unset = off.
  std::optional<double> stopval;
  // Objective calls NLopt may make, memo hits included (>= 0; 0 = 20 x the plant's
  // max_evaluations). The plant's budget counts measurements only.
  int max_calls = 0;
  // Population of CRS2, ISRES, ESCH and MLSL (>= 0; 0 = NLopt's default).
  int population = 0;
  // Local optimiser of MLSL and AUGLAG variants: an NLopt LN_* name.
  std::string local = "LN_SBPLX";

  bool IsValid(std::string* error) const;
};

class NloptController : public ControllerWithOptions<NloptOptions> {
 public:
  // `algorithm` is one of NloptAlgorithmNames(), e.g. "LN_SBPLX"; NotFound otherwise.
  explicit NloptController(const std::string& algorithm);

  std::string name() const;  // "nlopt:" + the algorithm's NLopt name.

  std::vector<OptionInfo> OptionList() const override;
  void SetOptions(const std::map<std::string, std::string>& options) override;
  bool IsValid(const Plant& plant, std::string* error) const override;
  Summary Minimize(Plant& plant, const MinimizeOptions& options) override;

 private:
  int entry_;  // Index into the algorithm table (nlopt_controller.cc).
};

// The NLopt names registered as "nlopt:<NAME>" in this build (GN_AGS only when the installed
// NLopt was built with it), in table order.
std::vector<std::string> NloptAlgorithmNames();

}  // namespace stereoloop::controllers
