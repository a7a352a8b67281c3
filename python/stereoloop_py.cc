// Python bindings of stereoloop (module `stereoloop`): plugins, scenes, matching, metrics,
// tuning and the AdaptiveMatcher, with numpy arrays for images and disparities.
//
// Images go in as numpy uint8 arrays, HxW grey or HxWx3 BGR (cv2 order; HxWx4 BGRA), wrapped
// without a copy when their rows are contiguous. Disparities come out as float32 HxW, NaN where
// there is none. stereoloop's exceptions arrive as Python exceptions with the library's message:
// stereoloop.Error (RuntimeError) and its subclasses InvalidArgument (also ValueError), NotFound
// (also LookupError), IoError (also OSError), ComputeError.
//
// Plots run the CLI's plotting scripts (plots/*.py) through the CLI's plot runner (plot.h), so
// that `stereoloop.plot("sweep", ...)` draws what `stereoloop sweep` draws.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "stereoloop/experiments/compare_run.h"
#include "stereoloop/experiments/plot.h"
#include "stereoloop/experiments/tune_run.h"
#include "stereoloop/sequence.h"
#include "stereoloop/stereoloop.h"

namespace py = pybind11;
using namespace pybind11::literals;

namespace stereoloop::python {

namespace {

// ---- numpy <-> cv::Mat ------------------------------------------------------------------------

// A header onto the array's memory when its rows are contiguous (no copy), else a copy.
cv::Mat MatFromArray(const py::array& input, const char* what) {
  if (!py::isinstance<py::array_t<std::uint8_t>>(input) || input.dtype().kind() != 'u' ||
      input.itemsize() != 1) {
    throw InvalidArgument(std::string(what) + ": expected a uint8 numpy array, got dtype " +
                          std::string(py::str(input.dtype())));
  }
  py::array a = input;
  const int channels = a.ndim() == 2 ? 1 : a.ndim() == 3 ? static_cast<int>(a.shape(2)) : 0;
  if (channels != 1 && channels != 3 && channels != 4) {
    throw InvalidArgument(std::string(what) +
                          ": expected HxW grey or HxWx3 (BGR) / HxWx4 "
                          "(BGRA) colour, got " +
                          std::to_string(a.ndim()) + " dimensions");
  }
  const bool rows_contiguous = a.strides(a.ndim() - 1) == 1 &&
                               (a.ndim() == 2 || a.strides(1) == channels) &&
                               a.strides(0) >= a.shape(1) * channels;
  if (!rows_contiguous) {
    // The contiguous copy dies with this function: the Mat takes its own copy of it.
    a = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(input);
    return cv::Mat(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), CV_8UC(channels),
                   const_cast<void*>(a.data()), static_cast<std::size_t>(a.strides(0)))
        .clone();
  }
  // A header onto the caller's array, which outlives the call.
  return cv::Mat(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), CV_8UC(channels),
                 const_cast<void*>(a.data()), static_cast<std::size_t>(a.strides(0)));
}

cv::Mat Grey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  return grey;
}

py::array_t<float> FloatArray(const cv::Mat& m) {
  CV_Assert(m.type() == CV_32FC1);
  py::array_t<float> out({m.rows, m.cols});
  for (int y = 0; y < m.rows; ++y) {
    std::memcpy(out.mutable_data(y, 0), m.ptr<float>(y), sizeof(float) * m.cols);
  }
  return out;
}

py::array_t<std::uint8_t> ByteArray(const cv::Mat& m) {
  CV_Assert(m.type() == CV_8UC1);
  py::array_t<std::uint8_t> out({m.rows, m.cols});
  for (int y = 0; y < m.rows; ++y) std::memcpy(out.mutable_data(y, 0), m.ptr(y), m.cols);
  return out;
}

// float32 with NaN where invalid.
py::array_t<float> DisparityArray(const Disparity& d) {
  cv::Mat value = d.value.clone();
  value.setTo(std::numeric_limits<float>::quiet_NaN(), d.valid == 0);
  return FloatArray(value);
}

Disparity DisparityFromArray(const py::array& input) {
  const auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(input);
  if (!a || a.ndim() != 2) throw InvalidArgument("disparity: expected a 2-D float array (HxW)");
  const cv::Mat view(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), CV_32FC1,
                     const_cast<float*>(a.data()));
  return Disparity::FromFloat(view.clone(), -std::numeric_limits<float>::max());
}

// ---- values -------------------------------------------------------------------------------------

double ParameterValue(const Parameter& p, const py::handle& value) {
  if (py::isinstance<py::str>(value)) return p.Parse(value.cast<std::string>());
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? 1.0 : 0.0;
  return value.cast<double>();
}

ParameterSet ParametersFromDict(const ParameterSpec& spec, const py::dict& params) {
  ParameterSet out;
  for (const auto& [key, value] : params) {
    const std::string name = key.cast<std::string>();
    out[name] = ParameterValue(spec.Get(name), value);
  }
  return out;
}

