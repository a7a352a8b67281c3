#include "stereoloop/experiments/compare_run.h"

#include <algorithm>
#include <fstream>
#include <iostream>
#include <iterator>
#include <thread>

#include "stereoloop/error.h"
#include "stereoloop/experiments/experiment_file.h"
#include "stereoloop/experiments/experiment_matrix.h"
#include "stereoloop/experiments/json_output.h"
#include "stereoloop/experiments/output_lock.h"
#include "stereoloop/io.h"
#include "stereoloop/text.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read '" + path.string() + "'");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

Json ReadMatrix(const fs::path& dir) {
  const fs::path path = dir / "experiment.json";
  if (!fs::is_regular_file(path)) {
    throw UsageError("--merge " + dir.string() +
                     ": no experiment.json there (not an output "
                     "folder of 'stereoloop compare')");
  }
  try {
    return Json::parse(ReadText(path));
  } catch (const Json::exception& e) {
    throw IoError("'" + path.string() + "' is not valid JSON: " + e.what());
  }
}

void PrintReport(const ReportStats& report, const fs::path& out, std::ostream* log) {
  for (const auto& w : report.warnings) std::cerr << "warning: " << w << "\n";
  if (!log) return;
  *log << "records:    " << report.present << " of " << report.jobs << " jobs"
       << (report.failed ? ", " + std::to_string(report.failed) + " failed" : "") << "\n"
       << "wrote:      " << out.string() << "/{" << Join(report.written, ",") << "}\n";
}

CompareResult Merge(const CompareOptions& options, std::ostream* log) {
  const fs::path out(options.out);
  std::vector<Json> matrices;
  for (const auto& dir : options.merge) matrices.push_back(ReadMatrix(dir));
  for (std::size_t i = 1; i < matrices.size(); ++i) {
    if (matrices[i].at("matrix_hash") != matrices[0].at("matrix_hash")) {
      throw UsageError("--merge " + options.merge[i].string() + " holds another experiment than " +
                       options.merge[0].string() +
                       " (its job matrix differs); merge shards of one "
                       "experiment file only");
    }
  }
  Json matrix = matrices[0];
  matrix.erase("shard");
  const fs::path jobs_dir = out / "jobs";
  EnsureOutputDirectory(jobs_dir);
  // Held until the reports are written: a second run into the folder fails at once.
  const auto lock = LockOutputFolder(out, "compare --merge");
  int copied = 0;
  for (const auto& job : matrix.at("jobs")) {
    const std::string name = job.at("id").get<std::string>() + ".json";
    std::string best;
    bool best_ok = false;
    for (const auto& dir : options.merge) {
      const fs::path path = fs::path(dir) / "jobs" / name;
      if (!fs::is_regular_file(path)) continue;
      try {
        const std::string text = ReadText(path);
        const Json record = Json::parse(text);
        if (record.at("inputs") != job.at("inputs")) continue;
        const bool ok = record.value("status", "") == "ok";
        if (best.empty() || (ok && !best_ok)) best = text, best_ok = ok;
      } catch (const std::exception&) {
      }
    }
    if (best.empty()) continue;
    const fs::path target = jobs_dir / name;
    std::error_code ec;
    if (!fs::exists(target, ec) || ReadText(target) != best) WriteTextAtomically(target, best);
    ++copied;
  }
  WriteTextAtomically(out / "experiment.json", DumpJson(matrix));
  ReportOptions report_options;
  report_options.plots = !options.no_plot;
  const ReportStats report = WriteReport(matrix, jobs_dir, out, report_options);
  if (!options.quiet && log) {
    *log << "merged:     " << options.merge.size() << " folders, " << copied << " of "
         << matrix.at("jobs").size() << " job records\n";
  }
  PrintReport(report, out, options.quiet ? nullptr : log);
  if (report.present < report.jobs) {
    std::cerr << "warning: " << report.jobs - report.present
              << " jobs have no record in the merged folders (a shard missing or unfinished)\n";
  }
  CompareResult result;
  result.ok = report.present == report.jobs && report.failed == 0;
  result.jobs = static_cast<int>(matrix.at("jobs").size());
  result.merged_records = copied;
  result.report = report;
  return result;
}

