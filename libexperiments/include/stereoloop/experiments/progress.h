// A one-line progress display on stderr: items done / total, elapsed time and ETA.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace stereoloop::experiments {

// Drawn only when stderr is a terminal, so logs and pipes stay quiet. Thread-safe: Advance() may
// be called from any worker thread.
class Progress {
 public:
  // `total` > 0 work items; `label` prefixes the line ("sweep"); `unit` names the items.
  Progress(std::string label, long total, std::string unit = "points");
  ~Progress();

  void Advance(long n = 1);
  // Draws the final state and ends the line (idempotent).
  void Finish();

 private:
  void Draw(long done, bool final);

  const std::string label_;
  const std::string unit_;
  const long total_;
  const bool enabled_;
  const std::chrono::steady_clock::time_point start_;
  std::atomic<long> done_{0};
  std::mutex draw_mutex_;
  std::chrono::steady_clock::time_point last_draw_;
  bool finished_ = false;
};

// "1h02m", "3m05s", "12s".
std::string FormatDuration(double seconds);

}  // namespace stereoloop::experiments
