// stereoloop: closed-loop stereo depth estimation, one binary with subcommands.
//
// Exit codes: 0 success, 1 runtime error (missing file, bad value, unknown plugin...), 2 usage
// error (malformed command line), 130 / 143 for sweep, tune, track and compare stopped by SIGINT
// / SIGTERM (what they finished is journaled; the same command resumes). Every failure prints "stereoloop: error: <message>" on stderr;
// no exception leaves main().
#include <cstring>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "stereoloop/error.h"
#include "stereoloop/experiments/stop_request.h"
#include "stereoloop/simd.h"
#include "stereoloop/plugin_module.h"
#include "stereoloop/registry.h"

namespace {

using stereoloop::cli::kCommands;

void PrintUsage(std::ostream& out) {
  out << "usage: stereoloop COMMAND [FLAGS]   (stereoloop COMMAND --help for its flags)\n\n"
         "commands:\n";
  for (const auto& c : kCommands) {
    std::string name = c.name;
    if (name.size() < 18) name.resize(18, ' ');
    out << "  " << name << c.help << "\n";
  }
  out << "\nenvironment: STEREOLOOP_PLUGIN_PATH  ':'-separated folders of plugin modules (*.so)\n"
         "             STEREOLOOP_PYTHON       interpreter for plots (default /usr/bin/python3)\n"
         "             STEREOLOOP_SIMD         baseline or avx2: caps the SIMD kernels (default: the\n"
         "                                     best this CPU has; every level gives the same results)\n"
         "exit codes:  0 ok, 1 runtime error, 2 usage error, 130/143 stopped by SIGINT/SIGTERM\n"
         "             (sweep, tune, track and compare: rerun the same command to resume)\n";
}

int Dispatch(int argc, char** argv) {
  if (argc < 2) {
    PrintUsage(std::cerr);
    return stereoloop::cli::kExitUsageError;
  }
  const std::string command = argv[1];
  if (command == "-h" || command == "--help" || command == "help") {
    PrintUsage(std::cout);
    return stereoloop::cli::kExitOk;
  }
  // Plugins register before any command runs, so every command sees the same registries.
  stereoloop::CheckRegistrations();
  stereoloop::LoadPluginModulesFromEnvironment();
  stereoloop::ActiveSimdLevel();  // A bad STEREOLOOP_SIMD is an error before any work.
  for (const auto& c : kCommands) {
    if (command != c.name) continue;
    if (c.stops_cleanly) stereoloop::experiments::InstallStopHandlers();
    return c.run(argc - 1, argv + 1);
  }
  std::vector<std::string> known;
  for (const auto& c : kCommands) known.emplace_back(c.name);
  throw stereoloop::UsageError("unknown command '" + command +
                               "' (known: " + stereoloop::Join(known) + ")");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Dispatch(argc, argv);
  } catch (const stereoloop::cli::ExitRequest& exit) {
    return exit.code;
  } catch (const stereoloop::Cancelled& e) {
    // Stopped by SIGINT / SIGTERM: the message says what a rerun resumes.
    std::cerr << "stereoloop: stopped: " << e.what() << "\n";
    return e.signal() > 0 ? 128 + e.signal() : stereoloop::cli::kExitRuntimeError;
  } catch (const stereoloop::UsageError& e) {
    std::cerr << "stereoloop: error: " << e.what() << "\n";
    return stereoloop::cli::kExitUsageError;
  } catch (const stereoloop::Error& e) {
    std::cerr << "stereoloop: error: " << e.what() << "\n";
    return stereoloop::cli::kExitRuntimeError;
  } catch (const std::exception& e) {
    // Not one of ours (an OpenCV or standard-library failure that escaped its adapter).
    std::cerr << "stereoloop: error: " << e.what() << "\n";
    return stereoloop::cli::kExitRuntimeError;
  } catch (...) {
    std::cerr << "stereoloop: error: unknown failure\n";
    return stereoloop::cli::kExitRuntimeError;
  }
}
