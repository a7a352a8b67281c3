// `stereoloop compare` as an engine: runs an experiment file's whole matrix (tuning jobs,
// baselines and GT oracles) in parallel, resumably and optionally as one shard of several, or
// merges the output folders of shards; then writes the reports. The CLI and the Python module's
// compare() are faces over RunCompare.
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "stereoloop/experiments/experiment_runner.h"
#include "stereoloop/experiments/report.h"

namespace stereoloop::experiments {

struct CompareOptions {
  // EXPERIMENT: the experiment file (YAML, see docs/experiments.md); exclusive with --merge.
  std::filesystem::path experiment;
  // --out DIR: output folder, created if missing; a rerun into it resumes.
  std::filesystem::path out;
  // --jobs N: jobs run at the same time, >= 0; 0 = one per hardware thread.
  int jobs = 0;
  // --shard I/N: run only the jobs k with k mod N = I (0 <= I < N).
  std::string shard;
  // --merge DIR...: output folders of shards of one experiment, combined into --out.
  std::vector<std::filesystem::path> merge;
  // --no-plot: no PNGs.
  bool no_plot = false;
  // --quiet: no progress and no summary lines on stdout (warnings and errors still on stderr).
  bool quiet = false;
  // --dry-run: check the file, load the scenes and list the job counts; run and write nothing.
  bool dry_run = false;

  // Flag combinations (no file is read): --out, EXPERIMENT or --merge, --jobs, --shard.
  bool IsValid(std::string* error) const;
};

struct CompareResult {
  bool ok = true;          // No failed job, and (merging) no job without a record.
  int jobs = 0;            // Jobs of this run (this shard's), or of the merged matrix.
  int merged_records = 0;  // Merging: job records taken from the shards' folders.
  RunJobsStats ran;        // Running: jobs run now, kept, failed.
  ReportStats report;      // What the reports hold and which files were written.
};

// Checks the options (UsageError), then runs (or, with `merge`, merges) and writes the reports.
// Every error in the experiment file is found before any job runs (UsageError naming the file and
// key). `log` receives the lines `stereoloop compare` prints (null or options.quiet: none);
// warnings go to stderr.
CompareResult RunCompare(const CompareOptions& options, std::ostream* log);

}  // namespace stereoloop::experiments
