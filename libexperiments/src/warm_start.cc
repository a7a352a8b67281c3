#include "stereoloop/experiments/warm_start.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "stereoloop/config.h"
#include "stereoloop/error.h"
#include "stereoloop/experiments/csv.h"
#include "stereoloop/experiments/json_output.h"
#include "stereoloop/registry.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

std::string ReadText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw IoError("--warm-start '" + file.string() + "': cannot read the file (does it exist?)");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string Names(const std::vector<Actuator>& actuators) {
  std::string out;
  for (const auto& a : actuators) out += (out.empty() ? "" : ", ") + a.name;
  return out;
}

// "--warm-start 'FILE': ..." for a file of another matcher.
void CheckMatcher(const fs::path& file, const std::string& written_for, const std::string& matcher) {
  if (!written_for.empty() && written_for != matcher) {
    throw InvalidArgument("--warm-start '" + file.string() + "': written for matcher '" +
                          written_for + "', but this run tunes '" + matcher +
                          "'; warm-start from a run of the same matcher");
  }
}

// "--warm-start 'FILE' tuned the actuators ...": a run of another actuator set.
void CheckActuatorSet(const fs::path& file, const std::set<std::string>& theirs,
                      const std::vector<Actuator>& actuators) {
  std::set<std::string> ours;
  for (const auto& a : actuators) ours.insert(a.name);
  if (theirs == ours) return;
  std::string list;
  for (const auto& name : theirs) list += (list.empty() ? "" : ", ") + name;
  throw InvalidArgument("--warm-start '" + file.string() + "' tuned the actuators " + list +
                        "; this run's are " + Names(actuators) +
                        ": warm-start from a run of the same actuator set");
}

// A table or point that names a parameter of the matcher which is not an actuator of this run was
// written for another actuator set: its values of the shared actuators belong with values of that
// one, which this run holds fixed elsewhere.
void CheckNoOtherActuator(const fs::path& file, const std::vector<std::string>& keys,
                          const ParameterSpec& spec, const std::vector<Actuator>& actuators,
                          const std::string& where) {
  for (const std::string& key : keys) {
    if (spec.Find(key) == nullptr) continue;
    const bool ours = std::any_of(actuators.begin(), actuators.end(),
                                  [&](const Actuator& a) { return a.name == key; });
    if (!ours) {
      throw InvalidArgument("--warm-start '" + file.string() + "': " + where + " " + key +
                            ", which is not an actuator of this run (" + Names(actuators) +
                            "): it was written for another actuator set");
    }
  }
}

// The actuator values of one JSON object of numbers; an actuator without a number is another
// actuator set.
ParameterSet PointFromJson(const fs::path& file, const Json& object,
                           const std::vector<Actuator>& actuators, const std::string& where) {
  if (!object.is_object()) {
    throw IoError("--warm-start '" + file.string() + "': " + where +
                  " is not an object of actuator values");
  }
  ParameterSet point;
  for (const auto& a : actuators) {
    const auto it = object.find(a.name);
    if (it == object.end()) {
      std::string keys;
      for (const auto& [k, v] : object.items()) keys += (keys.empty() ? "" : ", ") + k;
      throw InvalidArgument("--warm-start '" + file.string() + "': " + where + " has no value for '" +
                            a.name + "' (it has " + (keys.empty() ? "none" : keys) +
                            "): it was written for another actuator set; this run's actuators are " +
                            Names(actuators));
    }
    if (!it->is_number()) {
      throw IoError("--warm-start '" + file.string() + "': " + where + "'s '" + a.name +
                    "' is not a number");
    }
    point[a.name] = it->get<double>();
  }
  return point;
}

