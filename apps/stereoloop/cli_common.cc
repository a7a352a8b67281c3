#include "cli_common.h"

#include <iostream>

namespace stereoloop::cli {

void ParseArguments(CLI::App& app, int argc, char** argv) {
  app.failure_message([](const CLI::App* failed, const CLI::Error& e) {
    return failed->get_name() + ": error: " + std::string(e.what()) + "\nRun '" +
           failed->get_name() + " --help' for the flags.\n";
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e, std::cout, std::cerr);
    throw ExitRequest{code == 0 ? kExitOk : kExitUsageError};
  }
}

void RequireValid(bool valid, const std::string& error) {
  if (!valid) throw UsageError(error);
}

}  // namespace stereoloop::cli
