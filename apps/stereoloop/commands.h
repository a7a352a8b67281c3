// The subcommands of the stereoloop binary. Each RunX parses its own flags (argv[0] is the
// subcommand's name), checks them with its Options' IsValid before any work, and returns the exit
// code; failures are thrown (see cli_common.h) and mapped to exit codes by main().
#pragma once

namespace stereoloop::cli {

int RunPlugins(int argc, char** argv);
int RunMatch(int argc, char** argv);
int RunSweep(int argc, char** argv);
int RunTune(int argc, char** argv);
int RunTrack(int argc, char** argv);
int RunCompare(int argc, char** argv);
int RunTrainConfidence(int argc, char** argv);

struct Command {
  const char* name;
  const char* help;  // One line.
  int (*run)(int argc, char** argv);
  // SIGINT and SIGTERM stop it cleanly (experiments/stop_request.h): it journals what it finished
  // and exits with 130 / 143. The other commands keep the default action (they end at once).
  bool stops_cleanly = false;
};

// The table main() dispatches on, in the order `stereoloop --help` lists them.
inline constexpr Command kCommands[] = {
    {"plugins", "List the registered matchers, metrics, scene sources and controllers", RunPlugins},
    {"match", "Run one matcher on one scene; write disparity, point cloud and metrics", RunMatch},
    {"sweep", "Evaluate metrics over a grid of parameter values (in parallel)", RunSweep, true},
    {"tune", "Tune matcher parameters in closed loop on one scene; export the best", RunTune, true},
    {"track", "Adapt matcher parameters online, frame by frame, over a sequence", RunTrack, true},
    {"compare", "Run an experiment file's matrix against defaults and a GT oracle", RunCompare, true},
    {"train-confidence", "Train a learned confidence model from scenes with ground truth",
     RunTrainConfidence},
};

}  // namespace stereoloop::cli
