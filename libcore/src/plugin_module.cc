#include "stereoloop/plugin_module.h"

#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <mutex>
#include <set>
#include <system_error>

#include "stereoloop/error.h"
#include "stereoloop/matcher.h"
#include "stereoloop/metric.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace fs = std::filesystem;

namespace stereoloop {

namespace {

std::mutex& LoaderMutex() {
  static std::mutex m;
  return m;
}

std::set<fs::path>& LoadedModules() {
  static std::set<fs::path> loaded;
  return loaded;
}

void SetOrigin(const std::string& origin) {
  // The origin is shared by all kinds; setting it through one registry sets it for all.
  MatcherRegistry::SetCurrentOrigin(origin);
}

}  // namespace

void LoadPluginModule(const fs::path& path) {
  std::lock_guard<std::mutex> lock(LoaderMutex());
  std::error_code ec;
  const fs::path canonical = fs::weakly_canonical(path, ec);
  const fs::path key = ec ? path : canonical;
  if (LoadedModules().count(key)) return;
  if (!fs::is_regular_file(key)) {
    throw IoError("plugin module '" + path.string() + "' does not exist or is not a file");
  }

  // The registrars run inside dlopen and record their origin and any error.
  SetOrigin(key.string());
  RegistrationErrors().clear();
  void* handle = dlopen(key.c_str(), RTLD_NOW | RTLD_LOCAL);
  SetOrigin("built-in");
  if (handle == nullptr) {
    const char* why = dlerror();
    throw IoError("cannot load plugin module '" + key.string() + "': " + (why ? why : "?"));
  }
  using AbiFn = int (*)();
  auto abi = reinterpret_cast<AbiFn>(dlsym(handle, kPluginEntrySymbol));
  if (abi == nullptr) {
    // Nothing it registered can be trusted to stay valid once we unload it, so keep it loaded
    // and refuse it loudly instead.
    throw IoError("'" + key.string() + "' is not a stereoloop plugin module: it lacks the entry "
                  "symbol " + kPluginEntrySymbol + " (add STEREOLOOP_PLUGIN_MODULE() to one of "
                  "its sources)");
  }
  if (abi() != kPluginAbiVersion) {
    throw IoError("plugin module '" + key.string() + "' was built for plugin ABI " +
                  std::to_string(abi()) + " but this stereoloop has ABI " +
                  std::to_string(kPluginAbiVersion) + "; rebuild it against this version");
  }
  LoadedModules().insert(key);
  try {
    CheckRegistrations();
  } catch (const Error& e) {
    throw IoError("plugin module '" + key.string() + "': " + e.what());
  }
}

std::vector<fs::path> LoadPluginModules(const std::string& search_path, bool strict) {
  std::vector<fs::path> loaded;
  std::size_t start = 0;
  while (start <= search_path.size()) {
    const std::size_t end = std::min(search_path.find(':', start), search_path.size());
    const std::string folder = search_path.substr(start, end - start);
    start = end + 1;
    if (folder.empty()) continue;
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) {
      if (strict) {
        throw IoError("STEREOLOOP_PLUGIN_PATH names '" + folder +
                      "', which is not a folder; fix or remove that entry");
      }
      continue;
    }
    std::vector<fs::path> modules;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
      if (entry.is_regular_file() && entry.path().extension() == ".so") {
        modules.push_back(entry.path());
      }
    }
    std::sort(modules.begin(), modules.end());
    for (const auto& m : modules) {
      LoadPluginModule(m);
      loaded.push_back(m);
    }
  }
  return loaded;
}

namespace {

std::atomic<bool>& BuiltinsFlag() {
  static std::atomic<bool> linked{false};
  return linked;
}

}  // namespace

void NoteBuiltinsLinked() { BuiltinsFlag() = true; }
bool BuiltinsLinked() { return BuiltinsFlag(); }

fs::path DefaultPluginFolder() {
  Dl_info info;
  // Any function of libcore locates the library file it lives in.
  if (dladdr(reinterpret_cast<void*>(&DefaultPluginFolder), &info) == 0 ||
      info.dli_fname == nullptr) {
    return {};
  }
  std::error_code ec;
  fs::path library = fs::weakly_canonical(fs::path(info.dli_fname), ec);
  if (ec) library = fs::path(info.dli_fname);
  return library.parent_path() / "stereoloop" / "plugins";
}

void LoadDefaultPluginModules() {
  static std::once_flag once;
  std::call_once(once, [] {
    const fs::path folder = DefaultPluginFolder();
    std::error_code ec;
    if (!folder.empty() && fs::is_directory(folder, ec)) {
      std::vector<fs::path> modules;
      for (const auto& entry : fs::directory_iterator(folder, ec)) {
        if (!entry.is_regular_file() || entry.path().extension() != ".so") continue;
        if (entry.path().filename() == kBuiltinsModuleName && BuiltinsLinked()) continue;
        modules.push_back(entry.path());
      }
      std::sort(modules.begin(), modules.end());
      for (const auto& m : modules) LoadPluginModule(m);
    }
  });
  LoadPluginModulesFromEnvironment();
}

void LoadPluginModulesFromEnvironment() {
  static std::once_flag once;
  std::call_once(once, [] {
    const char* path = std::getenv("STEREOLOOP_PLUGIN_PATH");
    if (path != nullptr && *path != '\0') LoadPluginModules(path, /*strict=*/true);
  });
}

}  // namespace stereoloop
