// stereoloop track: online adaptation over a sequence of pairs, one matcher run per frame, beside
// the open-loop baseline (the start parameters kept fixed) on the same frames. The run is the
// engine's (stereoloop/experiments/track_run.h); this binds the flags onto it.
#include <iostream>

#include "cli_common.h"
#include "commands.h"
#include "loop_options.h"
#include "run_flags.h"
#include "stereoloop/experiments/track_run.h"

namespace stereoloop::cli {

int RunTrack(int argc, char** argv) {
  TrackOptions options;
  bool no_plot = false;
  CLI::App app{
      "Adapt matcher parameters online: on each frame of a sequence the controller's "
      "point is evaluated once and its cost fed back (Start/Step). The same frames are "
      "also run with the start parameters fixed (open loop). Writes into --out: "
      "track.csv, track.png and result.json.",
      "stereoloop track"};
  AddSceneFlags(&app, &options.scene);
  AddMatcherFlags(&app, &options.matcher);
  AddLoopFlags(&app, &options.loop, LoopMode::kOnline);
  app.add_option("--schedule", options.schedule,
                 "Photometric schedule over the --scene pair, e.g. "
                 "frames=30,exposure=1:0.4,mismatch=1:1.3,step=20:1.5,noise=2,blur=0:1.5 "
                 "(default: 30 unchanged frames)");
  app.add_option("--sequence", options.sequence,
                 "Folder of pairs, one subfolder per frame (instead of --scene)");
  app.add_flag("--skip-bad-frames", options.skip_bad_frames,
               "Leave out, and report, the --sequence frames that do not load (an image missing "
               "or unreadable, views of two sizes) instead of stopping with an error");
  app.add_option("--out", options.out, "Output folder (created)");
  app.add_flag("--no-plot", no_plot, "Do not draw track.png");
  ParseArguments(app, argc, argv);
  options.plot = !no_plot;
  std::string error;
  RequireValid(options.IsValid(&error), error);
  experiments::RunTrack(std::move(options), &std::cout);
  return kExitOk;
}

}  // namespace stereoloop::cli
