#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <system_error>

#include <opencv2/imgcodecs.hpp>

#include "stereoloop/error.h"
#include "stereoloop/io.h"

namespace fs = std::filesystem;

namespace stereoloop {

namespace {
// ".name.tmp-<pid>-<random>.ext" beside the target: same folder (so rename is atomic on POSIX)
// and same extension (so cv::imwrite picks the right encoder).
fs::path TemporaryBeside(const fs::path& path) {
  static thread_local std::mt19937_64 rng(std::random_device{}());
  const std::string stem = path.stem().string();
  const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(rng() % 1000000007ULL);
  return path.parent_path() / ("." + stem + ".tmp-" + tag + path.extension().string());
}
}  // namespace

void WriteAtomically(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  const fs::path tmp = TemporaryBeside(path);
  try {
    write(tmp);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw IoError("cannot move '" + tmp.string() + "' onto '" + path.string() + "': " +
                          ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

void WriteTextAtomically(const fs::path& path, const std::string& text) {
  WriteAtomically(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw IoError("cannot write '" + path.string() + "': cannot open a file there");
    errno = 0;
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) {
      // errno of the failed write(2): ENOSPC, EFBIG (RLIMIT_FSIZE), EDQUOT, EIO.
      throw IoError("cannot write '" + path.string() + "': " +
                    (errno != 0 ? std::strerror(errno) : "the write failed (disk full?)"));
    }
  });
}

void WriteImageAtomically(const fs::path& path, const cv::Mat& image) {
  WriteAtomically(path, [&](const fs::path& tmp) {
    bool ok = false;
    try {
      ok = cv::imwrite(tmp.string(), image);
    } catch (const cv::Exception& e) {
      throw IoError("cannot write image '" + path.string() + "': " + e.what());
    }
    if (!ok) throw IoError("cannot write image '" + path.string() + "'");
  });
}

void EnsureOutputDirectory(const fs::path& dir) {
  std::error_code ec;
  if (dir.empty()) throw IoError("--out is empty; name an output folder");
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw IoError("output folder '" + dir.string() + "' exists and is not a folder");
  }
  fs::create_directories(dir, ec);
  if (ec) {
    throw IoError("cannot create output folder '" + dir.string() + "': " + ec.message());
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw IoError("output folder '" + dir.string() + "' is not writable");
  }
}

}  // namespace stereoloop