py::object ParameterObject(const Parameter& p, double v) {
  if (p.IsIntegral() && std::isfinite(v)) return py::int_(static_cast<long long>(std::llround(v)));
  return py::float_(v);
}

py::dict ParametersDict(const ParameterSpec& spec, const ParameterSet& values) {
  py::dict out;
  for (const auto& p : spec.parameters()) {
    const auto it = values.find(p.name);
    if (it != values.end()) out[py::str(p.name)] = ParameterObject(p, it->second);
  }
  return out;
}

// Metric values: a float, or None when undefined (the reason goes to `undefined`).
void AddMetric(const std::string& name, const MetricValue& v, py::dict* values,
               py::dict* undefined) {
  if (v.defined() && std::isfinite(v.value)) {
    (*values)[py::str(name)] = v.value;
  } else {
    (*values)[py::str(name)] = py::none();
    if (undefined) {
      (*undefined)[py::str(name)] = v.defined() ? std::string(std::isnan(v.value) ? "nan"
                                                              : v.value > 0       ? "+inf"
                                                                                  : "-inf")
                                                : v.undefined_reason;
    }
  }
}

py::object CameraObject(const std::optional<Camera>& c) {
  if (!c) return py::none();
  return py::dict("focal_px"_a = c->focal_px, "baseline_m"_a = c->baseline_m, "cx"_a = c->cx,
                  "cy"_a = c->cy, "doffs_px"_a = c->doffs_px);
}

std::optional<Horopter> HoropterFrom(const py::object& horopter, const StereoPair& pair) {
  if (!horopter.is_none()) {
    const auto band = horopter.cast<std::pair<double, double>>();
    return Horopter::FromPixels(band.first, band.second);
  }
  if (pair.default_horopter_px) {
    return Horopter::FromPixels((*pair.default_horopter_px)[0], (*pair.default_horopter_px)[1]);
  }
  return std::nullopt;
}

py::object HoropterObject(const std::optional<Horopter>& h) {
  if (!h) return py::none();
  return py::dict("dmin_px"_a = h->dmin_px, "dmax_px"_a = h->dmax_px);
}

// ---- scenes -------------------------------------------------------------------------------------

// A loaded stereo pair; images are exposed as numpy copies.
struct PyScene {
  StereoPair pair;
};

PyScene LoadPyScene(const std::string& spec) {
  LoadDefaultPluginModules();
  return PyScene{LoadScene(spec)};
}

const StereoPair& PairOf(const py::object& scene, PyScene* holder) {
  if (py::isinstance<py::str>(scene)) {
    *holder = LoadPyScene(scene.cast<std::string>());
    return holder->pair;
  }
  return scene.cast<const PyScene&>().pair;
}

// ---- the functions ------------------------------------------------------------------------------

py::dict Plugins() {
  LoadDefaultPluginModules();
  return py::dict("matchers"_a = MatcherRegistry::Instance().Names(),
                  "metrics"_a = MetricRegistry::Instance().Names(),
                  "scenes"_a = SceneRegistry::Instance().Names(),
                  "controllers"_a = ControllerRegistry::Instance().Names());
}

// A grey, validated pair from two numpy views (grey or BGR, any strides).
StereoPair PairFromArrays(const py::array& left, const py::array& right) {
  StereoPair pair;
  pair.name = "numpy";
  pair.left = Grey(MatFromArray(left, "left"));
  pair.right = Grey(MatFromArray(right, "right"));
  pair.Validate();
  return pair;
}

py::array_t<float> Match(const py::array& left, const py::array& right, const std::string& name,
                         const py::kwargs& params) {
  LoadDefaultPluginModules();
  auto matcher = MatcherRegistry::Instance().Create(name);
  const ParameterSet values = matcher->Spec().Complete(ParametersFromDict(matcher->Spec(), params));
  const StereoPair pair = PairFromArrays(left, right);
  Disparity d;
  {
    py::gil_scoped_release release;  // The arrays stay referenced by the caller's frame.
    d = matcher->Compute(pair, values);
  }
  return DisparityArray(d);
}

// The learned confidence of a matcher's map on a pair: {"disparity": HxW float32 (NaN = none),
// "confidence": HxW float32 P(|d - gt| <= 2 px) (0 where there is no disparity), "model": the
// model file's name}. The same Observation::Confidence() that `match` writes as confidence.png.
py::dict Confidence(const py::array& left, const py::array& right, const std::string& name,
                    const py::kwargs& params) {
  LoadDefaultPluginModules();
  auto matcher = MatcherRegistry::Instance().Create(name);
  const ParameterSet values = matcher->Spec().Complete(ParametersFromDict(matcher->Spec(), params));
  const StereoPair pair = PairFromArrays(left, right);
  std::optional<Observation> observation;
  ConfidenceMap confidence;
  {
    py::gil_scoped_release release;
    matcher->SetCostRightView(true);  // The cost model, as `match` uses it.
    observation.emplace(pair, matcher->Compute(pair, values), std::nullopt,
                        MatchSource{matcher.get(), values});
    confidence = observation->Confidence();
  }
  return py::dict("disparity"_a = DisparityArray(observation->disparity()),
                  "confidence"_a = FloatArray(confidence.probability),
                  "model"_a = confidence.model);
}

