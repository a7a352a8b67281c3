#include "stereoloop/experiments/plot.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <system_error>

#include <nlohmann/json.hpp>

#include "stereoloop/metric_selection.h"
#include "stereoloop/error.h"
#include "stereoloop/io.h"

extern char** environ;

namespace fs = std::filesystem;

namespace stereoloop::experiments {

namespace {

// What every plotting script starts with, prepended by RunPlotScript: the imports (exit 3 when
// matplotlib cannot be imported), the arguments (CSV path, PNG path, spec JSON) and number(),
// which reads an empty or non-numeric cell (an undefined metric) as NaN.
constexpr const char* kPlotPreamble = R"PY(
import csv, json, math, sys
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as error:
    sys.stderr.write("matplotlib is not available: %s\n" % error)
    sys.exit(3)

csv_path, png_path, spec = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])

def number(text):
    try:
        return float(text)
    except ValueError:
        return math.nan
)PY";

// argv: CSV path, PNG path, JSON {"actuators": n, "metrics": [{name, unit, direction}], "title"}.
constexpr const char* kSweepPlotScript = R"PY(
n_act = spec["actuators"]
with open(csv_path, newline="") as f:
    table = list(csv.reader(f))
header, rows = table[0], table[1:]

x_name, others = header[0], header[1:n_act]
groups = {}
for row in rows:
    groups.setdefault(tuple(row[1:n_act]), []).append(row)
keys = sorted(groups, key=lambda k: [number(v) for v in k])

metrics = [m for m in spec["metrics"] if m["name"] in header]
if not metrics:
    sys.stderr.write("no metric column to plot\n")
    sys.exit(4)
cols = min(3, len(metrics))
nrows = (len(metrics) + cols - 1) // cols
fig, axes = plt.subplots(nrows, cols, figsize=(4.8 * cols, 3.6 * nrows), squeeze=False)
for i, m in enumerate(metrics):
    ax = axes[i // cols][i % cols]
    j = header.index(m["name"])
    for key in keys:
        pts = sorted((number(r[0]), number(r[j])) for r in groups[key])
        label = ", ".join("%s=%s" % kv for kv in zip(others, key)) or None
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", markersize=3, label=label)
    finite = [(number(r[0]), number(r[j])) for r in rows if math.isfinite(number(r[j]))]
    if finite:
        pick = max if m["direction"] == "maximize" else min
        bx, by = pick(finite, key=lambda p: p[1])
        ax.plot([bx], [by], marker="*", color="black", markersize=11, linestyle="none",
                label="best")
    better = "higher" if m["direction"] == "maximize" else "lower"
    unit = " [%s]" % m["unit"] if m["unit"] else ""
    ax.set_title(m["name"], fontsize=10)
    ax.set_xlabel(x_name)
    ax.set_ylabel("%s%s (%s is better)" % (m["name"], unit, better), fontsize=8)
    ax.grid(alpha=0.3)
    if len(keys) <= 10:
        ax.legend(fontsize=7)
for k in range(len(metrics), nrows * cols):
    axes[k // cols][k % cols].axis("off")
fig.suptitle(spec["title"], fontsize=11)
fig.tight_layout()
fig.savefig(png_path, dpi=110)
)PY";

// argv: trace.csv, PNG path, JSON {"title", "degenerate_cost"}. Cost and best cost so far against
// the evaluation index; degenerate costs sit on a band at the top so they do not squash the axis.
constexpr const char* kConvergencePlotScript = R"PY(
with open(csv_path, newline="") as f:
    rows = list(csv.DictReader(f))
if not rows:
    sys.stderr.write("the trace is empty\n")
    sys.exit(4)
bad = 0.5 * spec["degenerate_cost"]
idx = [int(r["index"]) for r in rows]
cost = [float(r["cost"]) for r in rows]
cached = [r["cached"] == "1" for r in rows]
regular = [c for c in cost if c < bad]
lo, hi = (min(regular), max(regular)) if regular else (0.0, 1.0)
pad = 0.08 * (hi - lo) if hi > lo else 0.1 * max(1.0, abs(hi))
top = hi + 3 * pad
best, run = [], math.inf
for c in cost:
    run = min(run, c)
    best.append(min(run, top))
fig, ax = plt.subplots(figsize=(7.5, 4.2))
shown = [min(c, top) for c in cost]
mx = [i for i, k in zip(idx, cached) if not k]
my = [c for c, k in zip(shown, cached) if not k]
ax.plot(mx, my, "o", markersize=3.5, color="tab:blue", alpha=0.7, label="cost (measured)")
cx = [i for i, k in zip(idx, cached) if k]
cy = [c for c, k in zip(shown, cached) if k]
if cx:
    ax.plot(cx, cy, "o", markersize=3.5, mfc="none", color="tab:gray", label="cost (memo hit)")
dx = [i for i, c in zip(idx, cost) if c >= bad]
if dx:
    ax.plot(dx, [top] * len(dx), "x", color="tab:red", label="degenerate (cost %g)"
            % spec["degenerate_cost"])
ax.step(idx, best, where="post", color="black", linewidth=1.5, label="best so far")
ax.set_ylim(lo - pad, top + pad)
ax.set_xlabel("evaluation (plant call)")
ax.set_ylabel("cost (lower is better)")
ax.grid(alpha=0.3)
ax.legend(fontsize=8)
ax.set_title(spec["title"], fontsize=10)
fig.tight_layout()
fig.savefig(png_path, dpi=110)
)PY";