CompareResult Run(const CompareOptions& options, std::ostream* log) {
  // Everything that can be wrong with the file is found here, before any job runs.
  const Experiment experiment = ParseExperimentFile(options.experiment);
  const auto scenes = LoadExperimentScenes(experiment);
  std::vector<bool> has_gt;
  for (const auto& s : experiment.scenes)
    has_gt.push_back(scenes.at(s.label).pair.ground_truth.has_value());
  const std::vector<JobSpec> jobs = ExpandJobs(experiment, has_gt);
  const Shard shard = options.shard.empty() ? Shard{} : ParseShard(options.shard);
  std::vector<JobSpec> mine;
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    if (shard.Contains(k)) mine.push_back(jobs[k]);
  }

  const fs::path out(options.out);
  if (options.dry_run) {
    int counts[3] = {0, 0, 0};
    for (const auto& j : mine) ++counts[j.kind == "baseline" ? 0 : j.kind == "oracle" ? 1 : 2];
    if (log)
      *log << "experiment: " << experiment.name << ": valid; " << mine.size() << " jobs ("
           << counts[0] << " baselines, " << counts[1] << " oracles, " << counts[2]
           << " tuning) would run into " << out.string() << "\n";
    CompareResult result;
    result.jobs = static_cast<int>(mine.size());
    return result;
  }
  // Held until the reports are written: a second run into the folder fails at once.
  const auto lock = LockOutputFolder(out, "compare");
  Json matrix = MatrixJson(experiment, jobs);
  if (!options.shard.empty()) matrix["shard"] = options.shard;
  WriteTextAtomically(out / "experiment.json", DumpJson(matrix));
  WriteTextAtomically(out / "experiment.yaml", ReadText(options.experiment));

  const int workers = options.jobs > 0
                          ? options.jobs
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  if (!options.quiet && log) {
    int counts[3] = {0, 0, 0};
    for (const auto& j : mine) ++counts[j.kind == "baseline" ? 0 : j.kind == "oracle" ? 1 : 2];
    *log << "experiment: " << experiment.name << " (" << experiment.file.string() << ")\n"
         << "scenes:     " << experiment.scenes.size() << ", matchers "
         << experiment.matchers.size() << ", actuator sets " << experiment.actuator_sets.size()
         << ", objectives " << experiment.objectives.size() << ", controllers "
         << experiment.controllers.size() << ", seeds " << experiment.seeds.size() << "\n"
         << "jobs:       " << mine.size()
         << (options.shard.empty()
                 ? ""
                 : " (shard " + options.shard + " of " + std::to_string(jobs.size()) + ")")
         << ": " << counts[0] << " baselines, " << counts[1] << " oracles, " << counts[2]
         << " tuning; " << workers << " at a time\n"
         << std::flush;
  }
  RunJobsOptions run_options;
  run_options.workers = workers;
  run_options.progress = !options.quiet;
  const RunJobsStats stats = RunJobs(mine, scenes, out / "jobs", run_options);
  if (!options.quiet && log) {
    *log << "ran:        " << stats.run << " jobs"
         << (stats.reused ? ", kept " + std::to_string(stats.reused) + " finished earlier" : "")
         << (stats.failed ? ", " + std::to_string(stats.failed) + " failed" : "") << "\n";
  }
  ReportOptions report_options;
  report_options.plots = !options.no_plot;
  const ReportStats report = WriteReport(matrix, out / "jobs", out, report_options);
  PrintReport(report, out, options.quiet ? nullptr : log);
  if (report.failed > 0) {
    std::cerr << "error: " << report.failed
              << " jobs failed; summary.md lists them (a rerun runs them again)\n";
  }
  CompareResult result;
  result.ok = report.failed == 0;
  result.jobs = static_cast<int>(mine.size());
  result.ran = stats;
  result.report = report;
  return result;
}

}  // namespace

bool CompareOptions::IsValid(std::string* error) const {
  std::string why;
  if (out.empty()) {
    why = "--out DIR is required (the folder the results go to)";
  } else if (experiment.empty() == merge.empty()) {
    why = "give an EXPERIMENT file to run, or --merge DIR... to combine shards (not both)";
  } else if (!merge.empty() && (!shard.empty() || dry_run)) {
    why = "--shard and --dry-run concern an experiment file; they do not go with --merge";
  } else if (jobs < 0) {
    why = "--jobs " + std::to_string(jobs) + ": must be >= 1 (or 0 for all cores)";
  } else if (!shard.empty()) {
    try {
      ParseShard(shard);
    } catch (const UsageError& e) {
      why = e.what();
    }
  }
  if (why.empty()) return true;
  if (error) *error = why;
  return false;
}

CompareResult RunCompare(const CompareOptions& options, std::ostream* log) {
  std::string why;
  if (!options.IsValid(&why)) throw UsageError(why);
  return options.merge.empty() ? Run(options, log) : Merge(options, log);
}

}  // namespace stereoloop::experiments
