#!/usr/bin/python3
"""Illumination robustness (the paper's claim): does the closed loop hold up when the light changes?

Usage: experiments/illumination/run.py [--out DIR] [--quick] [--frames N]

Sequences are made from real pairs with ground truth by photometric schedules (the ones
`stereoloop track --schedule` applies: exposure ramp, a sudden gain step, a drifting right/left
gain mismatch, all with sensor noise). On every frame four strategies are judged by the ground
truth (gt-bad-2, gt-density, gt-err-2):

  open loop   fixed parameters: OpenCV's defaults (uniquenessRatio 15), the frame-0 start point;
  online es   `stereoloop track`: extremum seeking on uniquenessRatio, one matcher run per frame,
              minimising the p8 entropy subject to voxel-count >= half of frame 0's (the paper's
              loop, and track's default);
  re-tune p8  per frame, an offline tune from scratch with the same objective and actuator
              (nlopt:LN_SBPLX, budget 40): what a controller that may run the matcher 40 times per
              frame finds with the paper's objective;
  re-tune rec per frame, the recommended GT-free loop of `tune` for BM (preset bm-recommended:
              four actuators, density + 2 lr-consistency + 2 outlier-fraction, budget 150).

Block matching runs as fast-bm (cv::StereoBM's disparities exactly). Each scene x schedule is
cached in OUT/runs/ (a rerun skips finished ones; files are written atomically), so a killed
study loses at most the one in flight. Writes OUT/report.md, OUT/study.json and
OUT/illumination.png (mean gt-bad-2 per frame over the scenes, one panel per schedule).
Needs the Python module: PYTHONPATH=build/python (set below when it is in the build folder).
"""
import argparse
import csv
import json
import math
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.environ.get("STEREOLOOP_DATA", os.path.join(ROOT, "..", "shared", "data"))
BUILD = os.environ.get("BUILD_DIR", os.path.join(ROOT, "build"))
BIN = os.path.join(BUILD, "bin", "stereoloop")
sys.path.insert(0, os.path.join(BUILD, "python"))
import stereoloop  # noqa: E402

# name -> (folder under DATA, numDisparities covering the GT range).
SCENES = {
    "teddy": ("middlebury2001_2003/teddy", 64),
    "cones": ("middlebury2001_2003/cones", 64),
    "Aloe": ("middlebury2006/Aloe", 80),
    "Cloth3": ("middlebury2006/Cloth3", 64),
}
QUICK_SCENES = ["teddy"]
# name -> schedule (frames are added from --frames). Noise 2 grey levels on every frame.
SCHEDULES = {
    "exposure ramp 1 -> 0.3": "exposure=1:0.3,noise=2",
    "gain step x0.4 at mid-sequence": "step={mid}:0.4,noise=2",
    "right/left mismatch 1 -> 1.5": "mismatch=1:1.5,noise=2",
}
STRATEGIES = ["open loop", "online es", "re-tune p8", "re-tune rec"]
GT = ["gt-bad-2", "gt-density", "gt-err-2"]
MATCHER = "fast-bm"
RETUNE_P8 = {"actuators": ["uniquenessRatio"], "controller": "nlopt:LN_SBPLX", "budget": 40}
# The matcher's recommended preset (bm-recommended), the loop tune runs with no loop flags, taken
# from the library's preset registry rather than copied.
RETUNE_REC = {"preset": "bm-recommended", "budget": 150}