WarmStart FromCsv(const fs::path& file, const std::string& matcher, const ParameterSpec& spec,
                  const std::vector<Actuator>& actuators, int max_points) {
  std::vector<std::vector<std::string>> rows;
  if (!ParseCsv(ReadText(file), &rows) || rows.empty()) {
    throw IoError("--warm-start '" + file.string() + "': not a CSV table with a header row");
  }
  const std::vector<std::string>& header = rows.front();
  auto column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  };
  std::vector<int> columns;
  for (const auto& a : actuators) {
    const int c = column(a.name);
    if (c < 0) {
      std::string have;
      for (const auto& h : header) have += (have.empty() ? "" : ", ") + h;
      throw InvalidArgument("--warm-start '" + file.string() + "' has no column '" + a.name +
                            "' (its columns: " + have +
                            "): it was written for another actuator set; this run's actuators are " +
                            Names(actuators));
    }
    columns.push_back(c);
  }
  CheckNoOtherActuator(file, header, spec, actuators, "its columns include");
  // A trace.csv does not name its matcher; the result.json tune writes beside it does.
  const fs::path beside = file.parent_path() / "result.json";
  std::error_code ignored;
  if (file.filename() == "trace.csv" && fs::is_regular_file(beside, ignored)) {
    try {
      const Json result = Json::parse(ReadText(beside));
      if (result.is_object()) {
        const std::string written_for = result.value("matcher", std::string());
        if (!written_for.empty() && written_for != matcher) {
          throw InvalidArgument("--warm-start '" + file.string() + "': its run (" +
                                beside.string() + ") tuned matcher '" + written_for +
                                "', but this run tunes '" + matcher +
                                "'; warm-start from a run of the same matcher");
        }
      }
    } catch (const Json::parse_error&) {
      // Not tune's result file: the trace is judged by its columns alone.
    }
  }
  const int cost_column = column("cost");
  WarmStart warm;
  warm.file = file;
  warm.kind = cost_column >= 0 ? "trace" : "points";
  std::vector<std::pair<double, ParameterSet>> ranked;
  std::set<ParameterSet> seen;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& row = rows[r];
    if (row.size() == 1 && row[0].empty()) continue;  // A blank line.
    auto number = [&](int c, const std::string& name) {
      double v = 0.0;
      std::size_t used = 0;
      const std::string text = c < static_cast<int>(row.size()) ? row[c] : "";
      try {
        v = std::stod(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != text.size() || !std::isfinite(v)) {
        throw IoError("--warm-start '" + file.string() + "': row " + std::to_string(r + 1) +
                      ", column '" + name + "' = '" + text + "' is not a number");
      }
      return v;
    };
    ParameterSet point;
    for (std::size_t i = 0; i < actuators.size(); ++i) {
      point[actuators[i].name] = number(columns[i], actuators[i].name);
    }
    const double cost = cost_column >= 0 ? number(cost_column, "cost") : 0.0;
    if (!seen.insert(point).second) continue;  // A memo hit of the trace, or a repeated row.
    ranked.emplace_back(cost, std::move(point));
  }
  // A trace's best points first (the order of the file among equal costs).
  if (cost_column >= 0) {
    std::stable_sort(ranked.begin(), ranked.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
  }
  for (auto& [cost, point] : ranked) {
    if (static_cast<int>(warm.points.size()) >= max_points) break;
    warm.points.push_back(std::move(point));
  }
  return warm;
}

WarmStart FromJson(const fs::path& file, const std::string& matcher, const ParameterSpec& spec,
                   const std::vector<Actuator>& actuators, int max_points) {
  Json json;
  try {
    json = Json::parse(ReadText(file));
  } catch (const Json::parse_error& e) {
    throw IoError("--warm-start '" + file.string() + "' is not valid JSON: " + e.what());
  }
  WarmStart warm;
  warm.file = file;
  if (json.is_object() && json.contains("best_actuators")) {
    // A tune's result.json: its best point.
    warm.kind = "result";
    CheckMatcher(file, json.value("matcher", std::string()), matcher);
    if (json["best_actuators"].is_object()) {
      std::set<std::string> theirs;
      for (const auto& [name, value] : json["best_actuators"].items()) theirs.insert(name);
      CheckActuatorSet(file, theirs, actuators);
    }
    warm.points.push_back(PointFromJson(file, json["best_actuators"], actuators,
                                        "its \"best_actuators\""));
    return warm;
  }
  const Json* list = &json;
  if (json.is_object() && json.contains("points")) {
    CheckMatcher(file, json.value("matcher", std::string()), matcher);
    list = &json["points"];
  }
  if (!list->is_array()) {
    throw IoError("--warm-start '" + file.string() +
                  "': expected a tune's result.json, a list of points [{\"NAME\": value, ...}, "
                  "...] or {\"points\": [...]}");
  }
  warm.kind = "points";
  for (std::size_t k = 0; k < list->size() && static_cast<int>(warm.points.size()) < max_points;
       ++k) {
    if ((*list)[k].is_object()) {
      std::vector<std::string> keys;
      for (const auto& [key, value] : (*list)[k].items()) keys.push_back(key);
      CheckNoOtherActuator(file, keys, spec, actuators, "point " + std::to_string(k + 1) + " sets");
    }
    warm.points.push_back(
        PointFromJson(file, (*list)[k], actuators, "point " + std::to_string(k + 1)));
  }
  return warm;
}

