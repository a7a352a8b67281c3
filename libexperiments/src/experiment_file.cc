#include "stereoloop/experiments/experiment_file.h"

#include <glob.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

#include "stereoloop/error.h"
#include "stereoloop/text.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/controller.h"
#include "stereoloop/error.h"
#include "stereoloop/matcher_plant.h"
#include "stereoloop/metric.h"
#include "stereoloop/objective.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

// Raises "FILE: KEY: reason" errors and reads typed values with that context.
class Reader {
 public:
  explicit Reader(fs::path file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& reason) const {
    throw UsageError(file_.string() + ": " + (key.empty() ? "" : key + ": ") + reason);
  }

  void CheckKeys(const YAML::Node& map, const std::string& key,
                 const std::vector<std::string>& known) const {
    for (const auto& kv : map) {
      const std::string name = kv.first.Scalar();
      if (std::find(known.begin(), known.end(), name) == known.end()) {
        Fail(Join(key, name), "unknown key (known: " + stereoloop::Join(known) + ")");
      }
    }
  }

  void RequireMap(const YAML::Node& node, const std::string& key) const {
    if (!node.IsMap()) Fail(key, "expected a mapping (KEY: VALUE lines)");
  }

  std::string String(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) Fail(key, "expected a string");
    return node.Scalar();
  }

  // A list, or one scalar as a list of one.
  std::vector<std::string> StringList(const YAML::Node& node, const std::string& key) const {
    std::vector<std::string> out;
    if (node.IsScalar()) return {node.Scalar()};
    if (!node.IsSequence()) Fail(key, "expected a string or a list of strings");
    for (std::size_t i = 0; i < node.size(); ++i) {
      out.push_back(String(node[i], key + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

  // NAME=VALUE texts from a mapping {NAME: VALUE} or a list of "NAME=VALUE".
  std::vector<std::string> Assignments(const YAML::Node& node, const std::string& key) const {
    std::vector<std::string> out;
    if (node.IsMap()) {
      for (const auto& kv : node) {
        out.push_back(kv.first.Scalar() + "=" + String(kv.second, Join(key, kv.first.Scalar())));
      }
      return out;
    }
    out = StringList(node, key);
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (out[i].find('=') == std::string::npos || out[i].front() == '=') {
        Fail(key + "[" + std::to_string(i) + "]", "'" + out[i] + "': expected NAME=VALUE");
      }
    }
    return out;
  }

  long Integer(const YAML::Node& node, const std::string& key, long lo) const {
    if (node.IsScalar()) {
      try {
        const long v = node.as<long>();
        if (v >= lo) return v;
        Fail(key, node.Scalar() + ": must be >= " + std::to_string(lo));
      } catch (const YAML::BadConversion&) {
      }
    }
    Fail(key, "expected an integer >= " + std::to_string(lo));
  }

  double Real(const YAML::Node& node, const std::string& key, double lo) const {
    if (node.IsScalar()) {
      try {
        const double v = node.as<double>();
        if (std::isfinite(v) && v >= lo) return v;
      } catch (const YAML::BadConversion&) {
      }
    }
    Fail(key, "expected a number >= " + FormatNumber(lo));
  }

  bool Bool(const YAML::Node& node, const std::string& key) const {
    if (node.IsScalar()) {
      try {
        return node.as<bool>();
      } catch (const YAML::BadConversion&) {
      }
    }
    Fail(key, "expected true or false");
  }

  static std::string Join(const std::string& key, const std::string& name) {
    return key.empty() ? name : key + "." + name;
  }

  const fs::path& file() const { return file_; }

 private:
  fs::path file_;
};

std::string Index(const std::string& key, std::size_t i) {
  return key + "[" + std::to_string(i) + "]";
}

// A sequence (possibly of one scalar or mapping) as a list of nodes.
std::vector<YAML::Node> Items(const Reader& r, const YAML::Node& node, const std::string& key) {
  std::vector<YAML::Node> out;
  if (!node || node.IsNull()) r.Fail(key, "is empty: give at least one entry");
  if (node.IsSequence()) {
    for (const auto& item : node) out.push_back(item);
  } else {
    out.push_back(node);
  }
  if (out.empty()) r.Fail(key, "is empty: give at least one entry");
  return out;
}

bool IsSceneSourceSpec(const std::string& spec) {
  const std::string name = spec.substr(0, spec.find(':'));
  return !name.empty() && name.find('/') == std::string::npos &&
         SceneRegistry::Instance().Has(name);
}

// A folder that exists. A name the file system cannot look up (too long, a loop of links) is not
// one, rather than an exception that would reach the user without the file and key.
bool IsFolder(const fs::path& path) {
  std::error_code ec;
  return fs::is_directory(path, ec);
}

bool HasGlob(const std::string& text) { return text.find_first_of("*?[") != std::string::npos; }

// The folders a path or glob names: tried against the experiment file's folder, then the data
// root; an absolute path as it is.
std::vector<std::pair<fs::path, fs::path>> ResolveFolders(const std::string& text,
                                                          const fs::path& file_dir) {
  std::vector<fs::path> roots;
  if (fs::path(text).is_absolute()) {
    roots.push_back("");
  } else {
    roots.push_back(file_dir);
    if (!DataRoot().empty()) roots.push_back(DataRoot());
  }
  std::vector<std::pair<fs::path, fs::path>> out;  // (folder, root)
  for (const auto& root : roots) {
    const fs::path pattern = root.empty() ? fs::path(text) : root / text;
    if (HasGlob(text)) {
      glob_t g{};
      if (::glob(pattern.c_str(), 0, nullptr, &g) == 0) {
        for (std::size_t i = 0; i < g.gl_pathc; ++i) {
          if (IsFolder(g.gl_pathv[i])) out.emplace_back(g.gl_pathv[i], root);
        }
      }
      ::globfree(&g);
    } else if (IsFolder(pattern)) {
      out.emplace_back(pattern, root);
    }
    if (!out.empty()) break;
  }
  std::sort(out.begin(), out.end());
  return out;
}

void ParseScenes(const Reader& r, const YAML::Node& node, Experiment* e) {
  const fs::path file_dir = fs::absolute(r.file()).parent_path();
  const auto items = Items(r, node, "scenes");
  for (std::size_t i = 0; i < items.size(); ++i) {
    const std::string key = Index("scenes", i);
    ExperimentScene base;
    base.key = key;
    std::string text, label;
    if (items[i].IsMap()) {
      r.CheckKeys(items[i], key,
                  {"scene", "name", "horopter_px", "horopter_m", "frame", "gt_scale", "set"});
      if (!items[i]["scene"]) r.Fail(key, "missing 'scene' (a folder, glob or source spec)");
      text = r.String(items[i]["scene"], key + ".scene");
      if (items[i]["name"]) label = r.String(items[i]["name"], key + ".name");
      if (items[i]["horopter_px"]) {
        base.horopter_px = r.String(items[i]["horopter_px"], key + ".horopter_px");
      }
      if (items[i]["horopter_m"]) {
        base.horopter_m = r.String(items[i]["horopter_m"], key + ".horopter_m");
      }
      if (items[i]["frame"]) base.frame = r.String(items[i]["frame"], key + ".frame");
      if (items[i]["set"]) base.set = r.Assignments(items[i]["set"], key + ".set");
      if (items[i]["gt_scale"]) {
        const double s = r.Real(items[i]["gt_scale"], key + ".gt_scale", 0.0);
        if (!(s > 0.0)) r.Fail(key + ".gt_scale", "must be > 0");
        base.gt_scale = s;
      }
      if (!base.horopter_px.empty() && !base.horopter_m.empty()) {
        r.Fail(key, "give horopter_px or horopter_m, not both");
      }
    } else {
      text = r.String(items[i], key);
    }
    if (text.empty()) r.Fail(key, "empty scene");
    if (IsSceneSourceSpec(text)) {
      base.spec = text;
      base.label = label.empty() ? text : label;
      e->scenes.push_back(base);
      continue;
    }
    const auto folders = ResolveFolders(text, file_dir);
    if (folders.empty()) {
      std::string where = "'" + file_dir.string() + "'";
      if (!DataRoot().empty()) where += " and $STEREOLOOP_DATA '" + DataRoot().string() + "'";
      r.Fail(key, "'" + text + "' is not a registered scene source (" +
                      stereoloop::Join(SceneRegistry::Instance().Names()) + ") and matches no folder in " +
                      where + (DataRoot().empty() ? " ($STEREOLOOP_DATA is not set)" : ""));
    }
    if (!label.empty() && folders.size() > 1) {
      r.Fail(key + ".name", "a name needs a single scene, and '" + text + "' matches " +
                                std::to_string(folders.size()) + " folders");
    }
    for (const auto& [folder, root] : folders) {
      ExperimentScene s = base;
      s.spec = fs::absolute(folder).lexically_normal().string();
      s.label = !label.empty() ? label
                : root.empty() ? s.spec
                               : folder.lexically_relative(root).lexically_normal().string();
      e->scenes.push_back(s);
    }
  }
}

// Why matcher `m` with the fixed parameters `set` cannot run (an unknown name, a value outside
// its domain), or empty.
std::string ConfigureError(const ExperimentMatcher& m, const std::vector<std::string>& set) {
  MatcherOptions options;
  options.matcher = m.name;
  options.config = m.config;
  options.set = set;
  try {
    const ConfiguredMatcher configured = ConfigureMatcher(options);
    CheckDomains(configured.matcher->Spec(), configured.parameters);
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

void ParseMatchers(const Reader& r, const YAML::Node& node, Experiment* e) {
  const fs::path file_dir = fs::absolute(r.file()).parent_path();
  const auto items = Items(r, node, "matchers");
  for (std::size_t i = 0; i < items.size(); ++i) {
    ExperimentMatcher m;
    m.key = Index("matchers", i);
    if (items[i].IsMap()) {
      r.CheckKeys(items[i], m.key, {"name", "label", "set", "config"});
      if (!items[i]["name"]) r.Fail(m.key, "missing 'name' (a registered matcher)");
      m.name = r.String(items[i]["name"], m.key + ".name");
      if (items[i]["label"]) m.label = r.String(items[i]["label"], m.key + ".label");
      if (items[i]["set"]) m.set = r.Assignments(items[i]["set"], m.key + ".set");
      if (items[i]["config"]) {
        const fs::path config = r.String(items[i]["config"], m.key + ".config");
        m.config = (config.is_absolute() ? config : file_dir / config).string();
      }
    } else {
      m.name = r.String(items[i], m.key);
    }
    if (m.label.empty()) m.label = m.name;
    const std::string why = ConfigureError(m, m.set);
    if (!why.empty()) r.Fail(m.key, why);
    e->matchers.push_back(m);
  }
  // Every scene's `set` must suit every matcher (names and domains).
  for (const auto& scene : e->scenes) {
    if (scene.set.empty()) continue;
    for (const auto& m : e->matchers) {
      const std::string why = ConfigureError(m, JobSet(m, scene));
      if (!why.empty()) r.Fail(scene.key + ".set", "with matcher '" + m.label + "': " + why);
    }
  }
}

void ParseActuatorSets(const Reader& r, const YAML::Node& node, Experiment* e) {
  const auto items = Items(r, node, "actuators");
  for (std::size_t i = 0; i < items.size(); ++i) {
    ExperimentActuatorSet a;
    a.key = Index("actuators", i);
    if (items[i].IsMap()) {
      r.CheckKeys(items[i], a.key, {"label", "list"});
      if (!items[i]["list"]) r.Fail(a.key, "missing 'list' (actuators NAME or NAME=LO:HI)");
      a.actuators = r.StringList(items[i]["list"], a.key + ".list");
      if (items[i]["label"]) a.label = r.String(items[i]["label"], a.key + ".label");
    } else {
      a.actuators = r.StringList(items[i], a.key);
    }
    if (a.actuators.empty()) r.Fail(a.key, "an actuator set needs at least one actuator");
    if (a.label.empty()) {
      for (const auto& t : a.actuators) a.label += (a.label.empty() ? "" : "+") + t;
    }
    for (const auto& m : e->matchers) {
      const auto matcher = MatcherRegistry::Instance().Create(m.name);
      std::vector<Actuator> parsed;
      for (const auto& text : a.actuators) {
        try {
          parsed.push_back(Actuator::Parse(text, matcher->Spec()));
        } catch (const Error& error) {
          r.Fail(a.key, "'" + text + "' for matcher " + m.label + ": " + error.what());
        }
      }
      for (std::size_t x = 0; x < parsed.size(); ++x) {
        for (std::size_t y = 0; y < x; ++y) {
          if (parsed[x].name == parsed[y].name) {
            r.Fail(a.key, "actuator '" + parsed[x].name + "' is named twice");
          }
        }
      }
    }
    e->actuator_sets.push_back(a);
  }
}

void ParseObjectives(const Reader& r, const YAML::Node& node, Experiment* e) {
  const auto items = Items(r, node, "objectives");
  for (std::size_t i = 0; i < items.size(); ++i) {
    ExperimentObjective o;
    o.key = Index("objectives", i);
    if (items[i].IsMap()) {
      r.CheckKeys(items[i], o.key, {"expression", "constraints", "label"});
      if (!items[i]["expression"]) {
        r.Fail(o.key, "missing 'expression' (a metric, a weighted sum, or 'default')");
      }
      o.expression = r.String(items[i]["expression"], o.key + ".expression");
      if (items[i]["constraints"]) {
        o.constraints = r.StringList(items[i]["constraints"], o.key + ".constraints");
      }
      if (items[i]["label"]) o.label = r.String(items[i]["label"], o.key + ".label");
    } else {
      o.expression = r.String(items[i], o.key);
    }
    if (o.expression == "default") o.expression.clear();
    if (o.label.empty()) {
      o.label = o.expression.empty() ? "default" : o.expression;
      for (const auto& c : o.constraints) o.label += "," + c;
    }
    try {
      Objective::Parse(o.expression.empty() ? kDefaultObjectiveMetric : o.expression,
                       o.constraints);
    } catch (const Error& error) {
      r.Fail(o.key, error.what());
    }
    e->objectives.push_back(o);
  }
}

void ParseControllers(const Reader& r, const YAML::Node& node, Experiment* e) {
  const auto items = Items(r, node, "controllers");
  for (std::size_t i = 0; i < items.size(); ++i) {
    ExperimentController c;
    c.key = Index("controllers", i);
    if (items[i].IsMap()) {
      r.CheckKeys(items[i], c.key, {"name", "label", "options"});
      if (!items[i]["name"]) r.Fail(c.key, "missing 'name' (a registered controller)");
      c.name = r.String(items[i]["name"], c.key + ".name");
      if (items[i]["label"]) c.label = r.String(items[i]["label"], c.key + ".label");
      if (items[i]["options"]) c.options = r.Assignments(items[i]["options"], c.key + ".options");
    } else {
      c.name = r.String(items[i], c.key);
    }
    if (c.label.empty()) {
      c.label = c.name;
      for (const auto& o : c.options) c.label += " " + o;
    }
    try {
      auto controller = ControllerRegistry::Instance().Create(c.name);
      controller->SetOptions(ParseOptionList(c.options));
    } catch (const Error& error) {
      r.Fail(c.key, error.what());
    }
    e->controllers.push_back(c);
  }
}

template <class T>
void CheckUniqueLabels(const Reader& r, const std::vector<T>& items, const char* what) {
  std::map<std::string, std::string> seen;
  for (const auto& item : items) {
    const auto [it, fresh] = seen.emplace(item.label, item.key);
    if (!fresh) {
      r.Fail(item.key, std::string(what) + " '" + item.label + "' also comes from " + it->second +
                           "; give each a distinct name/label");
    }
  }
}

void CheckGroundTruthMetric(const Reader& r, const std::string& key, const std::string& name) {
  try {
    const auto metric = MetricRegistry::Instance().Create(name);
    if (!metric->Info().needs_ground_truth) {
      r.Fail(key, "'" + name + "' is not a ground-truth metric (use gt-bad-2, gt-epe, ...)");
    }
  } catch (const NotFound& error) {
    r.Fail(key, error.what());
  }
}

}  // namespace

std::vector<std::string> JobSet(const ExperimentMatcher& m, const ExperimentScene& scene) {
  std::vector<std::string> set = m.set;
  set.insert(set.end(), scene.set.begin(), scene.set.end());
  return set;
}

fs::path DataRoot() {
  const char* env = std::getenv("STEREOLOOP_DATA");
  return env != nullptr && *env != '\0' ? fs::path(env) : fs::path();
}

Experiment ParseExperimentFile(const fs::path& path) {
  const Reader r(path);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) r.Fail("", "no such file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::Exception& error) {
    r.Fail("", std::string("not valid YAML: ") + error.what());
  }
  if (!root.IsMap()) r.Fail("", "expected a mapping of keys (scenes:, matchers:, ...)");
  r.CheckKeys(
      root, "",
      {"name", "description", "scenes", "matchers", "actuators", "objectives", "controllers",
       "budget", "time_limit", "seeds", "repeats", "oracle", "baselines", "report"});
  Experiment e;
  e.file = path;
  e.name = root["name"] ? r.String(root["name"], "name") : path.stem().string();
  if (root["description"]) r.String(root["description"], "description");
  for (const char* required : {"scenes", "matchers", "actuators", "objectives", "controllers"}) {
    if (!root[required]) r.Fail(required, "missing (required key)");
  }
  if (root["budget"]) e.budget = static_cast<int>(r.Integer(root["budget"], "budget", 1));
  if (root["time_limit"]) e.time_limit = r.Real(root["time_limit"], "time_limit", 0.0);
  if (root["seeds"] && root["repeats"]) {
    r.Fail("repeats", "give seeds (a list) or repeats (N: seeds 1..N), not both");
  }
  if (root["seeds"]) {
    e.seeds.clear();
    const YAML::Node seeds = root["seeds"];
    const auto items = Items(r, seeds, "seeds");
    for (std::size_t i = 0; i < items.size(); ++i) {
      e.seeds.push_back(static_cast<std::uint64_t>(r.Integer(items[i], Index("seeds", i), 0)));
    }
    if (std::set<std::uint64_t>(e.seeds.begin(), e.seeds.end()).size() != e.seeds.size()) {
      r.Fail("seeds", "a seed is listed twice");
    }
  }
  if (root["repeats"]) {
    const long n = r.Integer(root["repeats"], "repeats", 1);
    e.seeds.clear();
    for (long s = 1; s <= n; ++s) e.seeds.push_back(static_cast<std::uint64_t>(s));
  }
  if (const YAML::Node o = root["oracle"]) {
    r.RequireMap(o, "oracle");
    r.CheckKeys(o, "oracle", {"enabled", "metric", "max_points", "record"});
    if (o["enabled"]) e.oracle = r.Bool(o["enabled"], "oracle.enabled");
    if (o["metric"]) e.oracle_metric = r.String(o["metric"], "oracle.metric");
    if (o["max_points"]) {
      e.oracle_points = static_cast<int>(r.Integer(o["max_points"], "oracle.max_points", 2));
    }
    if (o["record"]) {
      e.oracle_record = r.StringList(o["record"], "oracle.record");
      for (std::size_t i = 0; i < e.oracle_record.size(); ++i) {
        if (!MetricRegistry::Instance().Has(e.oracle_record[i])) {
          try {
            MetricRegistry::Instance().Create(e.oracle_record[i]);
          } catch (const NotFound& error) {
            r.Fail(Index("oracle.record", i), error.what());
          }
        }
      }
    }
  }
  CheckGroundTruthMetric(r, "oracle.metric", e.oracle_metric);
  if (const YAML::Node b = root["baselines"]) {
    r.RequireMap(b, "baselines");
    r.CheckKeys(b, "baselines", {"ros", "keep_fixed"});
    if (b["ros"]) e.ros_baseline = r.Bool(b["ros"], "baselines.ros");
    if (b["keep_fixed"]) e.keep_fixed = r.Bool(b["keep_fixed"], "baselines.keep_fixed");
  }
  e.report_metric = e.oracle_metric;
  if (const YAML::Node rep = root["report"]) {
    r.RequireMap(rep, "report");
    r.CheckKeys(rep, "report", {"metric"});
    if (rep["metric"]) e.report_metric = r.String(rep["metric"], "report.metric");
    CheckGroundTruthMetric(r, "report.metric", e.report_metric);
  }
  ParseScenes(r, root["scenes"], &e);
  ParseMatchers(r, root["matchers"], &e);
  ParseActuatorSets(r, root["actuators"], &e);
  ParseObjectives(r, root["objectives"], &e);
  ParseControllers(r, root["controllers"], &e);
  CheckUniqueLabels(r, e.scenes, "scene");
  CheckUniqueLabels(r, e.matchers, "matcher");
  CheckUniqueLabels(r, e.actuator_sets, "actuator set");
  CheckUniqueLabels(r, e.objectives, "objective");
  CheckUniqueLabels(r, e.controllers, "controller");
  return e;
}

}  // namespace stereoloop::experiments
