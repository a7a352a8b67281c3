// The job matrix of an experiment: every scene x matcher x actuator set x objective x controller
// x seed tuning job, plus the baselines (per scene and matcher) and the GT oracle (per scene,
// matcher and actuator set) it is judged against.
#pragma once

#include <string>
#include <vector>

#include "stereoloop/experiments/experiment_file.h"
#include "stereoloop/experiments/json_output.h"

namespace stereoloop::experiments {

struct JobSpec {
  std::string id;    // "<kind>-<16 hex digits>": a hash of `inputs`, stable across runs.
  std::string kind;  // "baseline", "oracle" or "loop".
  Json inputs;       // Everything the job depends on (scene by label), in a canonical order.
};

// The jobs in a fixed order: per scene, its baselines, then its oracles, then its tuning jobs.
// Oracles are only made for scenes with ground truth (`has_gt[i]` for experiment.scenes[i]).
std::vector<JobSpec> ExpandJobs(const Experiment& experiment, const std::vector<bool>& has_gt);

// --shard I/N: job k (in ExpandJobs order) belongs to shard k mod N.
struct Shard {
  int index = 0;  // 0 <= index < count.
  int count = 1;
  bool Contains(std::size_t job) const { return static_cast<int>(job % count) == index; }
};
// Parses "I/N" (0 <= I < N); throws UsageError.
Shard ParseShard(const std::string& text);

// experiment.json: what a report (and --merge) needs without the experiment file: name, report
// and oracle metrics, scene labels, and the jobs with their inputs; "matrix_hash" identifies the
// matrix, so that only shards of the same experiment are merged.
Json MatrixJson(const Experiment& experiment, const std::vector<JobSpec>& jobs);

// 16 hex digits of the 64-bit FNV-1a hash of `text` (hash.h), from the start value compare has
// always used for job ids and the matrix hash.
std::string HashText(const std::string& text);

}  // namespace stereoloop::experiments
