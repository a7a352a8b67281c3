#include "stereoloop/experiments/plot.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <system_error>

#include "stereoloop/error.h"
#include "stereoloop/io.h"
#include "stereoloop/plugin_module.h"

// Where the scripts are (compile definitions of the build; see PlotsFolder() in plot.h): the
// source tree's plots/, the build tree's library folder, and the installed scripts' folder
// relative to the installed library's.
#ifndef STEREOLOOP_SOURCE_PLOTS_DIR
#define STEREOLOOP_SOURCE_PLOTS_DIR ""
#endif
#ifndef STEREOLOOP_BUILD_LIBRARY_DIR
#define STEREOLOOP_BUILD_LIBRARY_DIR ""
#endif
#ifndef STEREOLOOP_INSTALLED_PLOTS_DIR
#define STEREOLOOP_INSTALLED_PLOTS_DIR "../share/stereoloop/plots"
#endif

extern char** environ;

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

struct ChildResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together.
};

// Runs argv[0] (searched on PATH) with MPLBACKEND=Agg added to the environment.
ChildResult RunChild(const std::vector<std::string>& args) {
  std::vector<std::string> env_text;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, "MPLBACKEND=", 11) != 0) env_text.emplace_back(*e);
  }
  env_text.emplace_back("MPLBACKEND=Agg");
  std::vector<char*> envp, argv;
  for (auto& s : env_text) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<std::string> args_copy = args;
  for (auto& s : args_copy) argv.push_back(s.data());
  argv.push_back(nullptr);

  int fds[2];
  if (::pipe(fds) != 0) throw std::system_error(errno, std::generic_category(), "pipe");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[1]);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  ChildResult result;
  if (rc != 0) {
    ::close(fds[0]);
    result.output = std::strerror(rc);
    result.exit_code = 127;
    return result;
  }
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0 || (n < 0 && errno == EINTR)) {
    if (n > 0) result.output.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

std::string LastLines(const std::string& text, int lines) {
  std::size_t pos = text.size();
  while (pos > 0 && (text[pos - 1] == '\n' || text[pos - 1] == ' ')) --pos;
  const std::string trimmed = text.substr(0, pos);
  for (int i = 0; i < lines && pos != std::string::npos && pos > 0; ++i) {
    pos = trimmed.rfind('\n', pos - 1);
  }
  return pos == std::string::npos || pos == 0 ? trimmed : trimmed.substr(pos + 1);
}

// The shortest text that reads back as `value` (the scripts parse it with float()).
std::string Number(double value) {
  char buf[32];
  const auto end = std::to_chars(buf, buf + sizeof buf, value).ptr;
  return std::string(buf, end);
}

bool IsDirectory(const fs::path& path) {
  std::error_code ec;
  return !path.empty() && fs::is_directory(path, ec);
}

}  // namespace

std::string PythonInterpreter() {
  if (const char* env = std::getenv("STEREOLOOP_PYTHON"); env != nullptr && *env != '\0') {
    return env;
  }
  std::error_code ec;
  if (fs::exists("/usr/bin/python3", ec)) return "/usr/bin/python3";
  return "python3";
}

std::filesystem::path PlotsFolder() {
  if (const char* env = std::getenv("STEREOLOOP_PLOTS"); env != nullptr && *env != '\0') {
    return env;
  }
  // DefaultPluginFolder() is <folder of libstereoloop.so>/stereoloop/plugins.
  const fs::path library_folder = DefaultPluginFolder().parent_path().parent_path();
  std::error_code ec;
  const fs::path source(STEREOLOOP_SOURCE_PLOTS_DIR), build(STEREOLOOP_BUILD_LIBRARY_DIR);
  if (IsDirectory(source) && IsDirectory(build) && !library_folder.empty() &&
      fs::equivalent(library_folder, build, ec)) {
    return source;
  }
  if (library_folder.empty()) return {};
  return (library_folder / STEREOLOOP_INSTALLED_PLOTS_DIR).lexically_normal();
}

std::vector<std::string> PlotNames() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(PlotsFolder(), ec)) {
    const fs::path& p = entry.path();
    const std::string stem = p.stem().string();
    if (p.extension() == ".py" && !stem.empty() && stem[0] != '_') names.push_back(stem);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string RunPlot(const std::string& name, const fs::path& input, const fs::path& png,
                    const std::vector<std::string>& args) {
  const fs::path folder = PlotsFolder();
  const fs::path script = folder / (name + ".py");
  std::error_code ec;
  if (folder.empty() || !fs::is_regular_file(script, ec)) {
    return "there is no plotting script '" + script.string() +
           "' (set STEREOLOOP_PLOTS to the folder of stereoloop's plots/)";
  }
  const std::string python = PythonInterpreter();
  std::string failure;
  try {
    WriteAtomically(png, [&](const fs::path& tmp) {
      std::vector<std::string> command = {python, "-B", script.string()};
      command.insert(command.end(), args.begin(), args.end());
      command.insert(command.end(), {"--", input.string(), tmp.string()});
      const ChildResult r = RunChild(command);
      if (r.exit_code == 0) {
        if (!fs::exists(tmp, ec)) failure = python + " ran but wrote no plot";
      } else if (r.exit_code == 127) {
        failure = "cannot run '" + python + "' (" + LastLines(r.output, 1) +
                  "); install python3 or set STEREOLOOP_PYTHON";
      } else if (r.exit_code == 3) {
        failure = "matplotlib is not installed for '" + python +
                  "' (Debian: apt install python3-matplotlib; or set STEREOLOOP_PYTHON)";
      } else {
        failure = "the plotting script failed under '" + python + "': " + LastLines(r.output, 3);
      }
      if (!failure.empty()) throw IoError(failure);
    });
  } catch (const std::exception& e) {
    if (failure.empty()) failure = e.what();
  }
  return failure;
}

std::string PlotSweep(const SweepPlotRequest& request) {
  std::vector<std::string> args = {"--actuators=" + std::to_string(request.actuator_count),
                                   "--title=" + request.title};
  for (const auto& m : request.metrics) {
    args.insert(args.end(), {"--metric", m.name, m.unit,
                             m.direction == Direction::kMaximize ? "maximize" : "minimize"});
  }
  return RunPlot("sweep", request.csv, request.png, args);
}

std::string PlotConvergence(const ConvergencePlotRequest& request) {
  return RunPlot(
      "convergence", request.csv, request.png,
      {"--title=" + request.title, "--degenerate-cost=" + Number(request.degenerate_cost)});
}

std::string PlotTrack(const TrackPlotRequest& request) {
  std::vector<std::string> args = {"--title=" + request.title,
                                   "--degenerate-cost=" + Number(request.degenerate_cost)};
  for (const auto& a : request.actuators) args.push_back("--actuator=" + a);
  if (!request.gt_metric.empty()) args.push_back("--gt-metric=" + request.gt_metric);
  return RunPlot("track", request.csv, request.png, args);
}

}  // namespace stereoloop::experiments
