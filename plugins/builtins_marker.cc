// Tells libcore that the built-in plugins are linked into this program (whole-archive), so that
// LoadDefaultPluginModules() does not load their module a second time.
#include "stereoloop/plugin_module.h"

namespace {

const bool kMarked = [] {
  stereoloop::NoteBuiltinsLinked();
  return true;
}();

}  // namespace