py::dict Evaluate(const py::array& disparity, const py::object& scene,
                  const std::optional<std::vector<std::string>>& metrics,
                  const py::object& horopter) {
  LoadDefaultPluginModules();
  PyScene holder;
  const StereoPair& pair = PairOf(scene, &holder);
  Disparity d = DisparityFromArray(disparity);
  if (d.size() != pair.size()) {
    throw InvalidArgument("disparity is " + std::to_string(d.size().width) + "x" +
                          std::to_string(d.size().height) + " but scene '" + pair.name + "' is " +
                          std::to_string(pair.size().width) + "x" +
                          std::to_string(pair.size().height));
  }
  const Observation observation(pair, std::move(d), HoropterFrom(horopter, pair));
  const std::vector<NamedMetricValue> values =
      metrics ? EvaluateMetrics(observation, *metrics) : EvaluateApplicableMetrics(observation);
  py::dict out;
  for (const auto& nv : values) AddMetric(nv.name, nv.value, &out, nullptr);
  return out;
}

std::vector<Actuator> ActuatorsFrom(const py::object& actuators, const ParameterSpec& spec) {
  std::vector<Actuator> out;
  if (actuators.is_none()) {
    out.push_back(Actuator::Parse(kDefaultActuator, spec));
  } else if (py::isinstance<py::dict>(actuators)) {
    for (const auto& [key, box] : actuators.cast<py::dict>()) {
      const std::string name = key.cast<std::string>();
      if (box.is_none()) {
        out.push_back(Actuator::Parse(name, spec));
      } else {
        const auto lohi = box.cast<std::pair<py::object, py::object>>();
        const Parameter& p = spec.Get(name);
        out.push_back(Actuator::Parse(name + "=" + p.Format(ParameterValue(p, lohi.first)) + ":" +
                                          p.Format(ParameterValue(p, lohi.second)),
                                      spec));
      }
    }
  } else {
    for (const auto& text : actuators.cast<std::vector<std::string>>()) {
      out.push_back(Actuator::Parse(text, spec));
    }
  }
  return out;
}

// Python's actuators ({name: (lo, hi) or None} or ['name=lo:hi']) as the box texts of a LoopSpec.
std::vector<std::string> BoxTexts(const py::object& actuators, const ParameterSpec& spec) {
  std::vector<std::string> out;
  for (const auto& a : ActuatorsFrom(actuators, spec)) {
    const Parameter& p = spec.Get(a.name);
    out.push_back(a.name + "=" + p.Format(a.lo) + ":" + p.Format(a.hi));
  }
  return out;
}

// A JSON value of the engine (result files, summaries) as Python objects.
py::object FromJson(const experiments::Json& json) {
  return py::module_::import("json").attr("loads")(json.dump());
}

// "12.5:40": a band for the engine's horopter option, exactly (round trip).
std::string BandText(const std::pair<double, double>& band) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g:%.17g", band.first, band.second);
  return buf;
}

// Offline tuning on one scene: the engine `stereoloop tune` runs (experiments::RunTune), with the
// same defaults; returns result.json's content plus "trace" (one entry per plant call).
py::dict Tune(const py::object& scene, const std::string& matcher_name, const py::dict& parameters,
              const py::object& actuators, const std::string& objective_text,
              const std::vector<std::string>& constraints, const std::string& controller_name,
              const std::map<std::string, std::string>& options, int budget, std::uint64_t seed,
              double time_limit, int threads, const py::object& horopter,
              const std::string& preset_name, const std::string& warm_start,
              int warm_start_points) {
  LoadDefaultPluginModules();
  PyScene holder;
  const StereoPair& pair = PairOf(scene, &holder);
  const auto matcher = MatcherRegistry::Instance().Create(matcher_name);
  const ParameterSpec& spec = matcher->Spec();
  experiments::TuneOptions tune;
  tune.pair = &pair;
  tune.matcher.matcher = matcher_name;
  tune.matcher.parameters = ParametersFromDict(spec, parameters);
  if (!horopter.is_none()) {
    tune.scene.horopter_px = BandText(horopter.cast<std::pair<double, double>>());
  }
  LoopSpec& loop = tune.loop;
  loop.preset = preset_name;
  if (!actuators.is_none()) loop.actuators = BoxTexts(actuators, spec);
  loop.objective = objective_text;
  loop.constraints = constraints;
  loop.controller = controller_name;
  for (const auto& [key, value] : options) loop.controller_options.push_back(key + "=" + value);
  loop.budget.max_evaluations = budget;
  loop.budget.time_limit_seconds = time_limit;
  loop.budget.threads = threads;
  loop.seed = seed;
  tune.progress = false;
  tune.keep_trace = true;
  tune.warm_start = warm_start;
  tune.warm_start_points = warm_start_points;
  experiments::TuneOutcome outcome;
  {
    py::gil_scoped_release release;
    outcome = experiments::RunTune(std::move(tune), nullptr);
  }
  py::dict result = FromJson(outcome.result);
  py::list trace;
  for (const Evaluation& e : outcome.trace) {
    py::dict values;
    for (const auto& [k, v] : e.actuators) values[py::str(k)] = ParameterObject(spec.Get(k), v);
    py::dict metrics;
    for (const auto& [k, v] : e.metrics) {
      metrics[py::str(k)] = v.defined() ? py::object(py::float_(v.value)) : py::object(py::none());
    }
    trace.append(py::dict("index"_a = e.index, "actuators"_a = values, "cost"_a = e.cost.value,
                          "feasible"_a = e.cost.feasible, "cached"_a = e.cached,
                          "metrics"_a = metrics));
  }
  result["trace"] = trace;
  return result;
}

