#include "stereoloop/experiments/output_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <iostream>
#include <nlohmann/json.hpp>

#include "stereoloop/error.h"
#include "stereoloop/io.h"

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

std::string HostName() {
  char name[256] = {};
  if (::gethostname(name, sizeof(name) - 1) != 0) return "?";
  return name;
}

// Now in UTC, ISO 8601 to the second.
std::string NowUtc() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

// The lock file's content (at most 4 KiB: a holder's line is about 120 bytes).
std::string ReadHolder(int fd) {
  char buffer[4096];
  const ssize_t n = ::pread(fd, buffer, sizeof(buffer), 0);
  return n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : std::string();
}

// "process 123 (stereoloop tune on host, since 2026-...)" from a holder's line; empty when the
// line is empty or not one of ours.
std::string DescribeHolder(const std::string& line) {
  const auto json = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (!json.is_object() || !json.contains("pid") || !json["pid"].is_number_integer()) return "";
  auto text = [&](const char* key) {
    return json.contains(key) && json[key].is_string() ? json[key].get<std::string>()
                                                       : std::string("?");
  };
  return "process " + std::to_string(json["pid"].get<long long>()) + " (stereoloop " +
         text("command") + " on " + text("host") + ", since " + text("started") + ")";
}

}  // namespace

OutputLock::OutputLock(const fs::path& dir, const std::string& command)
    : path_(dir / kFileName) {
  // A clean release unlinks the file while holding the lock, so a process that opened it just
  // before may then lock an inode no longer in the folder: it checks that the locked file is still
  // the one at the path, and starts over when not.
  for (int attempt = 0;; ++attempt) {
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      throw IoError("cannot create the lock file '" + path_.string() + "': " +
                    std::strerror(errno));
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      const std::string holder = DescribeHolder(ReadHolder(fd_));
      ::close(fd_);
      fd_ = -1;
      if (err == EWOULDBLOCK) {
        throw IoError("output folder '" + dir.string() + "' is in use by " +
                      (holder.empty() ? std::string("another process") : holder) +
                      "; wait for it to end, or give another --out");
      }
      throw IoError("cannot lock '" + path_.string() + "': " + std::strerror(err) +
                    " (the file system may not support flock; give an --out on a local disk)");
    }
    struct stat locked {}, named {};
    if (::fstat(fd_, &locked) == 0 && ::stat(path_.c_str(), &named) == 0 &&
        locked.st_dev == named.st_dev && locked.st_ino == named.st_ino) {
      break;
    }
    ::close(fd_);
    fd_ = -1;
    if (attempt == 100) {
      throw IoError("cannot lock '" + path_.string() +
                    "': the file is replaced faster than it can be locked");
    }
  }
  const std::string earlier = ReadHolder(fd_);
  if (!earlier.empty()) {
    const std::string holder = DescribeHolder(earlier);
    note_ = "took over '" + dir.string() + "' from " +
            (holder.empty() ? std::string("an earlier run") : holder) +
            ", which ended without releasing it";
  }
  nlohmann::ordered_json line;
  line["pid"] = static_cast<long long>(::getpid());
  line["host"] = HostName();
  line["command"] = command;
  line["started"] = NowUtc();
  const std::string text = line.dump() + "\n";
  // The line is for people and for the next run's message: a failure to write it (a full disk)
  // leaves the lock itself held, which is what matters.
  if (::ftruncate(fd_, 0) == 0) {
    [[maybe_unused]] const ssize_t written = ::pwrite(fd_, text.data(), text.size(), 0);
  }
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  // Unlinked while still locked (see the constructor), so that a finished run leaves nothing
  // behind and a lock file in a folder means a run that is running or was killed.
  ::unlink(path_.c_str());
  ::close(fd_);  // Releases the flock.
}

std::unique_ptr<OutputLock> LockOutputFolder(const fs::path& dir, const std::string& command) {
  EnsureOutputDirectory(dir);
  auto lock = std::make_unique<OutputLock>(dir, command);
  if (!lock->note().empty()) std::cerr << "note: " << lock->note() << "\n";
  return lock;
}

}  // namespace stereoloop::experiments
