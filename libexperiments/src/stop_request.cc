#include "stereoloop/experiments/stop_request.h"

#include <unistd.h>

#include <csignal>
#include <mutex>

#include "stereoloop/error.h"

namespace stereoloop::experiments {

namespace {

// Lock-free atomics: the only state a signal handler may touch.
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free);

extern "C" void OnStopSignal(int signal) {
  g_signal.store(signal);
  g_stop.store(true);
  // write(2) is async-signal-safe; iostreams are not.
  static const char kMessage[] =
      "\nstereoloop: stopping after the evaluations in progress (the same signal again stops at "
      "once)\n";
  [[maybe_unused]] const ssize_t n = ::write(STDERR_FILENO, kMessage, sizeof(kMessage) - 1);
  // SA_RESETHAND has put the default action back: the second signal ends the process.
}

}  // namespace

void InstallStopHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    struct sigaction action {};
    action.sa_handler = OnStopSignal;
    sigemptyset(&action.sa_mask);
    // SA_RESTART: a read(2) or write(2) interrupted by the signal resumes rather than failing
    // with EINTR in code that does not expect it; SA_RESETHAND: see OnStopSignal.
    action.sa_flags = SA_RESTART | SA_RESETHAND;
    // A SIGINT the process was started to ignore (a background job of a non-interactive shell,
    // `nohup`-like wrappers) stays ignored, as the shell meant.
    struct sigaction before {};
    if (::sigaction(SIGINT, nullptr, &before) == 0 && before.sa_handler != SIG_IGN) {
      ::sigaction(SIGINT, &action, nullptr);
    }
    ::sigaction(SIGTERM, &action, nullptr);
  });
}

const std::atomic<bool>& StopFlag() { return g_stop; }
bool StopRequested() { return g_stop.load(); }
int StopSignal() { return g_signal.load(); }

std::string StopCause() {
  switch (StopSignal()) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case 0: return "a stop request";
    default: return "signal " + std::to_string(StopSignal());
  }
}

void RequestStop(int signal) {
  g_signal.store(signal);
  g_stop.store(true);
}

void ClearStopRequest() {
  g_stop.store(false);
  g_signal.store(0);
}

void ThrowIfStopRequested(const std::string& what, const std::string& resume) {
  if (!StopRequested()) return;
  throw Cancelled(what + " stopped by " + StopCause() + (resume.empty() ? "" : "; " + resume),
                  StopSignal());
}

}  // namespace stereoloop::experiments
