// The reports of `stereoloop compare`, built from the job records alone (so a merged set of
// shards gives the same files as one run): results.jsonl, summary.csv, summary.md and the plots.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "stereoloop/experiments/json_output.h"
#include "stereoloop/experiments/report_summary.h"

namespace stereoloop::experiments {

struct ReportOptions {
  bool plots = true;  // Draw the PNGs (needs python3 with matplotlib).
};

struct ReportStats {
  int jobs = 0;                       // Jobs in the matrix.
  int present = 0;                    // With a record (finished or failed).
  int failed = 0;                     // Records with status "error".
  std::vector<std::string> written;   // File names written into the folder.
  std::vector<std::string> warnings;  // Records skipped and plots not drawn, and why.
  std::vector<SummaryRow> rows;       // The rows of summary.csv, in its order.
};

// Reads the record of every job of `matrix` (experiment.json) from `jobs_dir` and writes into
// `out_dir`:
//  - results.jsonl: one line per job with a record, in matrix order, without its trace and grid
//    (those stay in jobs/), with "gt" (the report metric at the best), "vs_default" and
//    "gap_to_oracle" for tuning jobs;
//  - summary.csv and summary.md: per matcher x actuator set x objective x controller, and the
//    baselines and oracle as rows of their own;
//  - per_scene.png, convergence.png, io_curves.png, pareto.png (unless !options.plots), from
//    plot_data.json.
ReportStats WriteReport(const Json& matrix, const std::filesystem::path& jobs_dir,
                        const std::filesystem::path& out_dir, const ReportOptions& options);

}  // namespace stereoloop::experiments
