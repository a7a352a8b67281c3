#include "stereoloop/experiments/job_record.h"

#include <fstream>
#include <iterator>
#include <limits>

#include "stereoloop/error.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Reading a key of a JSON object; `where` is the object's key path ("" at the top, "best").
std::string KeyPath(const std::string& where, const std::string& key) {
  return where.empty() ? key : where + "." + key;
}

[[noreturn]] void Malformed(const std::string& where, const std::string& key,
                            const std::string& what) {
  throw InvalidArgument("key '" + KeyPath(where, key) + "': " + what);
}

const Json& At(const Json& object, const std::string& key, const std::string& where) {
  if (!object.is_object()) {
    throw InvalidArgument(where.empty() ? "not a JSON object"
                                        : "key '" + where + "': not an object");
  }
  const auto it = object.find(key);
  if (it == object.end()) Malformed(where, key, "missing");
  return *it;
}

const Json& ObjectAt(const Json& object, const std::string& key, const std::string& where) {
  const Json& value = At(object, key, where);
  if (!value.is_object()) Malformed(where, key, "expected an object");
  return value;
}

std::string StringAt(const Json& object, const std::string& key, const std::string& where) {
  const Json& value = At(object, key, where);
  if (!value.is_string()) Malformed(where, key, "expected a string");
  return value.get<std::string>();
}

// A number, or NaN for null (the runner writes non-finite numbers as null).
double NumberAt(const Json& object, const std::string& key, const std::string& where) {
  const Json& value = At(object, key, where);
  if (value.is_null()) return kNaN;
  if (!value.is_number()) Malformed(where, key, "expected a number or null");
  return value.get<double>();
}

long long IntegerAt(const Json& object, const std::string& key, const std::string& where) {
  const Json& value = At(object, key, where);
  if (!value.is_number_integer()) Malformed(where, key, "expected an integer");
  return value.get<long long>();
}

template <typename T, typename Read>
std::optional<T> Optional(const Json& object, const std::string& key, Read read) {
  if (!object.contains(key)) return std::nullopt;
  return read(object, key, std::string());
}

std::vector<std::string> StringsAt(const Json& object, const std::string& key,
                                   const std::string& where) {
  const Json& value = At(object, key, where);
  if (!value.is_array()) Malformed(where, key, "expected an array of strings");
  std::vector<std::string> out;
  for (const auto& item : value) {
    if (!item.is_string()) Malformed(where, key, "expected an array of strings");
    out.push_back(item.get<std::string>());
  }
  return out;
}

JobKind ParseKind(const std::string& text) {
  if (text == "baseline") return JobKind::kBaseline;
  if (text == "oracle") return JobKind::kOracle;
  if (text == "loop") return JobKind::kLoop;
  throw InvalidArgument("key 'kind': '" + text + "' (known: baseline, oracle, loop)");
}

EvaluationRecord EvaluationAt(const Json& object, const std::string& key,
                              const std::string& where) {
  ObjectAt(object, key, where);
  try {
    return EvaluationRecord::FromJson(object.at(key));
  } catch (const InvalidArgument& e) {
    // Re-root the nested key path: "key 'metrics': ..." -> "key 'best.metrics': ...".
    const std::string what = e.what();
    const std::string prefix = "key '";
    if (what.rfind(prefix, 0) == 0) {
      throw InvalidArgument(prefix + KeyPath(where, key) + "." + what.substr(prefix.size()));
    }
    throw InvalidArgument("key '" + KeyPath(where, key) + "': " + what);
  }
}

EvaluationTable TableAt(const Json& object, const std::string& key, const std::string& where) {
  const Json& table = ObjectAt(object, key, where);
  const std::string here = KeyPath(where, key);
  EvaluationTable out;
  out.columns = StringsAt(table, "columns", here);
  const Json& rows = At(table, "rows", here);
  if (!rows.is_array()) Malformed(here, "rows", "expected an array");
  for (const auto& row : rows) {
    if (!row.is_array() || row.size() != out.columns.size()) {
      Malformed(here, "rows", "expected rows of " + std::to_string(out.columns.size()) + " values");
    }
    std::vector<double> values;
    for (const auto& v : row) {
      if (!v.is_null() && !v.is_number()) Malformed(here, "rows", "expected numbers or null");
      values.push_back(v.is_number() ? v.get<double>() : kNaN);
    }
    out.rows.push_back(std::move(values));
  }
  return out;
}

void ReadBaselineFields(const Json& json, JobRecord* r) {
  if (json.contains("fixed")) r->fixed = ObjectAt(json, "fixed", "");
  if (!json.contains("baselines")) return;
  const Json& baselines = ObjectAt(json, "baselines", "");
  r->baselines.emplace();
  for (const auto& [name, evaluation] : baselines.items()) {
    r->baselines->emplace_back(name, EvaluationAt(baselines, name, "baselines"));
  }
}

