// The lattice of a set of actuators over a matcher's ParameterSpec: the one place that parses an
// actuator's text, snaps and normalises its values, counts and enumerates them, and thins their
// product evenly. MatcherPlant snaps and normalises through it, `stereoloop sweep` enumerates its
// grid with it, the compare oracle thins it, and the controllers see its lattice through
// Plant::LatticeValues.
#pragma once

#include <string>
#include <vector>

#include "stereoloop/parameter.h"

namespace stereoloop {

// A matcher parameter a controller or a sweep moves, inside [lo, hi] (a sub-box of its domain).
struct Actuator {
  std::string name;
  double lo = 0.0;
  double hi = 0.0;
  // Spacing of the values visited, in the parameter's unit, > 0; or 0 (the default) for every
  // legal value of the parameter in the box (then a real parameter is continuous). With a step
  // the axis holds Parameter::Snap(lo + k * step) for k = 0, 1, ... while lo + k * step <= hi,
  // without repeats, and values snap to the nearest of those.
  double step = 0.0;

  // The box form (ActuatorForm::kBox): "uniquenessRatio" (the parameter's whole domain) or
  // "uniquenessRatio=0:60"; see ActuatorSpace::Parse.
  static Actuator Parse(const std::string& text, const ParameterSpec& spec);
};

// The two text forms of an actuator.
enum class ActuatorForm {
  // NAME or NAME=LO:HI with LO < HI: the box a controller searches (tune, track, compare, config
  // files, the Python module).
  kBox,
  // NAME=LO:HI[:STEP] with LO <= HI: the values a sweep visits. STEP defaults to the parameter's
  // lattice step (2 for odd kinds, k for multiples of k, 1 otherwise); a real parameter needs one.
  kGrid,
};

class ActuatorSpace {
 public:
  // Grids with more points than this are refused by CheckGridSize (`stereoloop sweep`): at a few
  // ms per point they would run for days.
  static constexpr long kMaxGridPoints = 1000000;

  // Parses one actuator against `spec` in the given form. The messages start with
  // "--actuator 'TEXT': ". Box form: an unknown NAME throws NotFound (the spec's message,
  // listing the parameters), a malformed box, a value outside the domain or LO >= HI throw
  // InvalidArgument. Grid form: a malformed text throws InvalidArgument (CheckSyntax's message),
  // an unknown NAME NotFound listing the parameters, LO or HI outside the domain, LO > HI,
  // STEP <= 0, no STEP for a real parameter or more than kMaxGridPoints values on the axis
  // InvalidArgument naming the rule.
  static Actuator Parse(const std::string& text, const ParameterSpec& spec, ActuatorForm form);
  // The form alone, without a spec (the CLI checks its flags before loading anything): false,
  // with a message for `error`, when `text` is not of the form.
  static bool CheckSyntax(const std::string& text, ActuatorForm form, std::string* error);

  ActuatorSpace() = default;
  // Checks each actuator against `spec`: an unknown name throws NotFound; a name given twice,
  // LO > HI, a box outside the domain or a step < 0 throw InvalidArgument. A box may be a single
  // value (LO = HI: one point, normalised coordinate 0). The parameters are copied.
  ActuatorSpace(const ParameterSpec& spec, std::vector<Actuator> actuators);

  int dimension() const { return static_cast<int>(actuators_.size()); }
  const std::vector<Actuator>& actuators() const { return actuators_; }
  const Actuator& actuator(int i) const { return actuators_.at(static_cast<std::size_t>(i)); }
  const Parameter& parameter(int i) const { return parameters_.at(static_cast<std::size_t>(i)); }

  // ---- normalising: a value of axis i <-> its coordinate in [0, 1] ----
  // (value - lo) / (hi - lo), not clamped; 0 on a single-valued axis.
  double Normalize(int i, double value) const;
  // lo + clamp(x, 0, 1) * (hi - lo).
  double Denormalize(int i, double x) const;
  // Coordinates of `values` (one per axis, in axis order), each clamped into [0, 1].
  std::vector<double> ToNormalized(const std::vector<double>& values) const;

  // ---- snapping ----
  // The value of axis i nearest to `value` (ties towards the lower one) inside the box.
  double SnapValue(int i, double value) const;
  // Coordinate x of axis i (clamped into [0, 1]) snapped onto the axis's values, normalised.
  double SnapCoordinate(int i, double x) const;
  // SnapCoordinate per axis: the point a plant measures.
  std::vector<double> Snap(const std::vector<double>& x) const;
  // The value at a snapped coordinate of axis i (exact: rounding from the normalisation removed).
  double ValueAt(int i, double snapped) const;
  // ValueAt per axis.
  std::vector<double> Values(const std::vector<double>& snapped) const;
  // The smallest normalised move that changes axis i's snapped value: the lattice step (or the
  // smallest gap between an axis's step values) over the box width; 0 for a continuous axis,
  // 1 for a single-valued one.
  double LatticeStep(int i) const;
  // Spacing of axis i in the parameter's unit: the actuator's step, or the parameter's lattice
  // step (0 for a continuous axis).
  double GridStep(int i) const;

  // ---- counting and enumerating ----
  // True unless axis i is continuous (a real parameter without a step, over a box wider than a
  // point).
  bool Enumerable(int i) const;
  // Number of values of axis i; 0 for a continuous axis.
  long AxisSize(int i) const;
  // The values of axis i in the parameter's unit, ascending (exactly the values SnapValue
  // returns); empty for a continuous axis.
  std::vector<double> AxisValues(int i) const;
  // The same as normalised coordinates (exactly the ones SnapCoordinate returns).
  std::vector<double> AxisLattice(int i) const;
  // Points of the grid (the product of the axis sizes), saturated at the largest long instead
  // of overflowing; 0 when an axis is continuous or empty.
  long GridSize() const;
  // GridSize of a space whose every axis is enumerable, at most `max_points`: otherwise
  // InvalidArgument ("NAME is real-valued; give a STEP (NAME=LO:HI:STEP)", or "the sweep grid has
  // N points, more than MAX; use a coarser STEP or fewer actuators").
  long CheckGridSize(long max_points = kMaxGridPoints) const;
  // The values of grid point `index` (0 <= index < GridSize()): the first axis varies slowest,
  // as nested loops in the order the actuators were given.
  std::vector<double> Point(long index) const;
  // The index of the grid point with these values; -1 when they are not one.
  long IndexOf(const std::vector<double>& values) const;

  // ---- thinning ----
  // About `max_points` points spread evenly over the box, as normalised snapped points in grid
  // order (first axis slowest): m = max(2, floor(max_points^(1/n))) evenly spaced coordinates per
  // axis (fewer on an axis with fewer lattice steps), snapped, without repeats.
  std::vector<std::vector<double>> Thin(int max_points) const;

 private:
  std::vector<Actuator> actuators_;
  std::vector<Parameter> parameters_;
  // Per axis, its values when it is enumerable and has at most kMaxGridPoints of them (else
  // empty, and computed on demand); step axes snap through them.
  std::vector<std::vector<double>> values_;
  std::vector<long> sizes_;  // AxisSize per axis.
};

}  // namespace stereoloop