// The loop's plant on one scene, point by point: what an outside optimiser (Optuna, a script)
// needs to drive the same plant `tune` drives. Built by BuildLoop with tune's defaults (the
// matcher's recommended preset when no loop part is given); every measurement is memoised.
class PyPlant {
 public:
  PyPlant(const py::object& scene, const std::string& matcher_name, const py::dict& parameters,
          const py::object& actuators, const std::string& objective_text,
          const std::vector<std::string>& constraints, const std::string& preset_name,
          int threads) {
    LoadDefaultPluginModules();
    PyScene holder;
    holder_ = std::make_unique<PyScene>(PyScene{PairOf(scene, &holder)});
    const auto matcher = MatcherRegistry::Instance().Create(matcher_name);
    const ParameterSpec& spec = matcher->Spec();
    LoopSpec loop;
    loop.matcher = matcher_name;
    loop.parameters = ParametersFromDict(spec, parameters);
    loop.preset = preset_name;
    if (!actuators.is_none()) loop.actuators = BoxTexts(actuators, spec);
    loop.objective = objective_text;
    loop.constraints = constraints;
    loop.budget.max_evaluations = std::numeric_limits<int>::max();
    loop.budget.threads = threads;
    py::gil_scoped_release release;
    loop_ = BuildLoop(std::move(loop), LoopMode::kOffline, holder_->pair);
  }

  py::list Actuators() const {
    const ActuatorSpace& space = loop_.plant->space();
    py::list out;
    for (int i = 0; i < space.dimension(); ++i) {
      const Actuator& a = space.actuator(i);
      const Parameter& p = space.parameter(i);
      out.append(py::dict("name"_a = a.name, "lo"_a = ParameterObject(p, a.lo),
                          "hi"_a = ParameterObject(p, a.hi), "step"_a = space.GridStep(i),
                          "integer"_a = p.IsIntegral()));
    }
    return out;
  }

  py::dict Start() const {
    const MatcherPlant& plant = *loop_.plant;
    return ValuesDict(plant.ActuatorValues(plant.DefaultPoint()));
  }

  py::dict Evaluate(const py::dict& values) {
    const MatcherPlant& plant = *loop_.plant;
    const ParameterSpec& spec = plant.matcher().Spec();
    const ParameterSet set = ParametersFromDict(spec, values);
    for (const auto& a : plant.actuators()) {
      if (!set.count(a.name)) throw InvalidArgument("evaluate: no value for actuator '" + a.name + "'");
    }
    for (const auto& entry : set) {
      const std::string& name = entry.first;
      const bool actuator = std::any_of(plant.actuators().begin(), plant.actuators().end(),
                                        [&](const Actuator& a) { return a.name == name; });
      if (!actuator) {
        throw InvalidArgument("evaluate: '" + name + "' is not an actuator of this plant");
      }
    }
    Evaluation e;
    {
      py::gil_scoped_release release;
      e = loop_.plant->Evaluate(loop_.plant->ToNormalized(set));
    }
    py::dict metrics;
    for (const auto& [k, v] : e.metrics) {
      metrics[py::str(k)] = v.defined() ? py::object(py::float_(v.value)) : py::object(py::none());
    }
    return py::dict("cost"_a = e.cost.value, "feasible"_a = e.cost.feasible,
                    "degenerate"_a = e.cost.degenerate, "cached"_a = e.cached,
                    "actuators"_a = ValuesDict(e.actuators), "metrics"_a = metrics,
                    "seconds"_a = e.seconds);
  }

  int Evaluations() const { return loop_.plant->evaluations(); }
  std::string ObjectiveText() const { return DescribeObjective(loop_.objective); }

 private:
  py::dict ValuesDict(const ParameterSet& values) const {
    const ParameterSpec& spec = loop_.plant->matcher().Spec();
    py::dict out;
    for (const auto& [k, v] : values) out[py::str(k)] = ParameterObject(spec.Get(k), v);
    return out;
  }

