#!/usr/bin/env python3
"""Controller study: every controller on the same plants, against the sweep's optimum.

Usage: experiments/controllers/run.py [--out DIR] [--budget N] [--quick]

Plants: teddy (Middlebury 2003) and two Middlebury 2006 scenes from $STEREOLOOP_DATA, with
opencv-bm and opencv-sgbm, and 1, 2 and 4 actuators. The objective is `tune`'s default GT-free one
(p8 entropy with a voxel-count constraint), so every controller minimises the same cost; the
ground-truth metrics at each controller's pick are reported beside it. For every plant a `sweep`
over the same box (on the full lattice for 1 and 2 actuators, on a coarser grid for 4) gives the
reference optimum; the table reports how many evaluations and how much wall time each controller
needed to come within 1 % of it (in cost).

Judged by the ground truth: every controller's pick against the plant's start point (OpenCV's
defaults with the study's fixed values, one `stereoloop match`) and against the GT oracle (the
lowest gt-bad-2 on the reference sweep's grid, which records the GT metrics at every point).

Block matching runs as `fast-bm` by default (`--bm opencv-bm` for cv::StereoBM itself): the two
give identical disparities (tests/fast_bm_parity_test.cc), so costs, picks and GT metrics do not
depend on the choice; only wall times do.

Each job is one `stereoloop tune` (or `match`) run in its own folder; a rerun skips jobs whose
result.json (metrics.json) exists (results are written atomically by the CLI), so a killed study
loses at most the jobs in flight. Writes OUT/results.csv and OUT/table.md (the tables of
docs/controllers_results.md).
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
BIN = os.path.join(os.environ.get("BUILD_DIR", os.path.join(ROOT, "build")), "bin", "stereoloop")

SCENES = {
    "teddy": ("middlebury2001_2003/teddy", 64),
    "Cloth3": ("middlebury2006/Cloth3", 64),
    "Aloe": ("middlebury2006/Aloe", 80),
}

# Actuator sets per matcher kind ("bm": fast-bm or opencv-bm): 1, 2 and 4 actuators.
ACTUATORS = {
    "bm": {
        1: ["uniquenessRatio=0:60"],
        2: ["uniquenessRatio=0:60", "blockSize=5:31"],
        4: ["uniquenessRatio=0:60", "blockSize=5:31", "textureThreshold=0:60",
            "speckleWindowSize=0:200"],
    },
    "opencv-sgbm": {
        1: ["uniquenessRatio=0:30"],
        2: ["uniquenessRatio=0:30", "P2=200:3000"],
        4: ["uniquenessRatio=0:30", "P2=200:3000", "blockSize=3:11", "speckleWindowSize=0:200"],
    },
}
# The reference sweep's step in lattice steps per actuator (the sweep controller's `step` option):
# the full lattice where it is affordable, thinned on the wide axes otherwise (the full 4-D
# lattices have millions of points; SGBM's P2 has a lattice step of 1 over 200..3000).
REFERENCE_STEP = {
    "bm": {1: "1", 2: "1,1", 4: "3,1,6,25"},
    "opencv-sgbm": {1: "1", 2: "1,20", 4: "3,200,1,25"},
}
# SGBM: P1 fixed below the P2 box so that every point satisfies P1 < P2; where P2 is not an
# actuator it is 800 (32·blockSize², the value OpenCV's documentation suggests for grey images).
FIXED = {"bm": ["blockSize=21"], "opencv-sgbm": ["blockSize=5", "P1=100", "P2=800"]}

CONTROLLERS = ["es", "nlopt:LN_SBPLX", "nlopt:LN_BOBYQA", "nlopt:GN_DIRECT_L", "ceres-surrogate",
               "sweep"]
# Within the study's budget the plain sweep cannot cover a lattice larger than the budget: it
# evaluates an evenly spread subset of it instead.
CONTROLLER_OPTIONS = {"sweep": ["allow_partial=true"]}
GT_METRICS = ["gt-bad-2", "gt-err-2", "gt-density"]


def kind(matcher):
    return "opencv-sgbm" if matcher == "opencv-sgbm" else "bm"


def run(cmd, result_file):
    if not os.path.exists(result_file):
        done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if done.returncode != 0:
            sys.exit(f"stereoloop failed ({' '.join(cmd)}):\n{done.stderr}")
    with open(result_file) as f:
        return json.load(f)


def default_point(out, scene, matcher):
    """The plant's start point (defaults with the fixed values): one match, its metrics."""
    folder, ndisp = SCENES[scene]
    cmd = [BIN, "match", "--scene", os.path.join(DATA, folder), "--matcher", matcher,
           "--set", f"numDisparities={ndisp}", "--out", out]
    for f in FIXED[kind(matcher)]:
        cmd += ["--set", f]
    return run(cmd, os.path.join(out, "metrics.json"))