// argv: track.csv, PNG path, JSON {"title", "actuators", "gt_metric", "degenerate_cost"}. One
// panel per actuator, one for the cost and one for the GT metric, each closed loop (columns as
// named) against open loop (the same names prefixed fixed_), per frame.
constexpr const char* kTrackPlotScript = R"PY(
with open(csv_path, newline="") as f:
    rows = list(csv.DictReader(f))
if not rows:
    sys.stderr.write("the track is empty\n")
    sys.exit(4)

frames = [int(r["frame"]) for r in rows]
panels = [(a, a) for a in spec["actuators"]] + [("cost", "cost (lower is better)")]
if spec["gt_metric"]:
    panels.append((spec["gt_metric"], spec["gt_metric"] + " (ground truth)"))
fig, axes = plt.subplots(len(panels), 1, figsize=(7.5, 2.4 * len(panels)), sharex=True,
                         squeeze=False)
bad = 0.5 * spec["degenerate_cost"]
for ax, (column, label) in zip(axes[:, 0], panels):
    for prefix, style, name in (("", "-o", "closed loop"), ("fixed_", "--", "open loop (fixed)")):
        values = [number(r.get(prefix + column, "")) for r in rows]
        if column == "cost":
            values = [v if v < bad else math.nan for v in values]
        ax.plot(frames, values, style, markersize=3, label=name)
    ax.set_ylabel(label, fontsize=8)
    ax.grid(alpha=0.3)
axes[0, 0].legend(fontsize=8)
axes[-1, 0].set_xlabel("frame")
fig.suptitle(spec["title"], fontsize=10)
fig.tight_layout()
fig.savefig(png_path, dpi=110)
)PY";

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

// Runs `script` with (csv, tmp png, spec JSON) and moves the PNG onto `png`. Returns the reason
// there is no plot, empty on success.
std::string RunPlotScript(const char* script, const fs::path& csv, const fs::path& png,
                          const std::string& spec) {
  const std::string python = PythonInterpreter();
  std::string failure;
  try {
    WriteAtomically(png, [&](const fs::path& tmp) {
      const ChildResult r = RunChild(
          {python, "-c", std::string(kPlotPreamble) + script, csv.string(), tmp.string(), spec});
      if (r.exit_code == 0) {
        std::error_code ec;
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

}  // namespace

std::string PythonInterpreter() {
  if (const char* env = std::getenv("STEREOLOOP_PYTHON"); env != nullptr && *env != '\0') {
    return env;
  }
  std::error_code ec;
  if (fs::exists("/usr/bin/python3", ec)) return "/usr/bin/python3";
  return "python3";
}

std::string PlotSweep(const SweepPlotRequest& request) {
  nlohmann::json spec = {{"actuators", request.actuator_count},
                         {"title", request.title},
                         {"metrics", nlohmann::json::array()}};
  for (const auto& m : request.metrics) {
    spec["metrics"].push_back(
        {{"name", m.name}, {"unit", m.unit}, {"direction", DirectionName(m.direction)}});
  }
  return RunPlotScript(kSweepPlotScript, request.csv, request.png, spec.dump());
}

std::string PlotConvergence(const ConvergencePlotRequest& request) {
  const nlohmann::json spec = {{"title", request.title},
                               {"degenerate_cost", request.degenerate_cost}};
  return RunPlotScript(kConvergencePlotScript, request.csv, request.png, spec.dump());
}

std::string PlotTrack(const TrackPlotRequest& request) {
  nlohmann::json spec = {{"title", request.title},
                         {"actuators", request.actuators},
                         {"degenerate_cost", request.degenerate_cost},
                         {"gt_metric", nullptr}};
  if (!request.gt_metric.empty()) spec["gt_metric"] = request.gt_metric;
  return RunPlotScript(kTrackPlotScript, request.csv, request.png, spec.dump());
}

std::string RunPlot(const std::string& script, const fs::path& input, const fs::path& png,
                    const std::string& spec_json) {
  return RunPlotScript(script.c_str(), input, png, spec_json);
}

}  // namespace stereoloop::experiments
