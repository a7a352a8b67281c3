// The entry point of stereoloop-builtins.so: the built-in plugins as a loadable module, installed
// in <libdir>/stereoloop/plugins, where LoadDefaultPluginModules() finds it. Programs that link
// only stereoloop::core get the built-in matchers, metrics, scenes and controllers from it.
#include "stereoloop/plugin_module.h"

STEREOLOOP_PLUGIN_MODULE()
