#include <fstream>
#include <sstream>
#include <system_error>

#include "stereoloop/error.h"
#include "stereoloop/io.h"

namespace fs = std::filesystem;

namespace stereoloop {

std::string ReadTextFile(const fs::path& path, const std::string& role) {
  const std::string what = "cannot read " + (role.empty() ? "" : role + " ") + "'" +
                           path.string() + "': ";
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw IoError(what + "no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(what + "cannot open it");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace stereoloop