void ReadLoopAndOracleFields(const Json& json, JobRecord* r) {
  r->grid_points = Optional<long long>(json, "grid_points", IntegerAt);
  r->best_cost = Optional<double>(json, "best_cost", NumberAt);
  r->termination = Optional<std::string>(json, "termination", StringAt);
  r->message = Optional<std::string>(json, "message", StringAt);
  r->objective_resolved = Optional<std::string>(json, "objective_resolved", StringAt);
  r->objective_note = Optional<std::string>(json, "objective_note", StringAt);
  r->evaluations = Optional<long long>(json, "evaluations", IntegerAt);
  r->calls = Optional<long long>(json, "calls", IntegerAt);
  r->iterations = Optional<long long>(json, "iterations", IntegerAt);
  r->cost = Optional<double>(json, "cost", NumberAt);
  if (json.contains("trace")) r->trace = TableAt(json, "trace", "");
  if (json.contains("grid")) r->grid = TableAt(json, "grid", "");
  if (json.contains("best_actuators")) r->best_actuators = ObjectAt(json, "best_actuators", "");
  if (json.contains("best")) {
    if (r->kind == JobKind::kLoop && json.at("best").is_null()) {
      r->no_usable_point = true;
    } else {
      r->best = EvaluationAt(json, "best", "");
    }
  }
}

// An "ok" record has every field of its kind.
void CheckComplete(const Json& json, const JobRecord& r) {
  std::vector<const char*> keys;
  if (r.kind == JobKind::kBaseline) keys = {"fixed", "baselines"};
  if (r.kind == JobKind::kOracle) {
    keys = {"grid_points", "best_cost", "best_actuators", "best", "grid", "evaluations"};
  }
  if (r.kind == JobKind::kLoop) {
    keys = {"termination", "message", "objective_resolved", "evaluations", "calls", "iterations",
            "trace",       "best"};
    if (!r.no_usable_point) keys.insert(keys.end(), {"cost", "best_actuators"});
  }
  for (const char* key : keys) {
    if (!json.contains(key))
      Malformed("", key,
                "missing (a finished " + std::string(ToString(r.kind)) + " record has it)");
  }
}

void WriteLoopFields(const JobRecord& r, Json* out) {
  Json& o = *out;
  if (r.termination) o["termination"] = *r.termination;
  if (r.message) o["message"] = *r.message;
  if (r.objective_resolved) o["objective_resolved"] = *r.objective_resolved;
  if (r.objective_note) o["objective_note"] = *r.objective_note;
  if (r.evaluations) o["evaluations"] = *r.evaluations;
  if (r.calls) o["calls"] = *r.calls;
  if (r.iterations) o["iterations"] = *r.iterations;
  if (r.trace) o["trace"] = r.trace->ToJson();
  if (r.no_usable_point) o["best"] = nullptr;
  if (r.cost) o["cost"] = *r.cost;
  if (r.best_actuators) o["best_actuators"] = *r.best_actuators;
  if (r.best) o["best"] = r.best->ToJson();
}

void WriteOracleFields(const JobRecord& r, Json* out) {
  Json& o = *out;
  if (r.grid_points) o["grid_points"] = *r.grid_points;
  if (r.best_cost) o["best_cost"] = *r.best_cost;
  if (r.best_actuators) o["best_actuators"] = *r.best_actuators;
  if (r.best) o["best"] = r.best->ToJson();
  if (r.grid) o["grid"] = r.grid->ToJson();
  if (r.evaluations) o["evaluations"] = *r.evaluations;
}

void WriteBaselineFields(const JobRecord& r, Json* out) {
  if (r.fixed) (*out)["fixed"] = *r.fixed;
  if (!r.baselines) return;
  Json baselines = Json::object();
  for (const auto& [name, evaluation] : *r.baselines) baselines[name] = evaluation.ToJson();
  (*out)["baselines"] = baselines;
}

}  // namespace

const char* ToString(JobKind kind) {
  switch (kind) {
    case JobKind::kBaseline:
      return "baseline";
    case JobKind::kOracle:
      return "oracle";
    case JobKind::kLoop:
      return "loop";
  }
  return "?";
}

double MetricValues::Get(const std::string& name) const {
  for (const auto& [n, v] : values) {
    if (n == name) return v;
  }
  return kNaN;
}

bool MetricValues::Has(const std::string& name) const {
  for (const auto& [n, v] : values) {
    if (n == name) return true;
  }
  return false;
}

EvaluationRecord EvaluationRecord::FromJson(const Json& json) {
  EvaluationRecord e;
  e.parameters = ObjectAt(json, "parameters", "");
  if (json.contains("invalid")) {
    e.invalid = StringAt(json, "invalid", "");
    return e;
  }
  const Json& metrics = ObjectAt(json, "metrics", "");
  for (const auto& [name, value] : metrics.items()) {
    e.metrics.values.emplace_back(name, NumberAt(metrics, name, "metrics"));
  }
  const Json& undefined = ObjectAt(json, "undefined", "");
  for (const auto& [name, value] : undefined.items()) {
    e.undefined.emplace_back(name, StringAt(undefined, name, "undefined"));
  }
  e.seconds = NumberAt(json, "seconds", "");
  return e;
}