  std::unique_ptr<PyScene> holder_;  // The pair the plant measures on; outlives the loop.
  Loop loop_;
};

py::dict CompareDict(const experiments::CompareResult& result, const std::string& out) {
  const experiments::ReportStats& report = result.report;
  py::dict d("ok"_a = result.ok, "jobs"_a = result.jobs, "records"_a = report.present,
             "failed"_a = report.failed, "written"_a = report.written,
             "warnings"_a = report.warnings,
             "ran"_a = py::dict("run"_a = result.ran.run, "reused"_a = result.ran.reused,
                                "failed"_a = result.ran.failed),
             "out"_a = out);
  // The summary table, one dict per row of summary.csv (numbers as numbers, None for no value).
  py::list rows;
  for (const auto& row : report.rows) rows.append(FromJson(row.ToJson()));
  d["summary"] = rows;
  return d;
}

// An experiment file run as `stereoloop compare` runs it (experiments::RunCompare): the same
// files in `out`; returns what the run did and the summary.
py::dict Compare(const std::string& experiment, const std::string& out, int jobs,
                 const std::string& shard, bool plots, bool quiet) {
  LoadDefaultPluginModules();
  experiments::CompareOptions options;
  options.experiment = experiment;
  options.out = out;
  options.jobs = jobs;
  options.shard = shard;
  options.no_plot = !plots;
  options.quiet = quiet;
  experiments::CompareResult result;
  {
    py::gil_scoped_release release;
    result = experiments::RunCompare(options, quiet ? nullptr : &std::cout);
  }
  return CompareDict(result, out);
}

// Every preset: {name: {help, actuators, objective, constraints, controller, options, set,
// recommended_for}}.
py::dict PresetsDict() {
  py::dict out;
  for (const Preset& p : Presets()) {
    out[py::str(p.name)] =
        py::dict("help"_a = p.help, "actuators"_a = p.actuators, "objective"_a = p.objective,
                 "constraints"_a = p.constraints, "controller"_a = p.controller,
                 "options"_a = p.options, "set"_a = p.set, "recommended_for"_a = p.recommended_for);
  }
  return out;
}

// ---- AdaptiveMatcher ----------------------------------------------------------------------------

RunConfig AdaptiveConfigFrom(const py::object& config, const std::string& matcher,
                             const py::dict& parameters, const py::object& actuators,
                             const std::string& objective,
                             const std::vector<std::string>& constraints,
                             const std::string& controller,
                             const std::map<std::string, std::string>& options,
                             const py::object& horopter, const std::string& mode,
                             double frame_budget_ms, double max_overhead,
                             const std::vector<std::string>& metrics) {
  LoadDefaultPluginModules();
  if (!config.is_none()) return ReadConfig(config.cast<std::string>());
  RunConfig c;
  c.matcher = matcher;
  auto m = MatcherRegistry::Instance().Create(matcher);
  c.parameters = ParametersFromDict(m->Spec(), parameters);
  if (!actuators.is_none()) {
    for (const auto& a : ActuatorsFrom(actuators, m->Spec())) {
      c.actuators.push_back({a.name, a.lo, a.hi});
    }
  }
  c.objective = objective;
  c.constraints = constraints;
  c.controller = controller;
  c.controller_options = options;
  if (!horopter.is_none()) c.horopter_px = horopter.cast<std::pair<double, double>>();
  if (mode == "fixed") {
    c.adaptive.mode = AdaptiveConfig::Mode::kFixed;
  } else if (mode != "adaptive") {
    throw InvalidArgument("mode '" + mode + "': must be 'adaptive' or 'fixed'");
  }
  c.adaptive.frame_budget_ms = frame_budget_ms;
  c.adaptive.max_overhead = max_overhead;
  c.adaptive.metrics = metrics;
  return c;
}

py::dict FrameDict(const AdaptiveMatcher& m, const AdaptiveFrame& f) {
  py::dict metrics;
  for (const auto& [k, v] : f.metrics) AddMetric(k, v, &metrics, nullptr);
  const auto spec_matcher = MatcherRegistry::Instance().Create(m.matcher_name());
  return py::dict("frame"_a = f.frame, "disparity"_a = FloatArray(f.disparity.value),
                  "parameters"_a = ParametersDict(spec_matcher->Spec(), f.parameters),
                  "metrics"_a = metrics, "cost"_a = f.cost, "adapted"_a = f.adapted,
                  "skipped"_a = f.skipped, "note"_a = f.note, "matcher_ms"_a = f.matcher_ms,
                  "adaptation_ms"_a = f.adaptation_ms, "total_ms"_a = f.total_ms);
}