WarmStart FromConfig(const fs::path& file, const std::string& matcher,
                     const std::vector<Actuator>& actuators) {
  // No checks against the registries: the file only lends its point; its loop keys are not used.
  const RunConfig config = ReadConfig(file, matcher, /*check=*/false);
  CheckMatcher(file, config.matcher, matcher);
  if (!config.actuators.empty()) {
    std::set<std::string> theirs;
    for (const auto& a : config.actuators) theirs.insert(a.name);
    CheckActuatorSet(file, theirs, actuators);
  }
  WarmStart warm;
  warm.file = file;
  warm.kind = "config";
  ParameterSet point;
  for (const auto& a : actuators) {
    const auto it = config.parameters.find(a.name);
    if (it == config.parameters.end()) {
      throw InvalidArgument("--warm-start '" + file.string() + "' has no value for '" + a.name +
                            "' under 'parameters'; this run's actuators are " + Names(actuators));
    }
    point[a.name] = it->second;
  }
  warm.points.push_back(std::move(point));
  return warm;
}

}  // namespace

int DefaultWarmStartPoints(int actuators) { return 2 * actuators + 1; }

WarmStart ReadWarmStart(const fs::path& file, const std::string& matcher,
                        const std::vector<Actuator>& actuators, int max_points) {
  if (max_points < 1) throw InvalidArgument("--warm-start: at least one point must be kept");
  // The matcher's parameters tell a column or key of another actuator set from other data.
  const std::unique_ptr<Matcher> prototype = MatcherRegistry::Instance().Create(matcher);
  const ParameterSpec& spec = prototype->Spec();
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  WarmStart warm;
  if (ext == ".csv") {
    warm = FromCsv(file, matcher, spec, actuators, max_points);
  } else if (ext == ".json") {
    warm = FromJson(file, matcher, spec, actuators, max_points);
  } else if (ext == ".yaml" || ext == ".yml") {
    warm = FromConfig(file, matcher, actuators);
  } else {
    throw IoError("--warm-start '" + file.string() +
                  "': unknown kind of file; give a trace.csv, a result.json, a best_config.yaml "
                  "or a .json list of points");
  }
  if (warm.points.empty()) {
    throw InvalidArgument("--warm-start '" + file.string() + "' holds no point");
  }
  return warm;
}

std::vector<std::vector<double>> ApplyWarmStart(const WarmStart& warm, MatcherPlant& plant,
                                                MinimizeOptions* options) {
  const ActuatorSpace& space = plant.space();
  std::vector<std::vector<double>> points = {plant.DefaultPoint()};
  int clamped = 0;
  for (const ParameterSet& values : warm.points) {
    std::vector<double> raw;
    for (int i = 0; i < space.dimension(); ++i) {
      raw.push_back(space.Normalize(i, values.at(space.actuator(i).name)));
    }
    const std::vector<double> x = plant.ToNormalized(values);
    if (raw != x) ++clamped;
    points.push_back(x);
  }
  if (clamped > 0) {
    std::cerr << "note: --warm-start: " << clamped << " of " << warm.points.size()
              << " points lie outside the actuators' box and are clamped into it\n";
  }
  const std::vector<Evaluation> got = plant.EvaluateBatch(points);
  const Evaluation* best = nullptr;
  for (const Evaluation& e : got) {
    if (best == nullptr || e.cost.value < best->cost.value) best = &e;
  }
  if (best != nullptr) options->x0 = best->x;
  return points;
}

}  // namespace stereoloop::experiments
