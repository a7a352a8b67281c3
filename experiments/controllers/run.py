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

Each job is one `stereoloop tune` run in its own folder; a rerun skips jobs whose result.json
exists (results are written atomically by the CLI), so a killed study loses at most the jobs in
flight. Writes OUT/results.csv and OUT/table.md (the tables of docs/controllers_results.md).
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

# Actuator sets per matcher: 1, 2 and 4 actuators.
ACTUATORS = {
    "opencv-bm": {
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
    "opencv-bm": {1: "1", 2: "1,1", 4: "3,1,6,25"},
    "opencv-sgbm": {1: "1", 2: "1,20", 4: "3,200,1,25"},
}
# SGBM: P1 fixed below the P2 box so that every point satisfies P1 < P2; where P2 is not an
# actuator it is 800 (32·blockSize², the value OpenCV's documentation suggests for grey images).
FIXED = {"opencv-bm": ["blockSize=21"], "opencv-sgbm": ["blockSize=5", "P1=100", "P2=800"]}

CONTROLLERS = ["es", "nlopt:LN_SBPLX", "nlopt:LN_BOBYQA", "nlopt:GN_DIRECT_L", "ceres-surrogate",
               "sweep"]
# Within the study's budget the plain sweep cannot cover a lattice larger than the budget: it
# evaluates an evenly spread subset of it instead.
CONTROLLER_OPTIONS = {"sweep": ["allow_partial=true"]}
GT_METRICS = ["gt-bad-2", "gt-err-2", "gt-density"]


def tune(out, scene, matcher, actuators, controller, budget, options=(), threads=0):
    folder, ndisp = SCENES[scene]
    cmd = [BIN, "tune", "--scene", os.path.join(DATA, folder), "--matcher", matcher,
           "--set", f"numDisparities={ndisp}", "--controller", controller,
           "--budget", str(budget), "--seed", "1", "--no-plot", "--out", out]
    for f in FIXED[matcher]:
        if not any(a.split("=")[0] == f.split("=")[0] for a in actuators):
            cmd += ["--set", f]
    for a in actuators:
        cmd += ["--actuator", a]
    for o in options:
        cmd += ["--option", o]
    if threads:
        cmd += ["--threads", str(threads)]
    if not os.path.exists(os.path.join(out, "result.json")):
        run = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if run.returncode != 0:
            sys.exit(f"stereoloop tune failed ({' '.join(cmd)}):\n{run.stderr}")
    with open(os.path.join(out, "result.json")) as f:
        result = json.load(f)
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "controllers"))
    ap.add_argument("--budget", type=int, default=60)
    ap.add_argument("--quick", action="store_true", help="teddy and opencv-bm only")
    args = ap.parse_args()
    scenes = ["teddy"] if args.quick else list(SCENES)
    matchers = ["opencv-bm"] if args.quick else list(ACTUATORS)
    plants = [(s, m, n) for s in scenes for m in matchers for n in (1, 2, 4)]
    progress = Progress(len(plants) * (len(CONTROLLERS) + 1))
    rows = []
    for scene, matcher, n in plants:
        names = ACTUATORS[matcher][n]
        tag = f"{scene}/{matcher}/{n}"
        ref_dir = os.path.join(args.out, scene, matcher, f"{n}act", "reference-sweep")
        step = REFERENCE_STEP[matcher][n]
        ref, _ = tune(ref_dir, scene, matcher, names, "sweep", 100000, [f"step={step}"])
        progress.step(tag + " reference sweep")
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
    table = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, "table.md"), "w") as f:
        f.write(table)
    print(table)


if __name__ == "__main__":
    main()