// A plotting script's options from keyword arguments: name_x=v is --name-x=v; True is --name-x
// alone, False and None leave it out; a list repeats the option per item, an item that is itself
// a list or tuple gives the option with several values (--metric NAME UNIT DIRECTION).
std::vector<std::string> PlotArguments(const py::kwargs& options) {
  std::vector<std::string> args;
  for (const auto& [key, value] : options) {
    std::string name = "--" + py::cast<std::string>(key);
    std::replace(name.begin() + 2, name.end(), '_', '-');
    if (value.is_none() || (py::isinstance<py::bool_>(value) && !value.cast<bool>())) continue;
    if (py::isinstance<py::bool_>(value)) {
      args.push_back(name);
    } else if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
      for (const auto& item : value) {
        if (py::isinstance<py::list>(item) || py::isinstance<py::tuple>(item)) {
          args.push_back(name);
          for (const auto& part : item) args.push_back(py::str(part));
        } else {
          args.push_back(name + "=" + std::string(py::str(item)));
        }
      }
    } else {
      args.push_back(name + "=" + std::string(py::str(value)));
    }
  }
  return args;
}

std::string Plot(const std::string& kind, const std::filesystem::path& input,
                 const std::filesystem::path& output, const py::kwargs& options) {
  const std::vector<std::string> kinds = experiments::PlotNames();
  if (std::find(kinds.begin(), kinds.end(), kind) == kinds.end()) {
    std::string known;
    for (const auto& k : kinds) known += (known.empty() ? "" : ", ") + k;
    throw NotFound("unknown plot '" + kind + "' (known: " + (known.empty() ? "none" : known) +
                   "; scripts in '" + experiments::PlotsFolder().string() + "')");
  }
  const std::vector<std::string> args = PlotArguments(options);
  std::string why;
  {
    py::gil_scoped_release release;
    why = experiments::RunPlot(kind, input, output, args);
  }
  if (!why.empty()) throw Error("no " + output.filename().string() + ": " + why);
  return output.string();
}

}  // namespace

}  // namespace stereoloop::python

using namespace stereoloop;          // NOLINT: the module's body names many library types.
using namespace stereoloop::python;  // NOLINT

