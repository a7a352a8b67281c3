// External plugin modules: shared libraries that add matchers, metrics or scenes at run time.
//
// A module is a shared library that links stereoloop::core, registers its plugins with the
// STEREOLOOP_REGISTER_* macros and contains STEREOLOOP_PLUGIN_MODULE() once. stereoloop loads
// every *.so in the folders listed in STEREOLOOP_PLUGIN_PATH (separated by ':').
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace stereoloop {

// Bumped whenever a plugin interface changes incompatibly; modules built against another
// version are refused with a message saying so.
inline constexpr int kPluginAbiVersion = 1;
inline constexpr const char* kPluginEntrySymbol = "stereoloop_plugin_abi_version";

// Loads one module. Throws IoError when it cannot be opened, lacks the entry symbol, was built
// for another ABI version, or registered a name that already exists.
void LoadPluginModule(const std::filesystem::path& path);

// Loads every *.so (sorted by name) in each folder of `search_path` (':'-separated; empty
// entries and missing folders are errors only if `strict`). Returns the loaded paths. A module
// that is already loaded is not loaded twice.
std::vector<std::filesystem::path> LoadPluginModules(const std::string& search_path,
                                                      bool strict = true);

// LoadPluginModules(getenv("STEREOLOOP_PLUGIN_PATH")), once per process; no-op when unset.
void LoadPluginModulesFromEnvironment();

// The folder installed plugin modules live in: <folder of libstereoloop.so>/stereoloop/plugins
// (so <prefix>/lib/stereoloop/plugins after `cmake --install`, <build>/lib/stereoloop/plugins in
// a build tree). Found through dladdr on libcore itself, so it moves with the installation.
std::filesystem::path DefaultPluginFolder();

// Once per process: loads every module of DefaultPluginFolder() (a missing folder is no error),
// then LoadPluginModulesFromEnvironment(). The built-in plugins' own module
// (kBuiltinsModuleName) is skipped when the built-ins are already linked into the program (the
// stereoloop CLI and test binary link them statically), so nothing registers twice. Called by
// AdaptiveMatcher and the config reader; programs that use the registries directly call it first.
void LoadDefaultPluginModules();

// File name of the module that carries the built-in matchers, metrics, scenes and controllers.
inline constexpr const char* kBuiltinsModuleName = "stereoloop-builtins.so";

// Called by a static registrar of the built-ins; true afterwards.
void NoteBuiltinsLinked();
bool BuiltinsLinked();

}  // namespace stereoloop

#define STEREOLOOP_PLUGIN_MODULE()                                  \
  extern "C" __attribute__((visibility("default"))) int             \
  stereoloop_plugin_abi_version() {                                 \
    return ::stereoloop::kPluginAbiVersion;                         \
  }
