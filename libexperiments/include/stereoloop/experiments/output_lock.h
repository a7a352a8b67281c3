// An exclusive lock on a run's output folder, so that two runs never interleave their journals
// and results in one --out.
//
// The lock is flock(2) on DIR/.stereoloop.lock, held from the start of the run to its end and
// removed at the end. The file says who holds it (one JSON line: pid, host, command, start
// time), so that a second run can name the holder. The kernel releases a flock when its holder
// dies however it dies (SIGKILL included), so a lock is never stale in the kernel's sense; what a
// killed run does leave is the file with its line. A run that finds such a file under a lock it
// could take says it took the folder over (note()). flock works on local file systems and on NFS (Linux emulates it
// with fcntl byte-range locks there); on a file system without locks, Acquire fails with the
// kernel's reason rather than running unlocked.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

namespace stereoloop::experiments {

class OutputLock {
 public:
  // The name of the lock file inside the output folder.
  static constexpr const char* kFileName = ".stereoloop.lock";

  // Takes the lock of `dir` (an existing folder) for a run of `command` ("sweep", "tune"...). Does
  // not wait: when another process holds it, throws IoError "output folder 'DIR' is in use by
  // process PID (stereoloop COMMAND on HOST, since TIME); wait for it to end, or give another
  // --out". Throws IoError when the lock file cannot be created or locked.
  OutputLock(const std::filesystem::path& dir, const std::string& command);
  // Removes the lock file and releases the lock.
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

  // "took over DIR from process PID (stereoloop COMMAND, since TIME), which ended without
  // releasing it" when an earlier holder was killed; empty otherwise.
  const std::string& note() const { return note_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::string note_;
};

// What every run does before it writes into its --out: creates `dir` (EnsureOutputDirectory),
// locks it for `command`, and says on stderr ("note: took over ...") when a killed run had left it
// locked. Throws as EnsureOutputDirectory and OutputLock do.
std::unique_ptr<OutputLock> LockOutputFolder(const std::filesystem::path& dir,
                                             const std::string& command);

}  // namespace stereoloop::experiments
