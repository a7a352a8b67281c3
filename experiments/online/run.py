#!/usr/bin/python3
"""Study 7: online adaptation at frame rate. Does the per-frame search lower the outliers?

Usage: experiments/online/run.py [--out DIR] [--frames N] [--quick] [--scenes test|tuning]
                                 [--options K=V,...] [--strategies A,B,...]

Sequences are made from real pairs with ground truth by photometric schedules (`stereoloop
track --schedule`): an exposure ramp, a sudden gain step, a drifting right/left gain mismatch
and a growing blur, all with sensor noise. The scenes are the first three test scenes of the
confidence study (experiments/confidence/scenes.py: venus, cones, Baby1), which neither the
confidence model nor any preset was fitted on: 3 scenes x 4 schedules = 12 sequences. On every
frame four strategies run on fast-bm (cv::StereoBM's disparities exactly) and are judged by the
ground truth (gt-bad-2, gt-density, gt-err-2):

  open loop     fixed parameters: OpenCV's defaults, the start point of every loop;
  frame-search  `stereoloop track` with no loop flags, i.e. fast-bm's online preset bm-online: on
                every frame a 9 x 9 grid of uniquenessRatio x speckleWindowSize decided in one
                batch on the frame's search, then a finer grid around its best point, every search also the same with blockSize one step
                away, minimising search-predicted-bad-2 subject to search-predicted-wrong-2 no
                higher than at the start point on the same frame;
  online es p8  `stereoloop track --preset p8-voxels`: extremum seeking on uniquenessRatio, one
                matcher run per frame, minimising the p8 entropy (the paper's loop);
  re-tune       per frame, `tune`'s default loop for fast-bm from scratch (preset
                bm-expected-error: bayes on four actuators, budget --budget).

Each strategy's time per frame is its wall time per frame as measured here, ground-truth metrics
included (track's ms_per_frame; the tune's wall time): a comparison of strategies, not the
matcher's overhead, which the bench row OnlineFrame measures (docs/performance.md). Each sequence is
cached in OUT/runs/ (a rerun skips finished ones; files are written atomically). Writes
OUT/report.md, OUT/study.json and OUT/online.png (mean gt-bad-2 per frame over the scenes, one
panel per schedule). Needs the Python module (build/python).
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.environ.get("STEREOLOOP_DATA", os.path.join(ROOT, "..", "shared", "data"))
BUILD = os.environ.get("BUILD_DIR", os.path.join(ROOT, "build"))
BIN = os.path.join(BUILD, "bin", "stereoloop")
sys.path.insert(0, os.path.join(BUILD, "python"))
sys.path.insert(0, os.path.join(ROOT, "experiments", "confidence"))
sys.path.insert(0, os.path.join(ROOT, "experiments", "illumination"))
import stereoloop  # noqa: E402
from scenes import SCENES as ALL_SCENES, TEST  # noqa: E402
# Study 4's helpers: atomic writes, means over defined values, number cells.
from run import Progress, fmt, mean, write_atomically  # noqa: E402

SCENES = TEST[:3]
QUICK_SCENES = SCENES[:1]
# Scenes for choosing frame-search's defaults (--scenes tuning): four of the confidence study's
# training scenes (FIT + CALIBRATION), never the test scenes above.
TUNING_SCENES = ["teddy", "Aloe", "Monopoly", "Bowling1"]
SCHEDULES = {
    "exposure ramp 1 -> 0.3": "exposure=1:0.3,noise=2",
    "gain step x0.4 at mid-sequence": "step={mid}:0.4,noise=2",
    "right/left mismatch 1 -> 1.5": "mismatch=1:1.5,noise=2",
    "blur 0 -> 1.5 px": "blur=0:1.5,noise=2",
}
STRATEGIES = ["open loop", "frame-search", "online es p8", "re-tune"]
GT = ["gt-bad-2", "gt-density", "gt-err-2"]
MATCHER = "fast-bm"
# The slack on gt-err-2 within which a strategy still counts as "no more outliers" [points].
ERR_SLACK = 0.25


def schedule_text(name, frames):
    return f"frames={frames}," + SCHEDULES[name].format(mid=frames // 2)


def run_track(out, folder, ndisp, schedule, loop_flags):
    """One `stereoloop track`: per-frame GT metrics of the closed and the open loop, and the
    mean ms per frame of each."""
    cmd = [BIN, "track", "--scene", os.path.join(DATA, folder), "--matcher", MATCHER,
           "--set", f"numDisparities={ndisp}", "--schedule", schedule, "--no-plot",
           "--out", out] + loop_flags
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        sys.exit(f"stereoloop track failed ({' '.join(cmd)}):\n{done.stderr}")
    with open(os.path.join(out, "track.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    with open(os.path.join(out, "result.json")) as f:
        result = json.load(f)
    cell = lambda r, k: float(r[k]) if r.get(k) not in (None, "") else None
    return ([{g: cell(r, g) for g in GT} for r in rows],
            [{g: cell(r, "fixed_" + g) for g in GT} for r in rows],
            result["ms_per_frame"], result["controller"])


def run_sequence(out_dir, scene, schedule_name, frames, budget, options, strategies, loop=""):
    path = os.path.join(out_dir, "runs", f"{scene}--{schedule_name.split()[0]}.json")
    if os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    folder, ndisp = ALL_SCENES[scene]
    schedule = schedule_text(schedule_name, frames)
    tracks = os.path.join(out_dir, "track", scene, schedule_name.split()[0])
    result = {"scene": scene, "schedule": schedule, "ms_per_frame": {}}
    # No loop flags: fast-bm's online preset; --option text adjusts it key by key.
    flags = [] if not options and not loop else ["--preset", "bm-online"] + [
        f for o in options.split(",") if o for f in ("--option", o)] + loop.split()
    closed, fixed, ms, controller = run_track(os.path.join(tracks, "online"), folder, ndisp,
                                              schedule, flags)
    assert controller == "frame-search", controller
    result["frame-search"], result["open loop"] = closed, fixed
    result["ms_per_frame"]["frame-search"] = ms["closed_loop"]
    result["ms_per_frame"]["open loop"] = ms["open_loop"]
    if "online es p8" in strategies:
        closed, _, ms, _ = run_track(os.path.join(tracks, "es"), folder, ndisp, schedule,
                                     ["--preset", "p8-voxels"])
        result["online es p8"] = closed
        result["ms_per_frame"]["online es p8"] = ms["closed_loop"]
    if "re-tune" in strategies:
        base = stereoloop.load_scene(os.path.join(DATA, folder))
        result["re-tune"] = []
        start = time.time()
        for t in range(frames):
            r = stereoloop.tune(base.frame(schedule, t), matcher=MATCHER,
                                parameters={"numDisparities": ndisp}, preset="bm-expected-error",
                                budget=budget, threads=1)
            result["re-tune"].append({g: r["metrics"].get(g) for g in GT})
        result["ms_per_frame"]["re-tune"] = 1000.0 * (time.time() - start) / frames
    os.makedirs(os.path.dirname(path), exist_ok=True)
    write_atomically(path, json.dumps(result, indent=1))
    return result


def sequence_means(r, strategy):
    return {g: mean([f[g] for f in r[strategy]]) for g in GT}


def report(runs, scenes, frames, budget, strategies, role="test"):
    lines = [f"Frames per sequence: {frames}; scenes: {', '.join(scenes)} ({role} scenes of the "
             f"confidence study); matcher {MATCHER}; re-tune budget {budget}.", "",
             "Mean over frames, per sequence: gt-bad-2 [%] (gt-density [%], gt-err-2 [%]). Lower "
             "gt-bad-2 is better.", "",
             "| scene | schedule | " + " | ".join(strategies) + " |",
             "|---|---|" + "---:|" * len(strategies)]
    for r in runs:
        cells = []
        for s in strategies:
            m = sequence_means(r, s)
            cells.append(f"{fmt(m['gt-bad-2'])} ({fmt(m['gt-density'], 1)}, "
                         f"{fmt(m['gt-err-2'], 1)})")
        lines.append(f"| {r['scene']} | {r['schedule_name']} | " + " | ".join(cells) + " |")
    lines += ["", "| strategy | mean gt-bad-2 [%] | mean gt-density [%] | mean gt-err-2 [%] "
              "| sequences with lower gt-bad-2 than the open loop | of those, gt-err-2 no higher "
              f"(+{ERR_SLACK} points) | ms per frame (mean over sequences) |",
              "|---|---:|---:|---:|---:|---:|---:|"]
    for s in strategies:
        per = [sequence_means(r, s) for r in runs]
        opens = [sequence_means(r, "open loop") for r in runs]
        better = [m["gt-bad-2"] < o["gt-bad-2"] for m, o in zip(per, opens)]
        dominate = [b and m["gt-err-2"] <= o["gt-err-2"] + ERR_SLACK
                    for b, m, o in zip(better, per, opens)]
        lines.append(f"| {s} | {fmt(mean([m['gt-bad-2'] for m in per]))} "
                     f"| {fmt(mean([m['gt-density'] for m in per]))} "
                     f"| {fmt(mean([m['gt-err-2'] for m in per]))} "
                     f"| {sum(better)}/{len(runs)} | {sum(dominate)}/{len(runs)} "
                     f"| {fmt(mean([r['ms_per_frame'][s] for r in runs]), 1)} |")
    return "\n".join(lines) + "\n"


def plot(runs, path, strategies):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(SCHEDULES)
    fig, axes = plt.subplots(1, len(names), figsize=(4.5 * len(names), 4), sharey=True)
    for ax, name in zip(axes, names):
        mine = [r for r in runs if r["schedule_name"] == name]
        for s, style in zip(strategies, ["k--", "C0-", "C1-", "C2-"]):
            n = min(len(r[s]) for r in mine)
            ys = [mean([r[s][t]["gt-bad-2"] for r in mine]) for t in range(n)]
            ax.plot(range(n), ys, style, label=s)
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("frame")
    axes[0].set_ylabel("gt-bad-2 [%], mean over scenes")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path + ".tmp.png", dpi=90)
    os.replace(path + ".tmp.png", path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "online"))
    ap.add_argument("--frames", type=int, default=15)
    ap.add_argument("--budget", type=int, default=60, help="re-tune's evaluations per frame")
    ap.add_argument("--quick", action="store_true", help="one scene, 6 frames")
    ap.add_argument("--scenes", choices=["test", "tuning"], default="test",
                    help="the study's test scenes, or the training scenes frame-search's "
                         "defaults were chosen on")
    ap.add_argument("--options", default="",
                    help="frame-search options over bm-online's, e.g. structure_period=1")
    ap.add_argument("--loop", default="",
                    help="more track flags over bm-online's, e.g. '--actuator "
                         "uniquenessRatio=0:50 --actuator speckleWindowSize=0:200' (actuators "
                         "given replace the preset's)")
    ap.add_argument("--strategies", default=",".join(STRATEGIES),
                    help="comma-separated subset of: " + ", ".join(STRATEGIES))
    args = ap.parse_args()
    strategies = [s for s in STRATEGIES if s in args.strategies.split(",")]
    for needed in ("open loop", "frame-search"):
        if needed not in strategies:
            sys.exit(f"--strategies must include '{needed}'")
    scenes = QUICK_SCENES if args.quick else SCENES if args.scenes == "test" else TUNING_SCENES
    frames = 6 if args.quick else args.frames
    jobs = [(s, n) for s in scenes for n in SCHEDULES]
    progress, runs = Progress(len(jobs)), []
    for scene, name in jobs:
        r = run_sequence(args.out, scene, name, frames, args.budget, args.options, strategies,
                         args.loop)
        r["schedule_name"] = name
        runs.append(r)
        progress.advance(f"{scene}, {name}")
    progress.done()
    text = report(runs, scenes, frames, args.budget, strategies,
                  "training" if args.scenes == "tuning" else "test")
    if args.options or args.loop:
        text = (f"frame-search options over bm-online's: {args.options or '(none)'}; "
                f"track flags: {args.loop or '(none)'}\n\n" + text)
    os.makedirs(args.out, exist_ok=True)
    write_atomically(os.path.join(args.out, "report.md"), text)
    write_atomically(os.path.join(args.out, "study.json"), json.dumps(runs, indent=1))
    plot(runs, os.path.join(args.out, "online.png"), strategies)
    print(text)


if __name__ == "__main__":
    main()
