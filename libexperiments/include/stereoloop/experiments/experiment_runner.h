// Running the jobs of an experiment: loading its scenes once, running each job (a baseline, a GT
// oracle sweep or a tuning loop) into a JSON record, in parallel, writing each record
// atomically as DIR/jobs/<id>.json so that a rerun keeps what is finished.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "stereoloop/experiments/experiment_file.h"
#include "stereoloop/experiments/experiment_matrix.h"
#include "stereoloop/experiments/job_record.h"
#include "stereoloop/experiments/json_output.h"
#include "stereoloop/experiments/scene_options.h"

namespace stereoloop::experiments {

// Every scene of the experiment by label (loader notes go to stderr). A scene that cannot be
// loaded, or an objective that needs ground truth on a scene without it, is a UsageError
// "FILE: scenes[i]: reason" / "FILE: objectives[j]: reason".
std::map<std::string, Scene> LoadExperimentScenes(const Experiment& experiment);

// Runs one job on its scene. Never throws for a failure of the job itself: the record is then
// not ok and has the message. Single-threaded (the plant gets one worker).
JobRecord RunJob(const JobSpec& job, const Scene& scene);

// The finished record of `job` in `jobs_dir`, if there is one with the same inputs and status
// "ok"; nullopt otherwise (missing, unreadable, malformed, failed or from other inputs).
std::optional<JobRecord> ReadJobRecord(const std::filesystem::path& jobs_dir, const JobSpec& job);

struct RunJobsOptions {
  int workers = 1;       // Jobs run at the same time, >= 1.
  bool progress = true;  // Draw the progress line (terminals only).
};

struct RunJobsStats {
  int reused = 0;  // Records kept from an earlier run.
  int run = 0;     // Jobs run now.
  int failed = 0;  // Of those, records with status "error".
};

// Runs the jobs of `jobs` that have no finished record in `jobs_dir` (created), `workers` at a
// time, each record written atomically as soon as its job ends.
RunJobsStats RunJobs(const std::vector<JobSpec>& jobs, const std::map<std::string, Scene>& scenes,
                     const std::filesystem::path& jobs_dir, const RunJobsOptions& options);

}  // namespace stereoloop::experiments
