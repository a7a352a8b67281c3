#include "stereoloop/experiments/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace stereoloop::experiments {

namespace {
// Redraw at most this often [s]: often enough to look alive, rarely enough to cost nothing.
constexpr double kRedrawInterval = 0.2;
}  // namespace

Progress::Progress(std::string label, long total, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      enabled_(::isatty(STDERR_FILENO) == 1 && total > 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { Finish(); }

void Progress::Advance(long n) {
  const long done = done_.fetch_add(n) + n;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(draw_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || finished_) return;  // Another thread is drawing; skip this one.
  if (std::chrono::duration<double>(now - last_draw_).count() < kRedrawInterval) return;
  last_draw_ = now;
  Draw(done, false);
}

void Progress::Finish() {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(draw_mutex_);
  if (finished_) return;
  finished_ = true;
  Draw(done_.load(), true);
}

void Progress::Draw(long done, bool final) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::string eta = "?";
  if (done > 0) eta = FormatDuration(elapsed / done * static_cast<double>(total_ - done));
  std::fprintf(stderr, "\r%s: %ld/%ld %s (%3.0f%%), %s elapsed, ETA %s   ", label_.c_str(), done,
               total_, unit_.c_str(), 100.0 * done / total_, FormatDuration(elapsed).c_str(),
               final ? "-" : eta.c_str());
  if (final) std::fputc('\n', stderr);
  std::fflush(stderr);
}

std::string FormatDuration(double seconds) {
  char buf[32];
  const long s = std::lround(std::max(0.0, seconds));
  if (s >= 3600) {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  } else if (s >= 60) {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  } else if (seconds >= 10.0) {
    std::snprintf(buf, sizeof buf, "%lds", s);
  } else {
    std::snprintf(buf, sizeof buf, "%.1fs", std::max(0.0, seconds));
  }
  return buf;
}

}  // namespace stereoloop::experiments
