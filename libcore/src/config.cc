#include "stereoloop/config.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <set>

#include <yaml-cpp/yaml.h>

#include "stereoloop/controller.h"
#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/matcher.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/metric.h"
#include "stereoloop/objective.h"
#include "stereoloop/plugin_module.h"
#include "stereoloop/registry.h"

namespace fs = std::filesystem;

namespace stereoloop {

namespace {

// The keys of each section, in the order FormatConfig writes them.
const std::vector<std::string> kTopKeys = {
    "version",    "matcher",  "parameters", "actuators",          "objective",
    "constraints", "penalty_weight", "controller", "controller_options", "budget",
    "seed",       "horopter", "camera",     "scene",              "adaptive"};
const std::vector<std::string> kBudgetKeys = {"max_evaluations", "time_limit_seconds", "threads"};
const std::vector<std::string> kCameraKeys = {"focal_px", "baseline_m", "cx", "cy", "doffs_px"};
const std::vector<std::string> kAdaptiveKeys = {"mode", "frame_budget_ms", "max_overhead",
                                                "metrics"};
const std::vector<std::string> kActuatorKeys = {"name", "lo", "hi"};

std::string JoinKeys(const std::vector<std::string>& keys) {
  std::string out;
  for (const auto& k : keys) out += (out.empty() ? "" : ", ") + k;
  return out;
}

// Errors name the origin and the dotted key.
[[noreturn]] void Fail(const std::string& origin, const std::string& key, const std::string& why) {
  throw IoError(origin + ": key '" + key + "': " + why);
}

void CheckKeys(const YAML::Node& map, const std::string& origin, const std::string& prefix,
               const std::vector<std::string>& known) {
  for (const auto& item : map) {
    const std::string key = item.first.Scalar();
    bool ok = false;
    for (const auto& k : known) ok = ok || k == key;
    if (!ok) {
      Fail(origin, prefix + key, "unknown key (known" + (prefix.empty() ? "" : " in " +
                                     prefix.substr(0, prefix.size() - 1)) +
                                     ": " + JoinKeys(known) + ")");
    }
  }
}

std::string Scalar(const YAML::Node& node, const std::string& origin, const std::string& key) {
  if (!node.IsScalar()) Fail(origin, key, "must be a single value");
  return node.Scalar();
}

double Number(const YAML::Node& node, const std::string& origin, const std::string& key) {
  const std::string text = Scalar(node, origin, key);
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
    Fail(origin, key, "'" + text + "' is not a finite number");
  }
  return v;
}

long long Integer(const YAML::Node& node, const std::string& origin, const std::string& key) {
  const double v = Number(node, origin, key);
  if (v != std::floor(v) || std::fabs(v) > 9e15) {
    Fail(origin, key, "'" + node.Scalar() + "' is not an integer");
  }
  return static_cast<long long>(v);
}

const YAML::Node Map(const YAML::Node& node, const std::string& origin, const std::string& key) {
  if (!node.IsMap()) Fail(origin, key, "must be a map KEY: VALUE");
  return node;
}

std::vector<std::string> StringList(const YAML::Node& node, const std::string& origin,
                                    const std::string& key) {
  std::vector<std::string> out;
  if (node.IsScalar()) {
    out.push_back(node.Scalar());
    return out;
  }
  if (!node.IsSequence()) Fail(origin, key, "must be a list of texts");
  for (std::size_t i = 0; i < node.size(); ++i) {
    out.push_back(Scalar(node[i], origin, key + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::pair<double, double> Band(const YAML::Node& map, const char* lo_key, const char* hi_key,
                               const std::string& origin) {
  if (!map[lo_key] || !map[hi_key]) {
    Fail(origin, "horopter", std::string("needs both ") + lo_key + " and " + hi_key);
  }
  return {Number(map[lo_key], origin, std::string("horopter.") + lo_key),
          Number(map[hi_key], origin, std::string("horopter.") + hi_key)};
}

std::unique_ptr<Matcher> CreateMatcher(const std::string& name) {
  if (!MatcherRegistry::Instance().Has(name)) LoadDefaultPluginModules();
  return MatcherRegistry::Instance().Create(name);
}

// "%.17g" without trailing noise for values that are short decimals.
std::string FormatDouble(double v) {
  char buf[40];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

bool SameCamera(const std::optional<Camera>& a, const std::optional<Camera>& b) {
  if (a.has_value() != b.has_value()) return false;
  if (!a) return true;
  return a->focal_px == b->focal_px && a->baseline_m == b->baseline_m && a->cx == b->cx &&
         a->cy == b->cy && a->doffs_px == b->doffs_px;
}

}  // namespace

std::string ActuatorConfig::ToText(const ParameterSpec& spec) const {
  if (!lo && !hi) return name;
  const Parameter& p = spec.Get(name);
  return name + "=" + p.Format(lo.value_or(p.lo)) + ":" + p.Format(hi.value_or(p.hi));
}

const char* ToString(AdaptiveConfig::Mode mode) {
  return mode == AdaptiveConfig::Mode::kFixed ? "fixed" : "adaptive";
}

bool AdaptiveConfig::IsValid(std::string* error) const {
  if (!(frame_budget_ms >= 0.0) || !std::isfinite(frame_budget_ms)) {
    if (error) {
      *error = "key 'adaptive.frame_budget_ms': " + FormatDouble(frame_budget_ms) +
               ": must be >= 0 ms (0 = no budget)";
    }
    return false;
  }
  if (!(max_overhead >= 0.0) || !std::isfinite(max_overhead)) {
    if (error) {
      *error = "key 'adaptive.max_overhead': " + FormatDouble(max_overhead) +
               ": must be a fraction >= 0 of the matcher's time (0 = no bound)";
    }
    return false;
  }
  return true;
}

bool RunConfig::IsValid(std::string* error) const {
  std::string why;
  if (matcher.empty()) {
    why = "key 'matcher': missing; name a registered matcher, e.g. matcher: opencv-bm";
  } else if (max_evaluations && *max_evaluations < 1) {
    why = "key 'budget.max_evaluations': " + std::to_string(*max_evaluations) + ": must be >= 1";
  } else if (time_limit_seconds && !(*time_limit_seconds >= 0.0)) {
    why = "key 'budget.time_limit_seconds': " + FormatDouble(*time_limit_seconds) +
          ": must be >= 0 s (0 = none)";
  } else if (threads && *threads < 0) {
    why = "key 'budget.threads': " + std::to_string(*threads) + ": must be >= 0 (0 = all cores)";
  } else if (penalty_weight && !(*penalty_weight > 0.0)) {
    why = "key 'penalty_weight': " + FormatDouble(*penalty_weight) + ": must be > 0";
  } else if (horopter_px && horopter_m) {
    why = "key 'horopter': give dmin_px/dmax_px or zmin_m/zmax_m, not both";
  } else if (horopter_px && !(horopter_px->first < horopter_px->second)) {
    why = "key 'horopter': dmin_px " + FormatDouble(horopter_px->first) + " must be < dmax_px " +
          FormatDouble(horopter_px->second);
  } else if (horopter_m &&
             !(horopter_m->first > 0.0 && horopter_m->first < horopter_m->second)) {
    why = "key 'horopter': need 0 < zmin_m < zmax_m, got " + FormatDouble(horopter_m->first) +
          " and " + FormatDouble(horopter_m->second);
  } else if (camera) {
    std::string camera_why;
    if (!camera->IsValid(&camera_why)) why = "key 'camera': " + camera_why;
  }
  if (why.empty()) {
    std::set<std::string> seen;
    for (const auto& a : actuators) {
      if (a.name.empty()) {
        why = "key 'actuators': an actuator has no name";
      } else if (!seen.insert(a.name).second) {
        why = "key 'actuators': '" + a.name + "' is named twice";
      } else if (a.lo && a.hi && !(*a.lo < *a.hi)) {
        why = "key 'actuators." + a.name + "': the box " + FormatDouble(*a.lo) + ":" +
              FormatDouble(*a.hi) + " is empty; give lo < hi";
      }
      if (!why.empty()) break;
    }
  }
  if (why.empty()) adaptive.IsValid(&why);
  if (why.empty()) return true;
  if (error) *error = why;
  return false;
}

RunConfig ParseConfig(const std::string& yaml, const std::string& origin,
                      const std::string& matcher_hint, bool check) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw IoError(origin + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) {
    throw IoError(origin + ": must be a YAML map of the keys " + JoinKeys(kTopKeys));
  }
  CheckKeys(root, origin, "", kTopKeys);
  RunConfig c;
  if (root["version"]) {
    const long long version = Integer(root["version"], origin, "version");
    if (version != RunConfig::kVersion) {
      Fail(origin, "version", std::to_string(version) + ": this stereoloop reads version " +
                                  std::to_string(RunConfig::kVersion));
    }
  }
  if (root["matcher"]) c.matcher = Scalar(root["matcher"], origin, "matcher");
  if (root["parameters"]) {
    const YAML::Node params = Map(root["parameters"], origin, "parameters");
    const std::string owner = c.matcher.empty() ? matcher_hint : c.matcher;
    if (owner.empty()) {
      Fail(origin, "parameters", "no matcher to read them for; add 'matcher: NAME'");
    }
    std::unique_ptr<Matcher> m;
    try {
      m = CreateMatcher(owner);
    } catch (const NotFound& e) {
      Fail(origin, "matcher", e.what());
    }
    const ParameterSpec& spec = m->Spec();
    for (const auto& item : params) {
      const std::string key = item.first.Scalar();
      const std::string dotted = "parameters." + key;
      try {
        const Parameter& p = spec.Get(key);
        c.parameters[key] = p.Parse(Scalar(item.second, origin, dotted));
      } catch (const NotFound& e) {
        throw NotFound(origin + ": key '" + dotted + "': " + e.what());
      } catch (const InvalidArgument& e) {
        throw InvalidArgument(origin + ": key '" + dotted + "': " + e.what());
      }
    }
  }
  if (root["actuators"]) {
    const YAML::Node list = root["actuators"];
    if (!list.IsSequence()) {
      Fail(origin, "actuators", "must be a list of {name: NAME, lo: LO, hi: HI} (lo/hi optional)");
    }
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string key = "actuators[" + std::to_string(i) + "]";
      ActuatorConfig a;
      if (list[i].IsScalar()) {
        a.name = list[i].Scalar();
      } else {
        const YAML::Node m = Map(list[i], origin, key);
        CheckKeys(m, origin, key + ".", kActuatorKeys);
        if (!m["name"]) Fail(origin, key, "needs a name");
        a.name = Scalar(m["name"], origin, key + ".name");
        if (m["lo"]) a.lo = Number(m["lo"], origin, key + ".lo");
        if (m["hi"]) a.hi = Number(m["hi"], origin, key + ".hi");
      }
      c.actuators.push_back(a);
    }
  }
  if (root["objective"]) c.objective = Scalar(root["objective"], origin, "objective");
  if (root["constraints"]) c.constraints = StringList(root["constraints"], origin, "constraints");
  if (root["penalty_weight"]) {
    c.penalty_weight = Number(root["penalty_weight"], origin, "penalty_weight");
  }
  if (root["controller"]) c.controller = Scalar(root["controller"], origin, "controller");
  if (root["controller_options"]) {
    for (const auto& item : Map(root["controller_options"], origin, "controller_options")) {
      const std::string key = item.first.Scalar();
      c.controller_options[key] = Scalar(item.second, origin, "controller_options." + key);
    }
  }
  if (root["budget"]) {
    const YAML::Node b = Map(root["budget"], origin, "budget");
    CheckKeys(b, origin, "budget.", kBudgetKeys);
    if (b["max_evaluations"]) {
      c.max_evaluations =
          static_cast<int>(Integer(b["max_evaluations"], origin, "budget.max_evaluations"));
    }
    if (b["time_limit_seconds"]) {
      c.time_limit_seconds = Number(b["time_limit_seconds"], origin, "budget.time_limit_seconds");
    }
    if (b["threads"]) c.threads = static_cast<int>(Integer(b["threads"], origin, "budget.threads"));
  }
  if (root["seed"]) {
    const long long seed = Integer(root["seed"], origin, "seed");
    if (seed < 0) Fail(origin, "seed", "must be >= 0");
    c.seed = static_cast<std::uint64_t>(seed);
  }
  if (root["horopter"]) {
    const YAML::Node h = Map(root["horopter"], origin, "horopter");
    CheckKeys(h, origin, "horopter.", {"dmin_px", "dmax_px", "zmin_m", "zmax_m"});
    if (h["dmin_px"] || h["dmax_px"]) c.horopter_px = Band(h, "dmin_px", "dmax_px", origin);
    if (h["zmin_m"] || h["zmax_m"]) c.horopter_m = Band(h, "zmin_m", "zmax_m", origin);
  }
  if (root["camera"]) {
    const YAML::Node m = Map(root["camera"], origin, "camera");
    CheckKeys(m, origin, "camera.", kCameraKeys);
    Camera cam;
    double* fields[] = {&cam.focal_px, &cam.baseline_m, &cam.cx, &cam.cy, &cam.doffs_px};
    for (std::size_t i = 0; i < kCameraKeys.size(); ++i) {
      const std::string& k = kCameraKeys[i];
      if (m[k]) {
        *fields[i] = Number(m[k], origin, "camera." + k);
      } else if (k == "focal_px" || k == "baseline_m") {
        Fail(origin, "camera", "needs " + k);
      }
    }
    c.camera = cam;
  }
  if (root["scene"]) c.scene = Scalar(root["scene"], origin, "scene");
  if (root["adaptive"]) {
    const YAML::Node a = Map(root["adaptive"], origin, "adaptive");
    CheckKeys(a, origin, "adaptive.", kAdaptiveKeys);
    if (a["mode"]) {
      const std::string mode = Scalar(a["mode"], origin, "adaptive.mode");
      if (mode == "fixed") {
        c.adaptive.mode = AdaptiveConfig::Mode::kFixed;
      } else if (mode == "adaptive") {
        c.adaptive.mode = AdaptiveConfig::Mode::kAdaptive;
      } else {
        Fail(origin, "adaptive.mode", "'" + mode + "': must be fixed or adaptive");
      }
    }
    if (a["frame_budget_ms"]) {
      c.adaptive.frame_budget_ms = Number(a["frame_budget_ms"], origin, "adaptive.frame_budget_ms");
    }
    if (a["max_overhead"]) {
      c.adaptive.max_overhead = Number(a["max_overhead"], origin, "adaptive.max_overhead");
    }
    if (a["metrics"]) c.adaptive.metrics = StringList(a["metrics"], origin, "adaptive.metrics");
  }
  if (check) CheckConfig(c, origin);
  return c;
}

RunConfig ReadConfig(const fs::path& file, const std::string& matcher_hint, bool check) {
  return ParseConfig(ReadTextFile(file, "config"), file.string(), matcher_hint, check);
}

void CheckConfig(const RunConfig& c, const std::string& origin) {
  std::string why;
  if (!c.IsValid(&why)) throw InvalidArgument(origin + ": " + why);
  std::unique_ptr<Matcher> matcher;
  try {
    matcher = CreateMatcher(c.matcher);
  } catch (const NotFound& e) {
    throw NotFound(origin + ": key 'matcher': " + e.what());
  }
  const ParameterSpec& spec = matcher->Spec();
  for (const auto& [name, value] : c.parameters) {
    const Parameter* p = nullptr;
    try {
      p = &spec.Get(name);
    } catch (const NotFound& e) {
      throw NotFound(origin + ": key 'parameters." + name + "': " + e.what());
    }
    if (!p->Accepts(value)) {
      throw InvalidArgument(origin + ": key 'parameters." + name + "': " + name + " = " +
                            p->Format(value) + ": " + p->DescribeDomain());
    }
  }
  if (!spec.Validate(spec.Complete(c.parameters), cv::Size(), &why)) {
    throw InvalidArgument(origin + ": key 'parameters': " + why);
  }
  for (const auto& a : c.actuators) {
    try {
      const Actuator parsed = Actuator::Parse(a.ToText(spec), spec);
      (void)parsed;
    } catch (const Error& e) {
      throw InvalidArgument(origin + ": key 'actuators." + a.name + "': " + e.what());
    }
  }
  try {
    if (!c.objective.empty()) {
      Objective::Parse(c.objective, c.constraints);
    } else {
      for (const auto& text : c.constraints) {
        const Constraint constraint = Constraint::Parse(text);
        MetricRegistry::Instance().Find(constraint.metric);
      }
    }
  } catch (const NotFound& e) {
    throw NotFound(origin + ": key '" + std::string(c.objective.empty() ? "constraints"
                                                                        : "objective") +
                   "': " + e.what());
  } catch (const Error& e) {
    throw InvalidArgument(origin + ": key '" + std::string(c.objective.empty() ? "constraints"
                                                                               : "objective") +
                          "': " + e.what());
  }
  if (!c.controller.empty()) {
    std::unique_ptr<Controller> controller;
    try {
      controller = ControllerRegistry::Instance().Create(c.controller);
    } catch (const NotFound& e) {
      throw NotFound(origin + ": key 'controller': " + e.what());
    }
    try {
      controller->SetOptions(c.controller_options);
    } catch (const Error& e) {
      throw InvalidArgument(origin + ": key 'controller_options': " + e.what());
    }
  } else if (!c.controller_options.empty()) {
    throw InvalidArgument(origin + ": key 'controller_options': given without 'controller'");
  }
  for (const auto& m : c.adaptive.metrics) {
    try {
      MetricRegistry::Instance().Find(m);
    } catch (const NotFound& e) {
      throw NotFound(origin + ": key 'adaptive.metrics': " + e.what());
    }
  }
}

std::string FormatConfig(const RunConfig& c) {
  const std::unique_ptr<Matcher> matcher = CreateMatcher(c.matcher);
  const ParameterSpec& spec = matcher->Spec();
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "version" << YAML::Value << RunConfig::kVersion;
  out << YAML::Key << "matcher" << YAML::Value << c.matcher;
  if (!c.parameters.empty()) {
    out << YAML::Key << "parameters" << YAML::Value << YAML::BeginMap;
    for (const auto& p : spec.parameters()) {
      const auto it = c.parameters.find(p.name);
      if (it == c.parameters.end()) continue;
      out << YAML::Key << p.name << YAML::Value
          << (p.IsIntegral() ? p.Format(it->second) : FormatDouble(it->second));
    }
    out << YAML::EndMap;
  }
  if (!c.actuators.empty()) {
    out << YAML::Key << "actuators" << YAML::Value << YAML::BeginSeq;
    for (const auto& a : c.actuators) {
      out << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << a.name;
      const Parameter* p = spec.Find(a.name);
      const auto value = [&](double v) {
        return p && p->IsIntegral() ? p->Format(v) : FormatDouble(v);
      };
      // Choice labels are not numbers; boxes are written as codes.
      const auto code = [&](double v) {
        return p && p->kind == ParameterKind::kChoice ? FormatDouble(v) : value(v);
      };
      if (a.lo) out << YAML::Key << "lo" << YAML::Value << code(*a.lo);
      if (a.hi) out << YAML::Key << "hi" << YAML::Value << code(*a.hi);
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }
  if (!c.objective.empty()) out << YAML::Key << "objective" << YAML::Value << c.objective;
  if (!c.constraints.empty()) {
    out << YAML::Key << "constraints" << YAML::Value << YAML::Flow << c.constraints;
  }
  if (c.penalty_weight) {
    out << YAML::Key << "penalty_weight" << YAML::Value << FormatDouble(*c.penalty_weight);
  }
  if (!c.controller.empty()) out << YAML::Key << "controller" << YAML::Value << c.controller;
  if (!c.controller_options.empty()) {
    out << YAML::Key << "controller_options" << YAML::Value << YAML::BeginMap;
    for (const auto& [k, v] : c.controller_options) {
      out << YAML::Key << k << YAML::Value << YAML::DoubleQuoted << v;
    }
    out << YAML::EndMap;
  }
  if (c.max_evaluations || c.time_limit_seconds || c.threads) {
    out << YAML::Key << "budget" << YAML::Value << YAML::BeginMap;
    if (c.max_evaluations) {
      out << YAML::Key << "max_evaluations" << YAML::Value << *c.max_evaluations;
    }
    if (c.time_limit_seconds) {
      out << YAML::Key << "time_limit_seconds" << YAML::Value
          << FormatDouble(*c.time_limit_seconds);
    }
    if (c.threads) out << YAML::Key << "threads" << YAML::Value << *c.threads;
    out << YAML::EndMap;
  }
  if (c.seed) out << YAML::Key << "seed" << YAML::Value << *c.seed;
  if (c.horopter_px || c.horopter_m) {
    out << YAML::Key << "horopter" << YAML::Value << YAML::Flow << YAML::BeginMap;
    if (c.horopter_px) {
      out << YAML::Key << "dmin_px" << YAML::Value << FormatDouble(c.horopter_px->first)
          << YAML::Key << "dmax_px" << YAML::Value << FormatDouble(c.horopter_px->second);
    } else {
      out << YAML::Key << "zmin_m" << YAML::Value << FormatDouble(c.horopter_m->first)
          << YAML::Key << "zmax_m" << YAML::Value << FormatDouble(c.horopter_m->second);
    }
    out << YAML::EndMap;
  }
  if (c.camera) {
    out << YAML::Key << "camera" << YAML::Value << YAML::Flow << YAML::BeginMap;
    const double fields[] = {c.camera->focal_px, c.camera->baseline_m, c.camera->cx,
                             c.camera->cy, c.camera->doffs_px};
    for (std::size_t i = 0; i < kCameraKeys.size(); ++i) {
      out << YAML::Key << kCameraKeys[i] << YAML::Value << FormatDouble(fields[i]);
    }
    out << YAML::EndMap;
  }
  if (!c.scene.empty()) out << YAML::Key << "scene" << YAML::Value << YAML::DoubleQuoted << c.scene;
  out << YAML::Key << "adaptive" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "mode" << YAML::Value << ToString(c.adaptive.mode);
  out << YAML::Key << "frame_budget_ms" << YAML::Value << FormatDouble(c.adaptive.frame_budget_ms);
  out << YAML::Key << "max_overhead" << YAML::Value << FormatDouble(c.adaptive.max_overhead);
  if (!c.adaptive.metrics.empty()) {
    out << YAML::Key << "metrics" << YAML::Value << YAML::Flow << c.adaptive.metrics;
  }
  out << YAML::EndMap;
  out << YAML::EndMap;
  if (!out.good()) throw Error("cannot write the config as YAML: " + out.GetLastError());
  return "# stereoloop configuration (keys: docs/embedding.md)\n" + std::string(out.c_str()) +
         "\n";
}

void WriteConfig(const RunConfig& config, const fs::path& file) {
  WriteTextAtomically(file, FormatConfig(config));
}

bool operator==(const ActuatorConfig& a, const ActuatorConfig& b) {
  return a.name == b.name && a.lo == b.lo && a.hi == b.hi;
}

bool operator==(const AdaptiveConfig& a, const AdaptiveConfig& b) {
  return a.mode == b.mode && a.frame_budget_ms == b.frame_budget_ms &&
         a.max_overhead == b.max_overhead && a.metrics == b.metrics;
}

bool operator==(const RunConfig& a, const RunConfig& b) {
  return a.matcher == b.matcher && a.parameters == b.parameters && a.actuators == b.actuators &&
         a.objective == b.objective && a.constraints == b.constraints &&
         a.penalty_weight == b.penalty_weight && a.controller == b.controller &&
         a.controller_options == b.controller_options && a.max_evaluations == b.max_evaluations &&
         a.time_limit_seconds == b.time_limit_seconds && a.threads == b.threads &&
         a.seed == b.seed && a.horopter_px == b.horopter_px && a.horopter_m == b.horopter_m &&
         SameCamera(a.camera, b.camera) && a.scene == b.scene && a.adaptive == b.adaptive;
}

}  // namespace stereoloop
