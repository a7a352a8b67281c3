// Pieces every subcommand shares: the usage-error type, argument parsing, small text helpers.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "stereoloop/error.h"
#include "stereoloop/text.h"

namespace stereoloop::experiments {}

namespace stereoloop::cli {

// The CLI is a face over the engine: its names are used here unqualified.
using namespace stereoloop::experiments;

// Exit codes of the stereoloop binary.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntimeError = 1;  // The work failed (missing file, bad value, ...).
inline constexpr int kExitUsageError = 2;    // The command line itself is malformed.

// Thrown by ParseArguments after CLI11 has printed help (code 0) or its own parse error (code 2):
// the process should end with `code` and print nothing more.
struct ExitRequest {
  int code = 0;
};

// Parses argv (argv[0] is the subcommand's name) into the flags bound on `app`, whose name is
// "stereoloop COMMAND" (it appears in help and error messages).
void ParseArguments(CLI::App& app, int argc, char** argv);

// Throws UsageError(error) when `valid` is false; the COLMAP-style IsValid gate before any work.
void RequireValid(bool valid, const std::string& error);
// The same for an options struct: throws UsageError(message) when options.IsValid(&message) is
// false.
template <typename Options>
void RequireValid(const Options& options) {
  std::string error;
  RequireValid(options.IsValid(&error), error);
}

}  // namespace stereoloop::cli
