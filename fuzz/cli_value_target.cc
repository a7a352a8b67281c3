// Target "cli-value": the parsers of command-line values. The first line names the flag, the
// rest is its value:
//   set-bm / set-sgbm   --set NAME=VALUE against opencv-bm's / opencv-sgbm's spec (and its domain)
//   sweep-actuator      sweep's --actuator NAME=LO:HI[:STEP] (opencv-bm)
//   tune-actuator       tune's --actuator NAME[=LO:HI] (opencv-bm)
//   objective           --objective EXPRESSION, then one --constraint per further line
//   constraint          --constraint METRIC>=BOUND
//   horopter-px / horopter-m   --horopter-px A:B / --horopter-m A:B (a 0.1 m, 500 px camera)
//   roi / shard         --roi X,Y,W,H / --shard I/N
//   controller-option   --controller-option KEY=VALUE lines, given to each controller
// Oracles: an accepted value is inside its domain (assignments, actuator boxes, ROI, shard).
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "stereoloop/experiments/experiment_matrix.h"
#include "fuzz_input.h"
#include "fuzz_target.h"
#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/experiments/scene_options.h"
#include "stereoloop/actuator_space.h"
#include "stereoloop/camera.h"
#include "stereoloop/controller.h"
#include "stereoloop/horopter.h"
#include "stereoloop/matcher.h"
#include "stereoloop/objective.h"
#include "stereoloop/registry.h"

namespace stereoloop::fuzz {

namespace {

const ParameterSpec& SpecOf(const std::string& matcher) {
  static const auto bm = MatcherRegistry::Instance().Create("opencv-bm");
  static const auto sgbm = MatcherRegistry::Instance().Create("opencv-sgbm");
  return matcher == "opencv-bm" ? bm->Spec() : sgbm->Spec();
}

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::logic_error(what);
}

std::vector<std::string> Lines(std::string_view text) {
  std::vector<std::string> lines;
  std::istringstream in{std::string(text)};
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace

void FuzzCliValue(std::string_view input) {
  const auto [flag, rest] = SplitFirstLine(input);
  const std::string value(rest);
  if (flag == "set-bm" || flag == "set-sgbm") {
    const ParameterSpec& spec = SpecOf(flag == "set-bm" ? "opencv-bm" : "opencv-sgbm");
    // As the commands do: parse, then check the domain.
    const auto [name, v] = ParseAssignment(spec, value);
    experiments::CheckDomains(spec, {{name, v}});
    Require(spec.Get(name).Accepts(v), "--set accepted an out-of-domain value for " + name);
  } else if (flag == "sweep-actuator") {
    const Actuator a = ActuatorSpace::Parse(value, SpecOf("opencv-bm"), ActuatorForm::kGrid);
    const ActuatorSpace grid(SpecOf("opencv-bm"), {a});
    Require(grid.AxisSize(0) > 0 && a.lo <= a.hi, "sweep --actuator: empty range");
    Require(grid.CheckGridSize() == grid.AxisSize(0), "grid size");
  } else if (flag == "tune-actuator") {
    const Actuator a = Actuator::Parse(value, SpecOf("opencv-bm"));
    Require(std::isfinite(a.lo) && std::isfinite(a.hi) && a.lo <= a.hi,
            "tune --actuator accepted a box that is empty or not finite");
  } else if (flag == "objective") {
    const std::vector<std::string> lines = Lines(value);
    if (lines.empty()) return;
    const Objective o =
        Objective::Parse(lines.front(), std::vector<std::string>(lines.begin() + 1, lines.end()));
    Require(!o.terms().empty(), "--objective accepted an expression without terms");
  } else if (flag == "constraint") {
    const Constraint c = Constraint::Parse(value);
    Require(std::isfinite(c.bound), "--constraint accepted a bound that is not finite");
    Constraint::Parse(c.ToString());
  } else if (flag == "horopter-px" || flag == "horopter-m") {
    Camera camera;
    camera.focal_px = 500.0;
    camera.baseline_m = 0.1;
    const Horopter h = flag == "horopter-px" ? Horopter::ParsePixels(value)
                                             : Horopter::ParseMetres(value, &camera);
    Require(std::isfinite(h.dmin_px) && std::isfinite(h.dmax_px) && h.dmin_px < h.dmax_px,
            "a horopter was accepted with an empty or non-finite band");
  } else if (flag == "roi") {
    const cv::Rect roi = experiments::ParseRoi(value);
    Require(roi.x >= 0 && roi.y >= 0 && roi.width > 0 && roi.height > 0,
            "--roi accepted a negative or empty rectangle");
  } else if (flag == "shard") {
    const experiments::Shard shard = experiments::ParseShard(value);
    Require(shard.count >= 1 && shard.index >= 0 && shard.index < shard.count,
            "--shard accepted I/N outside 0 <= I < N");
  } else if (flag == "controller-option") {
    const auto options = ParseOptionList(Lines(value));
    for (const auto& name : ControllerRegistry::Instance().Names()) {
      try {
        ControllerRegistry::Instance().Create(name)->SetOptions(options);
      } catch (const Error&) {
        // Rejected options are the expected outcome for most controllers.
      }
    }
  }
}

std::vector<Seed> CliValueSeeds() {
  return {
      {"set-bm", "set-bm\nuniquenessRatio=15"},
      {"set-bm-choice", "set-bm\npreFilterType=NORMALIZED_RESPONSE"},
      {"set-sgbm", "set-sgbm\nmode=HH"},
      {"set-bm-out-of-domain", "set-bm\nblockSize=4", false},
      {"sweep-actuator", "sweep-actuator\nuniquenessRatio=0:30:5"},
      {"sweep-actuator-default-step", "sweep-actuator\nblockSize=5:21"},
      {"tune-actuator-domain", "tune-actuator\nuniquenessRatio"},
      {"tune-actuator-box", "tune-actuator\ntextureThreshold=0:20"},
      {"objective", "objective\n0.7*p8-entropy+0.3*photometric-error\nvoxel-count>=20000"},
      {"objective-recommended", "objective\ndensity+2*lr-consistency+2*outlier-fraction"},
      {"objective-negative-weight", "objective\n-1*density", false},
      {"constraint", "constraint\ngt-err-2<=5"},
      {"horopter-px", "horopter-px\n20:60.5"},
      {"horopter-m", "horopter-m\n0.7:1.5"},
      {"roi", "roi\n10,20,300,200"},
      {"shard", "shard\n3/8"},
      {"shard-out-of-range", "shard\n8/8", false},
      {"controller-option", "controller-option\nmax_iterations=20\npreset=paper"},
  };
}

}  // namespace stereoloop::fuzz
