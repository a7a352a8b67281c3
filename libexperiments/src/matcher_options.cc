#include "stereoloop/experiments/matcher_options.h"

#include <cmath>
#include <iostream>

#include "stereoloop/error.h"
#include "stereoloop/text.h"
#include "stereoloop/experiments/parameter_config.h"
#include "stereoloop/error.h"
#include "stereoloop/registry.h"

namespace stereoloop::experiments {

bool MatcherOptions::IsValid(std::string* error) const {
  std::string why;
  if (matcher.empty() && config.empty()) {
    why = "no matcher: give --matcher NAME (see 'stereoloop plugins') or a --config that names one";
  }
  for (const auto& s : set) {
    if (!why.empty()) break;
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == s.size()) {
      why = "--set '" + s + "': expected NAME=VALUE, e.g. --set blockSize=21";
    }
  }
  if (why.empty()) return true;
  if (error) *error = why;
  return false;
}

ConfiguredMatcher ConfigureMatcher(const MatcherOptions& options) {
  std::optional<ParameterConfig> config;
  if (!options.config.empty()) config = ReadParameterConfig(options.config, options.matcher);

  ConfiguredMatcher out;
  out.name = options.matcher;
  if (out.name.empty()) {
    if (!config || config->matcher.empty()) {
      throw UsageError("--config '" + options.config +
                       "' names no matcher; add 'matcher: NAME' to it or give --matcher");
    }
    out.name = config->matcher;
  } else if (config && !config->matcher.empty() && config->matcher != out.name) {
    std::cerr << "note: --config '" << options.config << "' was written for " << config->matcher
              << "; applying its keys to " << out.name << "\n";
  }
  out.matcher = MatcherRegistry::Instance().Create(out.name);
  const ParameterSpec& spec = out.matcher->Spec();
  out.parameters = spec.Defaults();
  for (const auto& assignment : options.preset_set) {
    const auto [name, value] = ParseAssignment(spec, assignment);
    out.parameters[name] = value;
  }
  if (config) ApplyParameterConfig(*config, out.name, spec, &out.parameters);
  for (const auto& assignment : options.set) {
    const auto [name, value] = ParseAssignment(spec, assignment);
    out.parameters[name] = value;
  }
  for (const auto& [name, value] : options.parameters) {
    spec.Get(name);  // NotFound listing the parameters.
    out.parameters[name] = value;
  }
  return out;
}

void CheckDomains(const ParameterSpec& spec, const ParameterSet& values) {
  for (const auto& [name, value] : values) {
    const Parameter& p = spec.Get(name);
    if (!p.Accepts(value)) {
      throw InvalidArgument(name + " = " + p.Format(value) + ": " + p.DescribeDomain());
    }
  }
}

void WarnIfSearchRangeTooSmall(const StereoPair& pair, const ParameterSpec& spec,
                               const ParameterSet& values) {
  if (!pair.max_disparity_hint || !spec.Find("minDisparity") || !spec.Find("numDisparities")) {
    return;
  }
  const double min_d = values.at("minDisparity");
  const double num = values.at("numDisparities");
  const double covered = min_d + num - 1.0;
  const double needed = *pair.max_disparity_hint;
  if (needed <= covered) return;
  // Smallest multiple of 16 with min_d + N - 1 >= needed.
  const long suggestion = 16L * static_cast<long>(std::ceil((needed - min_d + 1.0) / 16.0));
  std::cerr << "warning: scene '" << pair.name << "' needs disparities up to " << needed
            << " px but the search covers " << min_d << ".." << covered
            << " px; try --set numDisparities=" << suggestion << "\n";
}

}  // namespace stereoloop::experiments