def tune(out, scene, matcher, actuators, controller, budget, options=(), threads=0):
    folder, ndisp = SCENES[scene]
    cmd = [BIN, "tune", "--scene", os.path.join(DATA, folder), "--matcher", matcher,
           "--set", f"numDisparities={ndisp}", "--controller", controller,
           "--budget", str(budget), "--seed", "1", "--no-plot", "--out", out]
    for f in FIXED[kind(matcher)]:
        if not any(a.split("=")[0] == f.split("=")[0] for a in actuators):
            cmd += ["--set", f]
    for a in actuators:
        cmd += ["--actuator", a]
    for o in options:
        cmd += ["--option", o]
    if threads:
        cmd += ["--threads", str(threads)]
    result = run(cmd, os.path.join(out, "result.json"))
    with open(os.path.join(out, "trace.csv"), newline="") as f:
        trace = list(csv.DictReader(f))
    return result, trace


def first_within(trace, target):
    """Evaluations (matcher runs) and measurement seconds until the running best <= target."""
    runs, seconds = 0, 0.0
    for row in trace:
        if row.get("cached", "0") in ("0", "false", "False"):
            runs += 1
        seconds += float(row.get("seconds") or 0.0)
        if float(row["cost"]) <= target:
            return runs, seconds
    return None, None


def fmt(v, digits=2):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    return f"{v:.{digits}f}" if isinstance(v, float) else str(v)


class Progress:
    def __init__(self, total):
        self.total, self.done, self.start = total, 0, time.time()
        self.tty = sys.stderr.isatty()

    def step(self, label):
        self.done += 1
        if not self.tty:
            return
        elapsed = time.time() - self.start
        eta = elapsed / self.done * (self.total - self.done)
        sys.stderr.write(f"\r[{self.done}/{self.total}] {label:<60.60} ETA {eta:5.0f} s")
        sys.stderr.flush()
        if self.done == self.total:
            sys.stderr.write("\n")


