// The matcher flags shared by subcommands: which matcher, and its parameters.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "stereoloop/matcher.h"
#include "stereoloop/parameter.h"
#include "stereoloop/stereo_pair.h"

namespace stereoloop::experiments {

struct MatcherOptions {
  // --matcher: registered matcher name (see `stereoloop plugins`); may come from --config.
  std::string matcher;
  // --config: a stereoloop config file (stereoloop/config.h) or an OpenCV FileStorage file; its
  // parameters apply over the matcher's defaults (and its loop and scene keys under the flags,
  // see parameter_config.h).
  std::string config;
  // --set NAME=VALUE, repeatable, applied after --config in order (a later one wins).
  std::vector<std::string> set;
  // A --preset's NAME=VALUE values (Preset::set), applied over the defaults, before --config.
  std::vector<std::string> preset_set;
  // Values given in code (the Python module's parameters), applied last.
  ParameterSet parameters;

  // Checks that a matcher can be named and that every --set has the form NAME=VALUE.
  bool IsValid(std::string* error) const;
};

struct ConfiguredMatcher {
  std::string name;
  std::unique_ptr<Matcher> matcher;
  ParameterSet parameters;  // Complete: defaults, then the preset's, --config, then --set.
};

// Creates the matcher and resolves its parameters (NotFound for an unknown matcher or parameter
// name, listing the known ones; InvalidArgument for a bad value). Does not check the values'
// domains or the rules between them: callers validate what they will compute.
ConfiguredMatcher ConfigureMatcher(const MatcherOptions& options);

// Throws InvalidArgument naming the first parameter outside its own domain.
void CheckDomains(const ParameterSpec& spec, const ParameterSet& values);

// Warns on stderr when the scene needs more disparities than minDisparity..minDisparity +
// numDisparities - 1 covers (only for matchers that have those parameters).
void WarnIfSearchRangeTooSmall(const StereoPair& pair, const ParameterSpec& spec,
                               const ParameterSet& values);

}  // namespace stereoloop::experiments