PYBIND11_MODULE(stereoloop, m) {
  m.doc() = "Closed-loop stereo depth estimation: matchers, metrics, controllers (stereoloop).";
  m.attr("__version__") = STEREOLOOP_VERSION;

  // Translators run newest first: the base class is registered first.
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<InvalidArgument> invalid(
      m, "InvalidArgument", py::make_tuple(error, py::handle(PyExc_ValueError)));
  static py::exception<NotFound> not_found(m, "NotFound",
                                           py::make_tuple(error, py::handle(PyExc_LookupError)));
  static py::exception<IoError> io_error(m, "IoError",
                                         py::make_tuple(error, py::handle(PyExc_OSError)));
  static py::exception<ComputeError> compute_error(m, "ComputeError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InvalidArgument& e) {
      invalid(e.what());
    } catch (const NotFound& e) {
      not_found(e.what());
    } catch (const IoError& e) {
      io_error(e.what());
    } catch (const ComputeError& e) {
      compute_error(e.what());
    } catch (const Error& e) {
      error(e.what());
    } catch (const cv::Exception& e) {
      error((std::string("OpenCV: ") + e.what()).c_str());
    }
  });

  m.def("presets", &PresetsDict,
        "The loop presets (as 'stereoloop tune --preset NAME' takes them): {name: {help, "
        "actuators, objective, constraints, controller, options, set, recommended_for}}.");
  m.def("compare", &Compare, "experiment"_a, "out"_a, "jobs"_a = 0, "shard"_a = "",
        "plots"_a = true, "quiet"_a = true,
        "Runs an experiment file as 'stereoloop compare EXPERIMENT --out OUT' does (the same "
        "engine, files and resume): jobs at a time (0 = all cores), shard 'I/N', plots (PNGs), "
        "quiet (no report on stdout). Returns {ok, jobs, records, failed, written, warnings, "
        "ran: {run, reused, failed}, out, summary: [one dict per summary.csv row]}.");
  m.def("plugins", &Plugins,
        "Registered plugins: {'matchers': [...], 'metrics': [...], 'scenes': [...], "
        "'controllers': [...]}.");

  py::class_<PyScene>(m, "Scene", "A rectified stereo pair with optional camera and ground truth.")
      .def_property_readonly("name", [](const PyScene& s) { return s.pair.name; })
      .def_property_readonly(
          "left", [](const PyScene& s) { return ByteArray(s.pair.left); }, "uint8 HxW (a copy).")
      .def_property_readonly("right", [](const PyScene& s) { return ByteArray(s.pair.right); })
      .def_property_readonly(
          "ground_truth",
          [](const PyScene& s) -> py::object {
            if (!s.pair.ground_truth) return py::none();
            cv::Mat gt = s.pair.ground_truth->disparity.clone();
            gt.setTo(std::numeric_limits<float>::quiet_NaN(), s.pair.ground_truth->valid == 0);
            return FloatArray(gt);
          },
          "float32 HxW disparity [px], NaN where unknown; None without ground truth.")
      .def_property_readonly("camera", [](const PyScene& s) { return CameraObject(s.pair.camera); })
      .def_property_readonly("default_horopter_px",
                             [](const PyScene& s) -> py::object {
                               if (!s.pair.default_horopter_px) return py::none();
                               return py::make_tuple((*s.pair.default_horopter_px)[0],
                                                     (*s.pair.default_horopter_px)[1]);
                             })
      .def_property_readonly("max_disparity_hint",
                             [](const PyScene& s) { return s.pair.max_disparity_hint; })
      .def_property_readonly("notes", [](const PyScene& s) { return s.pair.notes; })
      .def_property_readonly(
          "shape",
          [](const PyScene& s) { return py::make_tuple(s.pair.left.rows, s.pair.left.cols); })
      .def(
          "frame",
          [](const PyScene& s, const std::string& schedule, int t) {
            return PyScene{ApplySchedule(s.pair, PhotometricSchedule::Parse(schedule), t)};
          },
          "schedule"_a, "t"_a,
          "Frame t of this scene under a photometric schedule, exactly as 'stereoloop track "
          "--schedule' makes it, e.g. 'frames=40,exposure=1:0.4,mismatch=1:1.3,step=20:1.5,"
          "gamma=1,noise=2,seed=3'; ground truth and camera stay.")
      .def("__repr__", [](const PyScene& s) {
        return "<stereoloop.Scene '" + s.pair.name + "' " + std::to_string(s.pair.left.cols) + "x" +
               std::to_string(s.pair.left.rows) + ">";
      });

  m.def("load_scene", &LoadPyScene, "spec"_a,
        "Loads a scene: a dataset folder or NAME[:ARGS] of a scene source, e.g. "
        "'synthetic:width=320,height=240'.");
  m.def("match", &Match, "left"_a, "right"_a, "matcher"_a = "opencv-bm",
        "Runs a matcher; keyword arguments are its parameters (numbers or choice labels). Returns "
        "float32 HxW disparity [px], NaN where there is none.");
  m.def("confidence", &Confidence, "left"_a, "right"_a, "matcher"_a = "opencv-bm",
        "Runs a matcher and its learned confidence; keyword arguments are its parameters. "
        "Returns {'disparity': float32 HxW (NaN = none), 'confidence': float32 HxW "
        "P(|d - gt| <= 2 px), 0 where there is no disparity, 'model': the model file}.");
  m.def("evaluate", &Evaluate, "disparity"_a, "scene"_a, "metrics"_a = py::none(),
        "horopter"_a = py::none(),
        "Metrics of a disparity (float32, NaN = none) on a scene (Scene or spec): "
        "{name: value or None}. metrics=None: every applicable one. horopter=(dmin, dmax) px; "
        "default: the scene's.");
  m.def("tune", &Tune, "scene"_a, "matcher"_a = "opencv-bm", "parameters"_a = py::dict(),
        "actuators"_a = py::none(), "objective"_a = "",
        "constraints"_a = std::vector<std::string>{}, "controller"_a = "",
        "options"_a = std::map<std::string, std::string>{}, "budget"_a = 200, "seed"_a = 1,
        "time_limit"_a = 0.0, "threads"_a = 0, "horopter"_a = py::none(), "preset"_a = "",
        "warm_start"_a = "", "warm_start_points"_a = 0,
        "Tunes matcher parameters in closed loop on one scene, as 'stereoloop tune' does, with "
        "the same defaults: with no preset, actuators, objective or controller the matcher's "
        "recommended preset (bm-expected-error for opencv-bm and fast-bm), else the built-in "
        "loop (es on uniquenessRatio, p8-entropy). actuators: {name: (lo, hi) or None} or "
        "['name=lo:hi']. warm_start: a trace.csv, result.json, best_config.yaml or .json list of "
        "points of an earlier run to start from (as --warm-start). Returns the content of "
        "result.json as a dict, plus 'trace' (one entry per plant call, with its metrics).");

  m.def(
      "plots_dir", [] { return experiments::PlotsFolder().string(); },
      "The folder of the plotting scripts (NAME.py, one per plot kind) that the stereoloop "
      "command line runs: $STEREOLOOP_PLOTS, else plots/ of the source tree (from a build "
      "tree), else PREFIX/share/stereoloop/plots.");
  m.def("plot", &Plot, "kind"_a, "input"_a, "output"_a,
        "Draws a plot as the command line does, with the script plots_dir()/KIND.py: 'sweep', "
        "'convergence', 'track', 'compare_per_scene', 'compare_convergence', "
        "'compare_io_curves', 'compare_pareto'. input: the data file (sweep.csv, trace.csv, "
        "track.csv, plot_data.json); output: the PNG (written atomically). Keyword arguments "
        "are the script's options (`python3 KIND.py --help`): title='T' is --title=T, "
        "degenerate_cost=1e3 is --degenerate-cost=1000.0, actuator=['a', 'b'] repeats "
        "--actuator, metric=[('p8-entropy', 'bits', 'minimize')] gives --metric with three "
        "values, True a bare flag. Returns output; raises stereoloop.Error saying why when "
        "there is no plot (no Python or matplotlib for the interpreter, $STEREOLOOP_PYTHON "
        "else /usr/bin/python3; a failing script) and NotFound for an unknown kind.");

  py::class_<PyPlant>(m, "Plant",
                      "The plant tune drives, point by point, for outside optimisers: the same "
                      "loop (preset, actuators, objective, constraints) as tune() with the same "
                      "defaults. evaluate({actuator: value}) measures one point (memoised).")
      .def(py::init<const py::object&, const std::string&, const py::dict&, const py::object&,
                    const std::string&, const std::vector<std::string>&, const std::string&,
                    int>(),
           "scene"_a, "matcher"_a = "opencv-bm", "parameters"_a = py::dict(),
           "actuators"_a = py::none(), "objective"_a = "",
           "constraints"_a = std::vector<std::string>{}, "preset"_a = "", "threads"_a = 1)
      .def_property_readonly("actuators", &PyPlant::Actuators,
                             "[{name, lo, hi, step (0 = continuous), integer}] in order")
      .def_property_readonly("start", &PyPlant::Start, "The start point's actuator values")
      .def_property_readonly("evaluations", &PyPlant::Evaluations,
                             "Points measured so far (memo hits excluded)")
      .def_property_readonly("objective", &PyPlant::ObjectiveText,
                             "The objective with its constraints, as tune reports it")
      .def("evaluate", &PyPlant::Evaluate, "values"_a,
           "Measures the point {actuator: value} (snapped to the lattice, clamped into the "
           "box): {cost, feasible, degenerate, cached, actuators (as snapped), metrics, "
           "seconds}");

  py::class_<AdaptiveMatcher>(m, "AdaptiveMatcher",
                              "The tuned or self-tuning matcher, one compute() per frame. Not "
                              "re-entrant: one instance per thread.")
      .def(py::init([](const py::object& config, const std::string& matcher,
                       const py::dict& parameters, const py::object& actuators,
                       const std::string& objective, const std::vector<std::string>& constraints,
                       const std::string& controller,
                       const std::map<std::string, std::string>& options,
                       const py::object& horopter, const std::string& mode, double frame_budget_ms,
                       double max_overhead, const std::vector<std::string>& metrics) {
             return std::make_unique<AdaptiveMatcher>(AdaptiveConfigFrom(
                 config, matcher, parameters, actuators, objective, constraints, controller,
                 options, horopter, mode, frame_budget_ms, max_overhead, metrics));
           }),
           "config"_a = py::none(), "matcher"_a = "opencv-bm", "parameters"_a = py::dict(),
           "actuators"_a = py::none(), "objective"_a = "",
           "constraints"_a = std::vector<std::string>{}, "controller"_a = "",
           "options"_a = std::map<std::string, std::string>{}, "horopter"_a = py::none(),
           "mode"_a = "adaptive", "frame_budget_ms"_a = 0.0,
           "max_overhead"_a = AdaptiveConfig().max_overhead,
           "metrics"_a = std::vector<std::string>{},
           "From a config file (config='best_config.yaml') or from keyword arguments.")
      .def(
          "compute",
          [](AdaptiveMatcher& self, const py::array& left, const py::array& right) {
            const cv::Mat l = MatFromArray(left, "left");
            const cv::Mat r = MatFromArray(right, "right");
            const AdaptiveFrame* f = nullptr;
            {
              py::gil_scoped_release release;
              f = &self.Compute(l, r);
            }
            return FrameDict(self, *f);
          },
          "left"_a, "right"_a,
          "One frame: {'disparity': float32 (NaN = none), 'parameters', 'metrics', 'cost', "
          "'adapted', 'skipped', 'frame', 'matcher_ms', 'adaptation_ms', 'total_ms'}.")
      .def("reset", &AdaptiveMatcher::Reset)
      .def_property_readonly("parameters",
                             [](const AdaptiveMatcher& self) {
                               auto matcher =
                                   MatcherRegistry::Instance().Create(self.matcher_name());
                               return ParametersDict(matcher->Spec(), self.Parameters());
                             })
      .def_property_readonly("mode",
                             [](const AdaptiveMatcher& self) { return ToString(self.mode()); })
      .def_property_readonly(
          "objective", [](const AdaptiveMatcher& self) { return self.objective().ToString(); })
      .def("stats", [](const AdaptiveMatcher& self) {
        const AdaptiveStats s = self.Stats();
        return py::dict("frames"_a = s.frames, "adapted"_a = s.adapted, "skipped"_a = s.skipped,
                        "mean_total_ms"_a = s.mean_total_ms,
                        "expected_adaptation_ms"_a = s.expected_adaptation_ms);
      });
}
