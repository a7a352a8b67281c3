#include "stereoloop/experiments/sweep_results.h"

#include <cmath>
#include <limits>

#include "stereoloop/metric_selection.h"

namespace stereoloop::experiments {

SweepResults::SweepResults(long points, std::size_t metrics)
    : points_(points),
      metrics_(metrics),
      values_(static_cast<std::size_t>(points) * metrics, std::numeric_limits<double>::quiet_NaN()),
      status_(static_cast<std::size_t>(points), 0),
      statuses_{std::string()} {
  status_index_.emplace(std::string(), 0);
}

void SweepResults::Set(long i, const std::vector<MetricValue>& values, const std::string& status) {
  double* row = values_.data() + static_cast<std::size_t>(i) * metrics_;
  for (std::size_t k = 0; k < metrics_ && k < values.size(); ++k) {
    // Undefined and non-finite values have no number; the status gives the reason.
    row[k] = NonNumberReason(values[k]).empty() ? values[k].value
                                                : std::numeric_limits<double>::quiet_NaN();
  }
  std::uint32_t index = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto [it, inserted] =
        status_index_.emplace(status, static_cast<std::uint32_t>(statuses_.size()));
    if (inserted) statuses_.push_back(status);
    index = it->second;
  }
  status_[static_cast<std::size_t>(i)] = index;
}

bool SweepResults::has_value(long i, std::size_t k) const { return !std::isnan(value(i, k)); }

const std::string& SweepResults::status(long i) const {
  return statuses_[status_[static_cast<std::size_t>(i)]];
}

}  // namespace stereoloop::experiments
