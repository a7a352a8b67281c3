// SIGINT and SIGTERM as a request to stop a run cleanly.
//
// Once InstallStopHandlers() ran (the CLI does, first thing), the first SIGINT or SIGTERM sets a
// flag and nothing else: the runs (sweep, tune, track, compare) hand the flag to their plants,
// which finish the measurements in flight, record them in the journal and then throw Cancelled
// instead of starting another. The run writes no result file, says what a rerun resumes and
// the CLI exits with 128 + the signal (130 for SIGINT, 143 for SIGTERM). The handler then falls
// back to the default action, so a second signal stops the process at once: the journals are
// still whole, since each record is one write(2).
//
// Without InstallStopHandlers (the Python module, a robot's own process) the flag is never set by
// a signal; RequestStop() sets it from code.
#pragma once

#include <atomic>
#include <string>

namespace stereoloop::experiments {

// Installs the handlers of SIGINT and SIGTERM (idempotent).
void InstallStopHandlers();

// The flag plants watch (MatcherPlant::set_stop_flag); true once a stop was requested.
const std::atomic<bool>& StopFlag();
bool StopRequested();
// The signal that asked (SIGINT, SIGTERM), or 0 for RequestStop() or no request.
int StopSignal();
// "SIGINT", "SIGTERM", or "a stop request".
std::string StopCause();

// Requests a stop as a signal would (`signal` 0: from code); ClearStopRequest undoes it (tests,
// and an embedding process that runs again after a stop).
void RequestStop(int signal = 0);
void ClearStopRequest();

// Throws Cancelled "<what> stopped by SIGINT; <resume>" when a stop was requested.
void ThrowIfStopRequested(const std::string& what, const std::string& resume);

}  // namespace stereoloop::experiments