Json EvaluationRecord::ToJson() const {
  Json out = {{"parameters", parameters}};
  if (invalid) {
    out["invalid"] = *invalid;
    return out;
  }
  Json m = Json::object();
  for (const auto& [name, value] : metrics.values) m[name] = value;  // NaN is written as null.
  Json u = Json::object();
  for (const auto& [name, why] : undefined) u[name] = why;
  out["metrics"] = m;
  out["undefined"] = u;
  out["seconds"] = seconds;
  return out;
}

int EvaluationTable::Column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return static_cast<int>(i);
  }
  return -1;
}

EvaluationTable EvaluationTable::FromJson(const Json& json) {
  return TableAt(Json{{"table", json}}, "table", "");
}

Json EvaluationTable::ToJson() const {
  Json r = Json::array();
  for (const auto& row : rows) {
    Json values = Json::array();
    for (const double v : row) values.push_back(v);  // NaN is written as null.
    r.push_back(std::move(values));
  }
  return {{"columns", columns}, {"rows", r}};
}

JobLabels JobLabels::FromInputs(JobKind kind, const Json& inputs) {
  JobLabels l;
  l.scene = StringAt(ObjectAt(inputs, "scene", "inputs"), "label", "inputs.scene");
  l.matcher = StringAt(ObjectAt(inputs, "matcher", "inputs"), "label", "inputs.matcher");
  if (kind == JobKind::kBaseline) return l;
  const Json& actuators = ObjectAt(inputs, "actuators", "inputs");
  l.actuators = StringAt(actuators, "label", "inputs.actuators");
  l.actuator_list = StringsAt(actuators, "list", "inputs.actuators");
  if (kind == JobKind::kOracle) return l;
  l.objective = StringAt(ObjectAt(inputs, "objective", "inputs"), "label", "inputs.objective");
  l.controller = StringAt(ObjectAt(inputs, "controller", "inputs"), "label", "inputs.controller");
  const Json& seed = At(inputs, "seed", "inputs");
  if (!seed.is_number_unsigned()) Malformed("inputs", "seed", "expected an unsigned integer");
  l.seed = seed.get<std::uint64_t>();
  return l;
}

double JobRecord::BestMetric(const std::string& metric) const {
  return best ? best->metrics.Get(metric) : kNaN;
}

const EvaluationRecord* JobRecord::Baseline(const std::string& name) const {
  if (!baselines) return nullptr;
  for (const auto& [n, evaluation] : *baselines) {
    if (n == name) return &evaluation;
  }
  return nullptr;
}

JobRecord JobRecord::FromJson(const Json& json) {
  JobRecord r;
  r.id = StringAt(json, "id", "");
  r.kind = ParseKind(StringAt(json, "kind", ""));
  r.inputs = ObjectAt(json, "inputs", "");
  r.labels = JobLabels::FromInputs(r.kind, r.inputs);
  const std::string status = StringAt(json, "status", "");
  if (status != "ok" && status != "error")
    Malformed("", "status", "'" + status + "' (known: ok, error)");
  r.ok = status == "ok";
  if (!r.ok) r.error = StringAt(json, "error", "");
  r.wall_seconds = NumberAt(json, "wall_seconds", "");
  if (r.kind == JobKind::kBaseline) {
    ReadBaselineFields(json, &r);
  } else {
    ReadLoopAndOracleFields(json, &r);
  }
  if (r.ok) CheckComplete(json, r);
  return r;
}

Json JobRecord::ToJson() const {
  Json out = {{"id", id}, {"kind", ToString(kind)}, {"inputs", inputs}};
  if (kind == JobKind::kBaseline) WriteBaselineFields(*this, &out);
  if (kind == JobKind::kOracle) WriteOracleFields(*this, &out);
  if (kind == JobKind::kLoop) WriteLoopFields(*this, &out);
  out["status"] = ok ? "ok" : "error";
  if (!ok) out["error"] = error;
  out["wall_seconds"] = wall_seconds;
  return out;
}

JobRecord ReadJobRecordFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("'" + path.string() + "': cannot read the job record");
  Json json;
  try {
    json = Json::parse(std::string(std::istreambuf_iterator<char>(in), {}));
  } catch (const Json::exception& e) {
    throw IoError("'" + path.string() +
                  "': not valid JSON (a torn or damaged job record): " + e.what());
  }
  try {
    return JobRecord::FromJson(json);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument("'" + path.string() + "': not a job record: " + e.what());
  }
}

}  // namespace stereoloop::experiments
