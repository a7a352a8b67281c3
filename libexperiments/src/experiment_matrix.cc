#include "stereoloop/experiments/experiment_matrix.h"

#include <cstdint>

#include "stereoloop/error.h"
#include "stereoloop/text.h"
#include "stereoloop/experiments/hash.h"

namespace stereoloop::experiments {

namespace {

// The matcher as a job runs it on `scene` (its fixed parameters: JobSet).
Json MatcherInputs(const ExperimentMatcher& m, const ExperimentScene& scene) {
  Json config = m.config.empty() ? Json(nullptr) : Json(m.config);
  return {{"label", m.label}, {"name", m.name}, {"set", JobSet(m, scene)}, {"config", config}};
}

Json SceneInputs(const ExperimentScene& s) {
  Json out = {{"label", s.label}};
  if (!s.horopter_px.empty()) out["horopter_px"] = s.horopter_px;
  if (!s.horopter_m.empty()) out["horopter_m"] = s.horopter_m;
  if (!s.frame.empty()) out["frame"] = s.frame;
  if (s.gt_scale) out["gt_scale"] = *s.gt_scale;
  return out;
}

JobSpec MakeJob(const std::string& kind, Json inputs) {
  inputs["kind"] = kind;
  return {kind + "-" + HashText(inputs.dump()), kind, std::move(inputs)};
}

}  // namespace

std::string HashText(const std::string& text) {
  // This start value (the FNV offset basis short of its last digit) is what compare's job ids
  // and matrix hashes have always been made with; changing it would orphan the records of
  // existing experiment folders, so it stays.
  constexpr std::uint64_t kJobIdOffset = 1469598103934665603ull;
  return Hex64(Fnv1a(text.data(), text.size(), kJobIdOffset));
}

std::vector<JobSpec> ExpandJobs(const Experiment& e, const std::vector<bool>& has_gt) {
  std::vector<JobSpec> jobs;
  for (std::size_t si = 0; si < e.scenes.size(); ++si) {
    const Json scene = SceneInputs(e.scenes[si]);
    for (const auto& m : e.matchers) {
      jobs.push_back(MakeJob("baseline", {{"scene", scene},
                                          {"matcher", MatcherInputs(m, e.scenes[si])},
                                          {"ros", e.ros_baseline},
                                          {"keep_fixed", e.keep_fixed}}));
    }
    if (e.oracle && has_gt.at(si)) {
      for (const auto& m : e.matchers) {
        for (const auto& a : e.actuator_sets) {
          jobs.push_back(
              MakeJob("oracle", {{"scene", scene},
                                 {"matcher", MatcherInputs(m, e.scenes[si])},
                                 {"actuators", {{"label", a.label}, {"list", a.actuators}}},
                                 {"metric", e.oracle_metric},
                                 {"max_points", e.oracle_points},
                                 {"record", e.oracle_record}}));
        }
      }
    }
    for (const auto& m : e.matchers) {
      for (const auto& a : e.actuator_sets) {
        for (const auto& o : e.objectives) {
          for (const auto& c : e.controllers) {
            for (const auto seed : e.seeds) {
              jobs.push_back(MakeJob(
                  "loop",
                  {{"scene", scene},
                   {"matcher", MatcherInputs(m, e.scenes[si])},
                   {"actuators", {{"label", a.label}, {"list", a.actuators}}},
                   {"objective",
                    {{"label", o.label},
                     {"expression", o.expression},
                     {"constraints", o.constraints}}},
                   {"controller", {{"label", c.label}, {"name", c.name}, {"options", c.options}}},
                   {"seed", seed},
                   {"budget", e.budget},
                   {"time_limit", e.time_limit}}));
            }
          }
        }
      }
    }
  }
  return jobs;
}

Shard ParseShard(const std::string& text) {
  Shard shard;
  const auto slash = text.find('/');
  const std::string fix = "--shard '" + text + "': expected I/N with 0 <= I < N, e.g. 0/4";
  if (slash == std::string::npos) throw UsageError(fix);
  try {
    std::size_t used = 0;
    shard.index = std::stoi(text.substr(0, slash), &used);
    if (used != slash) throw UsageError(fix);
    const std::string n = text.substr(slash + 1);
    shard.count = std::stoi(n, &used);
    if (used != n.size()) throw UsageError(fix);
  } catch (const std::logic_error&) {
    throw UsageError(fix);
  }
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count) throw UsageError(fix);
  return shard;
}

Json MatrixJson(const Experiment& e, const std::vector<JobSpec>& jobs) {
  Json list = Json::array();
  std::string all;
  for (const auto& j : jobs) {
    list.push_back({{"id", j.id}, {"kind", j.kind}, {"inputs", j.inputs}});
    all += j.id + "\n";
  }
  Json scenes = Json::array();
  for (const auto& s : e.scenes) scenes.push_back(s.label);
  return {{"name", e.name},
          {"file", e.file.string()},
          {"report_metric", e.report_metric},
          {"oracle_metric", e.oracle_metric},
          {"scenes", scenes},
          {"matrix_hash", HashText(all)},
          {"jobs", list}};
}

}  // namespace stereoloop::experiments