def write_atomically(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


class Progress:
    """Progress and time left of a study's jobs on stderr, when stderr is a terminal (quiet
    otherwise): advance(label) after each job, done() at the end."""

    def __init__(self, total):
        self.total, self.count, self.start = total, 0, time.time()
        self.tty = sys.stderr.isatty()

    def advance(self, label):
        self.count += 1
        if self.tty:
            eta = (time.time() - self.start) / self.count * (self.total - self.count)
            sys.stderr.write(f"\r[{self.count}/{self.total}] {label:<42} ETA {eta:5.0f} s")
            sys.stderr.flush()

    def done(self):
        if self.tty:
            sys.stderr.write("\n")


def schedule_text(name, frames):
    return f"frames={frames}," + SCHEDULES[name].format(mid=frames // 2)


def run_track(out, folder, ndisp, schedule):
    """Open loop and online es on every frame: {strategy: [per-frame {gt metric: value}]}."""
    cmd = [BIN, "track", "--scene", os.path.join(DATA, folder), "--matcher", MATCHER,
           "--set", f"numDisparities={ndisp}", "--schedule", schedule, "--no-plot", "--out", out]
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        sys.exit(f"stereoloop track failed ({' '.join(cmd)}):\n{done.stderr}")
    with open(os.path.join(out, "track.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    cell = lambda r, k: float(r[k]) if r.get(k) not in (None, "") else None
    return {"open loop": [{g: cell(r, "fixed_" + g) for g in GT} for r in rows],
            "online es": [{g: cell(r, g) for g in GT} for r in rows],
            "online es uniquenessRatio": [cell(r, "uniquenessRatio") for r in rows]}


def retune(frame, ndisp, spec):
    """One tune of the frame: a preset by name (its fixed parameters, actuators, objective and
    controller come from stereoloop.presets()), or the loop parts given."""
    parameters = {"numDisparities": ndisp}
    if "preset" in spec:
        assert spec["preset"] in stereoloop.presets(), spec["preset"]
        r = stereoloop.tune(frame, matcher=MATCHER, parameters=parameters, preset=spec["preset"],
                            budget=spec["budget"], threads=1)
    else:
        r = stereoloop.tune(frame, matcher=MATCHER, parameters=parameters,
                            actuators=spec["actuators"], objective=spec.get("objective", ""),
                            controller=spec["controller"], budget=spec["budget"], threads=1)
    return {g: r["metrics"].get(g) for g in GT}, r["best"]


def run_scene(out_dir, scene, schedule_name, frames):
    path = os.path.join(out_dir, "runs", f"{scene}--{schedule_name.split()[0]}.json")
    if os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    folder, ndisp = SCENES[scene]
    schedule = schedule_text(schedule_name, frames)
    start = time.time()
    result = run_track(os.path.join(out_dir, "track", scene, schedule_name.split()[0]), folder,
                       ndisp, schedule)
    base = stereoloop.load_scene(os.path.join(DATA, folder))
    result["re-tune p8"], result["re-tune rec"], result["re-tune rec best"] = [], [], []
    for t in range(frames):
        frame = base.frame(schedule, t)
        result["re-tune p8"].append(retune(frame, ndisp, RETUNE_P8)[0])
        metrics, best = retune(frame, ndisp, RETUNE_REC)
        result["re-tune rec"].append(metrics)
        result["re-tune rec best"].append(best)
    result.update({"scene": scene, "schedule": schedule, "seconds": time.time() - start})
    os.makedirs(os.path.dirname(path), exist_ok=True)
    write_atomically(path, json.dumps(result, indent=1))
    return result


def mean(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    return statistics.mean(values) if values else None


def fmt(v, digits=2):
    return "n/a" if v is None else f"{v:.{digits}f}"


def report(runs, scenes, frames):
    lines = [f"Frames per sequence: {frames}; scenes: {', '.join(scenes)}; matcher {MATCHER}.", "",
             "Mean over frames, per scene and schedule: gt-bad-2 [%] (gt-density [%], "
             "gt-err-2 [%]). Lower gt-bad-2 is better.", "",
             "| scene | schedule | " + " | ".join(STRATEGIES) + " |",
             "|---|---|" + "---:|" * len(STRATEGIES)]
    totals = {s: [] for s in STRATEGIES}
    for r in runs:
        cells = []
        for s in STRATEGIES:
            m = {g: mean([f[g] for f in r[s]]) for g in GT}
            totals[s].append(m)
            cells.append(f"{fmt(m['gt-bad-2'])} ({fmt(m['gt-density'], 1)}, "
                         f"{fmt(m['gt-err-2'], 1)})")
        lines.append(f"| {r['scene']} | {r['schedule_name']} | " + " | ".join(cells) + " |")
    lines += ["", "| strategy | mean gt-bad-2 [%] | mean gt-density [%] | mean gt-err-2 [%] "
              "| sequences better than the open loop (gt-bad-2) | frames better than the open "
              "loop |", "|---|---:|---:|---:|---:|---:|"]
    for s in STRATEGIES:
        better = sum(1 for r in runs if mean([f["gt-bad-2"] for f in r[s]])
                     < mean([f["gt-bad-2"] for f in r["open loop"]]))
        frames_better = sum(1 for r in runs for a, b in zip(r[s], r["open loop"])
                            if a["gt-bad-2"] is not None and b["gt-bad-2"] is not None
                            and a["gt-bad-2"] < b["gt-bad-2"])
        frame_count = sum(len(r[s]) for r in runs)
        lines.append(f"| {s} | {fmt(mean([m['gt-bad-2'] for m in totals[s]]))} "
                     f"| {fmt(mean([m['gt-density'] for m in totals[s]]))} "
                     f"| {fmt(mean([m['gt-err-2'] for m in totals[s]]))} "
                     f"| {better}/{len(runs)} | {frames_better}/{frame_count} |")
    return "\n".join(lines) + "\n"


def plot(runs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(SCHEDULES)
    fig, axes = plt.subplots(1, len(names), figsize=(5 * len(names), 4), sharey=True)
    for ax, name in zip(axes, names):
        mine = [r for r in runs if r["schedule_name"] == name]
        for s, style in zip(STRATEGIES, ["k--", "C0-", "C1-", "C2-"]):
            n = min(len(r[s]) for r in mine)
            ys = [mean([r[s][t]["gt-bad-2"] for r in mine]) for t in range(n)]
            ax.plot(range(n), ys, style, label=s)
        ax.set_title(name)
        ax.set_xlabel("frame")
    axes[0].set_ylabel("gt-bad-2 [%], mean over scenes")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path + ".tmp.png", dpi=90)
    os.replace(path + ".tmp.png", path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "illumination"))
    ap.add_argument("--quick", action="store_true", help="teddy only, 8 frames")
    ap.add_argument("--frames", type=int, default=30)
    args = ap.parse_args()
    scenes = QUICK_SCENES if args.quick else list(SCENES)
    frames = 8 if args.quick else args.frames
    jobs = [(s, n) for s in scenes for n in SCHEDULES]
    progress, runs = Progress(len(jobs)), []
    for scene, name in jobs:
        r = run_scene(args.out, scene, name, frames)
        r["schedule_name"] = name
        runs.append(r)
        progress.advance(f"{scene}, {name}")
    progress.done()
    text = report(runs, scenes, frames)
    write_atomically(os.path.join(args.out, "report.md"), text)
    write_atomically(os.path.join(args.out, "study.json"), json.dumps(runs, indent=1))
    plot(runs, os.path.join(args.out, "illumination.png"))
    print(text)


if __name__ == "__main__":
    main()
