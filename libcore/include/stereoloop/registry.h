// One registry per plugin kind, keyed by a stable name.
//
// Built-in plugins self-register with STEREOLOOP_REGISTER_* at static-initialisation time (the
// build links them whole-archive so the linker cannot drop them); external plugin modules (see
// plugin_module.h) register through the same macros when they are loaded.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace stereoloop {

class Matcher;
class Metric;
class SceneSource;
class Controller;

// The word used for a kind in messages ("unknown metric 'x' (known: ...)").
template <class T>
struct PluginKind;
template <>
struct PluginKind<Matcher> {
  static constexpr const char* kName = "matcher";
};
template <>
struct PluginKind<Metric> {
  static constexpr const char* kName = "metric";
};
template <>
struct PluginKind<SceneSource> {
  static constexpr const char* kName = "scene";
};
template <>
struct PluginKind<Controller> {
  static constexpr const char* kName = "controller";
};

template <class T>
class Registry {
 public:
  using Factory = std::function<std::unique_ptr<T>()>;
  struct Entry {
    std::string name;
    std::string help;    // One line.
    std::string origin;  // "built-in" or the path of the plugin module that registered it.
    Factory factory;
  };

  // The process-wide registry of this kind (defined in libcore for every kind, so built-ins,
  // the application and dlopen'ed modules all share one instance).
  static Registry& Instance();

  // Throws Error when `name` is empty or already registered.
  void Add(std::string name, std::string help, Factory factory);
  bool Has(const std::string& name) const;
  // Throws NotFound: "unknown metric 'x' (known: a, b, c)".
  std::unique_ptr<T> Create(const std::string& name) const;
  const Entry& Find(const std::string& name) const;  // Throws NotFound like Create.
  std::vector<std::string> Names() const;              // Sorted.
  std::vector<Entry> Entries() const;                  // Sorted by name.

  // The origin recorded for entries added from now on (set by the module loader).
  static void SetCurrentOrigin(std::string origin);

 private:
  Registry() = default;
  mutable std::mutex mutex_;
  std::vector<Entry> entries_;
};

using MatcherRegistry = Registry<Matcher>;
using MetricRegistry = Registry<Metric>;
using SceneRegistry = Registry<SceneSource>;
using ControllerRegistry = Registry<Controller>;

// Errors raised while static registrars ran (a duplicate name, say). Registrars cannot throw out
// of static initialisation or dlopen, so they record here; LoadPluginModules() and
// CheckRegistrations() turn them into an Error.
std::vector<std::string>& RegistrationErrors();
// Throws Error listing every recorded registration error; no-op when there is none.
void CheckRegistrations();

template <class T>
struct Registrar {
  Registrar(const char* name, const char* help, typename Registry<T>::Factory factory);
};

}  // namespace stereoloop

#define STEREOLOOP_CONCAT_INNER(a, b) a##b
#define STEREOLOOP_CONCAT(a, b) STEREOLOOP_CONCAT_INNER(a, b)

// Registers `Class` (default-constructible) as a plugin of kind `Kind` under `name`. The
// registrar's name is made unique with __COUNTER__ (not __LINE__), so that registrations on the same
// line of two files may share a translation unit (unity builds).
#define STEREOLOOP_REGISTER(Kind, Class, name, help)                                       \
  namespace {                                                                              \
  const ::stereoloop::Registrar<Kind> STEREOLOOP_CONCAT(stereoloop_registrar_, __COUNTER__)( \
      name, help, []() -> std::unique_ptr<Kind> { return std::make_unique<Class>(); });    \
  }

#define STEREOLOOP_REGISTER_MATCHER(Class, name, help) \
  STEREOLOOP_REGISTER(::stereoloop::Matcher, Class, name, help)
#define STEREOLOOP_REGISTER_METRIC(Class, name, help) \
  STEREOLOOP_REGISTER(::stereoloop::Metric, Class, name, help)
#define STEREOLOOP_REGISTER_SCENE(Class, name, help) \
  STEREOLOOP_REGISTER(::stereoloop::SceneSource, Class, name, help)
#define STEREOLOOP_REGISTER_CONTROLLER(Class, name, help) \
  STEREOLOOP_REGISTER(::stereoloop::Controller, Class, name, help)
