// What a sweep keeps per grid point until it writes sweep.csv: one number per metric and an
// index into a table of distinct statuses: 8 bytes per metric plus 4 per point, whatever the image
// size (no disparity map, no reason string per value). A 1,000,000-point grid (the most `sweep`
// accepts) of 17 metrics holds 140 MB; see docs/performance.md#memory.
#pragma once

#include <cstdint>
#include <mutex>
#include <ostream>
#include <string>
#include <unordered_map>
#include <vector>

#include "stereoloop/metric.h"

namespace stereoloop::experiments {

class SweepResults {
 public:
  SweepResults(long points, std::size_t metrics);

  // Stores point i: `values` (one per metric, or empty when the point failed) and its status
  // ("ok", "undefined: ...", "error: ..."). Safe to call from several threads for different i.
  void Set(long i, const std::vector<MetricValue>& values, const std::string& status);

  long points() const { return points_; }
  std::size_t metrics() const { return metrics_; }
  // The readers below are for after the evaluation, once every Set has returned.
  // Metric k at point i; NaN when there is no number (undefined, non-finite or a failed point:
  // the status says which).
  double value(long i, std::size_t k) const {
    return values_[static_cast<std::size_t>(i) * metrics_ + k];
  }
  bool has_value(long i, std::size_t k) const;
  const std::string& status(long i) const;
  bool failed(long i) const { return status(i).rfind("error", 0) == 0; }
  // Distinct statuses seen so far (for tests and the memory figures).
  std::size_t distinct_statuses() const { return statuses_.size(); }

 private:
  long points_;
  std::size_t metrics_;
  std::vector<double> values_;         // points x metrics, row-major.
  std::vector<std::uint32_t> status_;  // Per point, an index into statuses_.
  std::vector<std::string> statuses_;  // Distinct statuses; [0] = "" (not evaluated).
  std::unordered_map<std::string, std::uint32_t> status_index_;
  std::mutex mutex_;  // Guards statuses_ and status_index_ while Set runs.
};

}  // namespace stereoloop::experiments