def gt_tables(rows):
    """The ground truth's view: each pick's gt-bad-2 against the start point's and the oracle's."""
    lines = ["", "| scene | matcher | n | default gt-bad-2 [%] | oracle gt-bad-2 [%] | "
             + " | ".join(CONTROLLERS) + " |",
             "|---|---|---:|---:|---:|" + "---:|" * len(CONTROLLERS)]
    plants = []
    for r in rows:
        key = (r["scene"], r["matcher"], r["actuators"])
        if key not in plants:
            plants.append(key)
    for key in plants:
        mine = {r["controller"]: r for r in rows
                if (r["scene"], r["matcher"], r["actuators"]) == key}
        first = next(iter(mine.values()))
        lines.append(f"| {key[0]} | {key[1]} | {key[2]} | {fmt(first['default_gt-bad-2'])} "
                     f"| {fmt(first['oracle_gt-bad-2'])} | "
                     + " | ".join(fmt(mine[c]["gt-bad-2"]) if c in mine else "n/a"
                                  for c in CONTROLLERS) + " |")
    lines += ["", "| controller | better than the default (gt-bad-2) | mean gt-bad-2 [%] "
              "| mean default [%] | mean oracle [%] | mean gap to the oracle [points] "
              "| better density and no more outliers than the default |",
              "|---|---:|---:|---:|---:|---:|---:|"]
    for c in CONTROLLERS:
        mine = [r for r in rows if r["controller"] == c and r["gt-bad-2"] is not None
                and r["default_gt-bad-2"] is not None and r["oracle_gt-bad-2"] is not None]
        if not mine:
            continue
        better = sum(1 for r in mine if r["gt-bad-2"] < r["default_gt-bad-2"])
        win = sum(1 for r in mine if r["gt-density"] > r["default_gt-density"]
                  and r["gt-err-2"] <= r["default_gt-err-2"])
        mean = lambda k: statistics.mean(r[k] for r in mine)
        gap = statistics.mean(r["gt-bad-2"] - r["oracle_gt-bad-2"] for r in mine)
        lines.append(f"| {c} | {better}/{len(mine)} | {fmt(mean('gt-bad-2'))} "
                     f"| {fmt(mean('default_gt-bad-2'))} | {fmt(mean('oracle_gt-bad-2'))} "
                     f"| {fmt(gap)} | {win}/{len(mine)} |")
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "controllers"))
    ap.add_argument("--budget", type=int, default=60)
    ap.add_argument("--quick", action="store_true", help="teddy and block matching only")
    ap.add_argument("--bm", default="fast-bm", choices=["fast-bm", "opencv-bm"],
                    help="the block matcher (identical disparities; default fast-bm)")
    args = ap.parse_args()
    scenes = ["teddy"] if args.quick else list(SCENES)
    matchers = [args.bm] if args.quick else [args.bm, "opencv-sgbm"]
    plants = [(s, m, n) for s in scenes for m in matchers for n in (1, 2, 4)]
    progress = Progress(len(plants) * (len(CONTROLLERS) + 1))
    rows = []
    defaults = {}
    for scene, matcher, n in plants:
        names = ACTUATORS[kind(matcher)][n]
        tag = f"{scene}/{matcher}/{n}"
        if (scene, matcher) not in defaults:
            default_dir = os.path.join(args.out, scene, matcher, "default")
            defaults[(scene, matcher)] = default_point(default_dir, scene, matcher)["metrics"]
        default = defaults[(scene, matcher)]
        ref_dir = os.path.join(args.out, scene, matcher, f"{n}act", "reference-sweep")
        step = REFERENCE_STEP[kind(matcher)][n]
        ref, ref_trace = tune(ref_dir, scene, matcher, names, "sweep", 100000, [f"step={step}"])
        progress.step(tag + " reference sweep")
        # The GT oracle: the grid point of least gt-bad-2 (ties: the earlier one).
        oracle = min((r for r in ref_trace if r.get("gt-bad-2")),
                     key=lambda r: float(r["gt-bad-2"]))
        optimum = ref["cost"]
        target = optimum + 0.01 * abs(optimum)
        for controller in CONTROLLERS:
            out = os.path.join(args.out, scene, matcher, f"{n}act", controller.replace(":", "_"))
            options = list(CONTROLLER_OPTIONS.get(controller, []))
            if controller == "sweep":
                options.append(f"step={step}")  # the reference's grid, cut to the budget
            result, trace = tune(out, scene, matcher, names, controller, args.budget, options)
            runs, secs = first_within(trace, target)
            row = {"scene": scene, "matcher": matcher, "actuators": n, "controller": controller,
                   "cost": result["cost"], "sweep_optimum": optimum,
                   "sweep_evaluations": ref["evaluations"],
                   "evaluations": result["evaluations"], "wall_seconds": result["wall_seconds"],
                   "termination": result["termination"],
                   "evals_to_1pct": runs, "seconds_to_1pct": secs}
            for g in GT_METRICS:
                row[g] = result["metrics"].get(g)
                row["sweep_" + g] = ref["metrics"].get(g)
                row["default_" + g] = default.get(g)
                row["oracle_" + g] = float(oracle[g]) if oracle.get(g) else None
            rows.append(row)
            progress.step(f"{tag} {controller}")

    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "results.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    lines = ["| scene | matcher | n | controller | best cost | sweep optimum | gt-bad-2 [%] "
             "| gt-err-2 [%] | gt-density [%] | evaluations | wall [s] | evals to 1 % "
             "| time to 1 % [s] | termination |",
             "|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        lines.append(
            f"| {r['scene']} | {r['matcher']} | {r['actuators']} | {r['controller']} "
            f"| {fmt(r['cost'], 4)} | {fmt(r['sweep_optimum'], 4)} | {fmt(r['gt-bad-2'])} "
            f"| {fmt(r['gt-err-2'])} | {fmt(r['gt-density'])} | {r['evaluations']} "
            f"| {fmt(r['wall_seconds'], 1)} | {fmt(r['evals_to_1pct'])} "
            f"| {fmt(r['seconds_to_1pct'], 1)} | {r['termination']} |")
    # Per controller: on how many plants it came within 1 % of the reference, and how fast.
    lines += ["", "| controller | within 1 % (1 / 2 / 4 actuators) | all plants "
              "| median evals to 1 % | median time to 1 % [s] | median evaluations |",
              "|---|---|---:|---:|---:|---:|"]
    for c in CONTROLLERS:
        mine = [r for r in rows if r["controller"] == c]
        hits = [r for r in mine if r["evals_to_1pct"] is not None]
        per_n = " / ".join(
            f"{sum(1 for r in hits if r['actuators'] == n)}/"
            f"{sum(1 for r in mine if r['actuators'] == n)}" for n in (1, 2, 4))
        med = lambda v: statistics.median(v) if v else None
        lines.append(f"| {c} | {per_n} | {len(hits)}/{len(mine)} "
                     f"| {fmt(med([r['evals_to_1pct'] for r in hits]), 0)} "
                     f"| {fmt(med([r['seconds_to_1pct'] for r in hits]), 1)} "
                     f"| {fmt(med([r['evaluations'] for r in mine]), 0)} |")
    lines += gt_tables(rows)
    table = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, "table.md"), "w") as f:
        f.write(table)
    print(table)


if __name__ == "__main__":
    main()
