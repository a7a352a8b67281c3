// stereoloop_fuzz_seeds DIR: writes every target's generated seeds to DIR/<target>/<name>, the
// starting corpus of scripts/fuzz. `--list` prints the targets, one "NAME  WHAT" line each.
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "fuzz_target.h"
#include "stereoloop/error.h"

int main(int argc, char** argv) {
  namespace fz = stereoloop::fuzz;
  if (argc == 2 && std::strcmp(argv[1], "--list") == 0) {
    for (const auto& t : fz::Targets()) std::cout << t.name << "\t" << t.what << "\n";
    return 0;
  }
  if (argc != 2 || argv[1][0] == '-') {
    std::cerr << "usage: stereoloop_fuzz_seeds DIR | --list\n";
    return 2;
  }
  try {
    fz::Initialize();
    const std::filesystem::path root = argv[1];
    std::size_t count = 0;
    for (const auto& t : fz::Targets()) {
      const auto folder = root / t.name;
      std::filesystem::create_directories(folder);
      for (const auto& seed : t.seeds()) {
        std::ofstream out(folder / seed.name, std::ios::binary);
        out.write(seed.bytes.data(), static_cast<std::streamsize>(seed.bytes.size()));
        if (!out) throw stereoloop::IoError("cannot write '" + (folder / seed.name).string() + "'");
        ++count;
      }
    }
    std::cout << "wrote " << count << " seeds for " << fz::Targets().size() << " targets to "
              << root.string() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "stereoloop_fuzz_seeds: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
