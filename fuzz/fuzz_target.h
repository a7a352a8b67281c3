// Fuzz targets: every parser and loader stereoloop owns, as a function of one input.
//
// A target feeds its input to the project's own code (PFM decoder, calibration parsers, the
// dataset scene loaders, the config and experiment files, the command-line value parsers,
// OpenCV-YAML import). A rejection is a stereoloop::Error with a message, the documented way to
// refuse bad input; anything else leaving the target (a crash, a sanitizer report, a foreign
// exception such as yaml-cpp's or std::out_of_range) is a bug. The same functions run under
// libFuzzer (fuzz_main.cc, built by scripts/fuzz with clang) and, for every generated seed and
// every saved regression input in fuzz/regressions/<target>/, in the normal test suite
// (tests/fuzz_regression_test.cc).
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace stereoloop::fuzz {

// An input the project writes itself, to start the fuzzer from something that parses.
struct Seed {
  std::string name;   // File name in the corpus folder.
  std::string bytes;
  bool valid = true;  // Parses without error (a test checks it); false: a known rejection.
};

struct Target {
  const char* name;  // Corpus folder and executable suffix: stereoloop_fuzz_<name>.
  const char* what;  // One line for scripts/fuzz --list.
  void (*run)(std::string_view input);  // Throws stereoloop::Error for a rejected input.
  std::vector<Seed> (*seeds)();
};

// Every target, in a fixed order.
std::span<const Target> Targets();
// nullptr when no target has that name.
const Target* FindTarget(std::string_view name);

// Runs `target` on `input`. Returns "" when the input was accepted or rejected with a
// stereoloop::Error, else what escaped ("std::out_of_range: stoi"). `rejection`, when given,
// receives the Error's message.
std::string RunGuarded(const Target& target, std::string_view input,
                       std::string* rejection = nullptr);

// Makes the registries complete (built-in plugins). Call once before the first input.
void Initialize();

// ---- the targets (one file each) ---------------------------------------------------------------
void FuzzPfm(std::string_view input);
std::vector<Seed> PfmSeeds();
void FuzzCalibration(std::string_view input);
std::vector<Seed> CalibrationSeeds();
void FuzzSceneFolder(std::string_view input);
std::vector<Seed> SceneFolderSeeds();
void FuzzConfig(std::string_view input);
std::vector<Seed> ConfigSeeds();
void FuzzExperiment(std::string_view input);
std::vector<Seed> ExperimentSeeds();
void FuzzCliValue(std::string_view input);
std::vector<Seed> CliValueSeeds();
void FuzzOpenCvYaml(std::string_view input);
std::vector<Seed> OpenCvYamlSeeds();
void FuzzConfidenceModel(std::string_view input);
std::vector<Seed> ConfidenceModelSeeds();

}  // namespace stereoloop::fuzz
