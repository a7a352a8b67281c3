// Online adaptation over a sequence of pairs, as `stereoloop track` runs it: one matcher run per
// frame at the controller's point (Controller::Start/Step), beside the open loop (the start
// parameters kept fixed) on the same frames; track.csv, track.png and result.json.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "stereoloop/experiments/json_output.h"
#include "stereoloop/experiments/matcher_options.h"
#include "stereoloop/experiments/scene_options.h"
#include "stereoloop/loop.h"

namespace stereoloop::experiments {

struct TrackOptions {
  SceneOptions scene;
  MatcherOptions matcher;
  LoopSpec loop;  // Online: controllers with Start/Step only.
  // --schedule TEXT: the photometric schedule that makes a sequence of the --scene pair
  // ("frames=30,exposure=1:0.4,..."); empty = PhotometricSchedule's defaults (30 unchanged frames).
  std::string schedule;
  // --sequence DIR: a folder of pairs, one subfolder per frame (instead of --scene). Frames may
  // differ in size: a frame of another size than the one before restarts the adaptation.
  std::string sequence;
  // --skip-bad-frames: a frame of --sequence that does not load (an image missing or unreadable,
  // views of two sizes) is left out and reported instead of being an error.
  bool skip_bad_frames = false;
  // --out DIR: output folder, created if missing; nothing is written outside it.
  std::string out;

  bool plot = true;      // Draw track.png (needs python3 with matplotlib).
  bool progress = true;  // Draw the progress line (terminals only).

  // Flag combinations and syntax (no file, no registry); false with the rule broken otherwise.
  bool IsValid(std::string* error) const;
};

struct TrackOutcome {
  Json result;                       // result.json's content.
  std::vector<std::string> written;  // Files written into `out`, in order.
};

// Runs the sequence. Throws UsageError for invalid options, NotFound / InvalidArgument / IoError
// for names, values and files (before the output folder is made or a matcher runs). `log`
// receives the report `stereoloop track` prints (null = none); notes and warnings go to stderr.
TrackOutcome RunTrack(TrackOptions options, std::ostream* log);

}  // namespace stereoloop::experiments
