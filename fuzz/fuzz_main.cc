// libFuzzer entry point: one binary for every target, chosen by $STEREOLOOP_FUZZ_TARGET
// (scripts/fuzz sets it). An input that lets anything but a stereoloop::Error escape aborts with
// what escaped, so that libFuzzer saves it as a crash.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "fuzz_target.h"

namespace {
const stereoloop::fuzz::Target* target = nullptr;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* name = std::getenv("STEREOLOOP_FUZZ_TARGET");
  target = name ? stereoloop::fuzz::FindTarget(name) : nullptr;
  if (!target) {
    std::string known;
    for (const auto& t : stereoloop::fuzz::Targets()) known += std::string(" ") + t.name;
    std::fprintf(stderr,
                 "stereoloop fuzz: set STEREOLOOP_FUZZ_TARGET to one of:%s (got '%s'); "
                 "scripts/fuzz does this\n",
                 known.c_str(), name ? name : "");
    std::exit(2);
  }
  stereoloop::fuzz::Initialize();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string escaped = stereoloop::fuzz::RunGuarded(
      *target, std::string_view(reinterpret_cast<const char*>(data), size));
  if (!escaped.empty()) {
    std::fprintf(stderr, "stereoloop fuzz [%s]: not a stereoloop::Error: %s\n", target->name,
                 escaped.c_str());
    std::abort();
  }
  return 0;
}
