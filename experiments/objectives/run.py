#!/usr/bin/python3
"""Objective study: which GT-free signal should the closed loop minimise?

Usage: experiments/objectives/run.py [--out DIR] [--quick] [--threads N] [--no-tune]

1. Grid. For every scene with ground truth in $STEREOLOOP_DATA, one `stereoloop sweep` of
   opencv-bm over a dense grid of uniquenessRatio x blockSize x textureThreshold x
   speckleWindowSize records every applicable metric, GT-free and GT, at every point
   (OUT/grid/<scene>/sweep.csv; a rerun skips finished scenes).
2. Tracking. Per scene, the Spearman rank correlation of each GT-free metric (signed by its
   direction, so +1 means "better by the metric" always comes with "lower gt-bad-2") with
   gt-bad-2 over the grid.
3. Picks. Each candidate objective (the expressions and constraints `tune` accepts, costed with
   the formula of objective.h) picks its minimum on every scene's grid. Its pick is judged by the
   ground truth: gap to the oracle (the grid's lowest gt-bad-2), and against OpenCV's default
   parameters: more gt-density without a higher gt-err-2 (a "win"). The candidates are ranked on
   the TRAIN scenes only; the best one is then reported on the held-out TEST scenes, whose ground
   truth played no part in the choice.
4. Closed loop (unless --no-tune). `stereoloop tune` with the recommended objective, actuators
   and controller (RECOMMENDED below) on every TEST scene, judged the same way: what a controller
   with a budget finds, not the grid's exhaustive pick.

Writes OUT/report.md, OUT/study.json and OUT/tracking.png; prints the report.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.environ.get("STEREOLOOP_DATA", os.path.join(ROOT, "..", "shared", "data"))
BIN = os.path.join(os.environ.get("BUILD_DIR", os.path.join(ROOT, "build")), "bin", "stereoloop")

# name -> (folder under DATA, numDisparities covering the GT range (data README), split).
# The split is fixed before looking at any result: TRAIN picks the objective, TEST judges it.
SCENES = {
    "tsukuba": ("middlebury2001_2003/tsukuba", 16, "train"),
    "venus": ("middlebury2001_2003/venus", 32, "test"),
    "teddy": ("middlebury2001_2003/teddy", 64, "train"),
    "cones": ("middlebury2001_2003/cones", 64, "test"),
    "Aloe": ("middlebury2006/Aloe", 80, "train"),
    "Baby1": ("middlebury2006/Baby1", 48, "test"),
    "Bowling1": ("middlebury2006/Bowling1", 80, "train"),
    "Cloth1": ("middlebury2006/Cloth1", 64, "test"),
    "Cloth3": ("middlebury2006/Cloth3", 64, "train"),
    "Flowerpots": ("middlebury2006/Flowerpots", 64, "test"),
    "Lampshade1": ("middlebury2006/Lampshade1", 80, "train"),
    "Midd1": ("middlebury2006/Midd1", 80, "test"),
    "Monopoly": ("middlebury2006/Monopoly", 64, "train"),
    "Plastic": ("middlebury2006/Plastic", 80, "test"),
    "Rocks1": ("middlebury2006/Rocks1", 64, "test"),
    "Motorcycle": ("middlebury2014_Q/Motorcycle", 64, "train"),
    "KITTI-000070": ("kitti2012/000070", 128, "test"),
}
QUICK_SCENES = ["teddy", "Cloth3", "cones", "Rocks1"]

# The grid. It contains OpenCV's defaults (blockSize 21, uniquenessRatio 15, textureThreshold 10,
# speckleWindowSize 0) and ROS stereo_image_proc's (blockSize 15, speckleWindowSize 100).
GRID = ["uniquenessRatio=0:50:5", "blockSize=7:35:2", "textureThreshold=0:20:10",
        "speckleWindowSize=0:200:100"]
QUICK_GRID = ["uniquenessRatio=0:45:15", "blockSize=9:21:6", "textureThreshold=0:20:10",
              "speckleWindowSize=0:100:100"]
FIXED = ["speckleRange=4"]
OPENCV_DEFAULT = {"uniquenessRatio": 15, "blockSize": 21, "textureThreshold": 10,
                  "speckleWindowSize": 0}
ACTUATORS = list(OPENCV_DEFAULT)

GT = "gt-bad-2"
# gt-err-2 may rise by this much [percentage points] and still count as "not higher": the
# metric's own resolution on these scenes (a few hundred of ~150 000 pixels).
ERR_TOLERANCE = 0.25


def sweep(scene, out, grid, threads):
    folder, ndisp, _ = SCENES[scene]
    path = os.path.join(out, "sweep.csv")
    if os.path.exists(path):
        return path
    cmd = [BIN, "sweep", "--scene", os.path.join(DATA, folder), "--matcher", "opencv-bm",
           "--set", f"numDisparities={ndisp}", "--no-plot", "--out", out]
    for f in FIXED:
        cmd += ["--set", f]
    for a in grid:
        cmd += ["--actuator", a]
    if threads:
        cmd += ["--threads", str(threads)]
    run = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if run.returncode != 0:
        sys.exit(f"stereoloop sweep failed ({' '.join(cmd)}):\n{run.stderr}")
    return path


def load(folder):
    with open(os.path.join(folder, "sweep.json")) as f:
        info = json.load(f)
    with open(os.path.join(folder, "sweep.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    metrics = {m["name"]: m for m in info["metrics"]}
    roi = info["roi"][2] * info["roi"][3]
    table = {}
    for name in list(ACTUATORS) + list(metrics):
        col = []
        for r in rows:
            v = r.get(name, "")
            try:
                col.append(float(v))
            except ValueError:
                col.append(math.nan)
        table[name] = np.array(col)
    return table, metrics, roi


def scale(metric, roi):
    unit = metric["unit"]
    return 100.0 if unit == "%" else (max(1.0, roi) if unit == "points" else 1.0)


def sign(metric):
    return 1.0 if metric["direction"] == "minimize" else -1.0


def cost(table, metrics, roi, objective, constraints, reference_row):
    """objective.h's cost over every grid row. objective: [(weight, metric)];
    constraints: [(metric, ">=" | "<=", bound)] where a bound "0.5x" is relative to the
    reference row's value (tune's default constraint is relative to the start point)."""
    total = np.zeros(len(next(iter(table.values()))))
    degenerate = np.zeros_like(total, dtype=bool)
    for w, m in objective:
        v = table[m]
        degenerate |= ~np.isfinite(v)
        total += w * sign(metrics[m]) * np.nan_to_num(v) / scale(metrics[m], roi)
    for m, op, bound in constraints:
        v = table[m]
        degenerate |= ~np.isfinite(v)
        if isinstance(bound, str) and bound.endswith("x"):
            bound = float(bound[:-1]) * table[m][reference_row]
        viol = np.maximum(0.0, bound - v) if op == ">=" else np.maximum(0.0, v - bound)
        total += 10.0 * np.nan_to_num(viol) / scale(metrics[m], roi)
    total[degenerate] = 1e3
    return total


def ranks(x):
    order = np.argsort(x, kind="mergesort")
    r = np.empty(len(x))
    r[order] = np.arange(len(x))
    # Average the ranks of ties.
    sx = x[order]
    i = 0
    while i < len(sx):
        j = i
        while j + 1 < len(sx) and sx[j + 1] == sx[i]:
            j += 1
        r[order[i:j + 1]] = 0.5 * (i + j)
        i = j + 1
    return r


def spearman(a, b):
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3 or np.std(a[ok]) == 0 or np.std(b[ok]) == 0:
        return math.nan
    return float(np.corrcoef(ranks(a[ok]), ranks(b[ok]))[0, 1])


def candidates(gt_free):
    """(label, objective terms, constraints). Only metrics that exist are used."""
    have = set(gt_free)
    out = [(m, [(1.0, m)], []) for m in sorted(have)]
    if {"p8-entropy", "voxel-count"} <= have:
        out.append(("p8-entropy s.t. voxel-count>=0.5x default",
                    [(1.0, "p8-entropy")], [("voxel-count", ">=", "0.5x")]))
    signals = [m for m in ("lr-consistency", "photometric-error", "photometric-census",
                           "outlier-fraction", "uniqueness-margin", "p8-entropy") if m in have]
    if "density" in have:
        for s in signals:
            for w in (0.5, 1.0, 2.0, 4.0):
                out.append((f"density+{w:g}*{s}", [(1.0, "density"), (w, s)], []))
        for s in signals:
            for bound in (80.0, 90.0, 95.0):
                if s == "lr-consistency":
                    out.append((f"density s.t. lr-consistency>={bound:g}", [(1.0, "density")],
                                [("lr-consistency", ">=", bound)]))
            for bound in (2.0, 5.0):
                if s == "outlier-fraction":
                    out.append((f"density s.t. outlier-fraction<={bound:g}", [(1.0, "density")],
                                [("outlier-fraction", "<=", bound)]))
        pair = [s for s in ("lr-consistency", "outlier-fraction") if s in have]
        if len(pair) == 2:
            for w in (1.0, 2.0):
                out.append((f"density+{w:g}*lr-consistency+{w:g}*outlier-fraction",
                            [(1.0, "density"), (w, "lr-consistency"), (w, "outlier-fraction")],
                            []))
    return out


def default_row(table):
    ok = np.ones(len(table[ACTUATORS[0]]), dtype=bool)
    for k, v in OPENCV_DEFAULT.items():
        ok &= table[k] == v
    idx = np.flatnonzero(ok)
    if len(idx) != 1:
        sys.exit("the grid must contain OpenCV's default point exactly once")
    return int(idx[0])


def judge(table, row, ref):
    d = {k: float(table[k][row]) for k in ("gt-bad-2", "gt-err-2", "gt-density")}
    d["win"] = (d["gt-density"] > table["gt-density"][ref] and
                d["gt-err-2"] <= table["gt-err-2"][ref] + ERR_TOLERANCE)
    d["parameters"] = {k: float(table[k][row]) for k in ACTUATORS}
    return d


# The closed loop checked in step 4: the recommended objective over the four BM actuators of the
# grid, with the controller the controller study found most reliable (docs/controllers_results.md).
RECOMMENDED = {
    "objective": "density+2*lr-consistency+2*outlier-fraction",
    "actuators": ["uniquenessRatio=0:50", "blockSize=7:35", "textureThreshold=0:20",
                  "speckleWindowSize=0:200"],
    "controller": "nlopt:LN_SBPLX",
    "budget": 150,
}


def tune_recommended(scene, out):
    folder, ndisp, _ = SCENES[scene]
    if not os.path.exists(os.path.join(out, "result.json")):
        cmd = [BIN, "tune", "--scene", os.path.join(DATA, folder), "--matcher", "opencv-bm",
               "--set", f"numDisparities={ndisp}", "--objective", RECOMMENDED["objective"],
               "--controller", RECOMMENDED["controller"], "--budget",
               str(RECOMMENDED["budget"]), "--seed", "1", "--no-plot", "--out", out]
        for f in FIXED:
            cmd += ["--set", f]
        for a in RECOMMENDED["actuators"]:
            cmd += ["--actuator", a]
        run = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if run.returncode != 0:
            sys.exit(f"stereoloop tune failed ({' '.join(cmd)}):\n{run.stderr}")
    with open(os.path.join(out, "result.json")) as f:
        return json.load(f)


def fmt(v, digits=2):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    return f"{v:.{digits}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "objectives"))
    ap.add_argument("--quick", action="store_true", help="four scenes and a coarse grid")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--no-tune", action="store_true", help="skip the closed-loop check")
    args = ap.parse_args()
    scenes = QUICK_SCENES if args.quick else list(SCENES)
    grid = QUICK_GRID if args.quick else GRID

    tty = sys.stderr.isatty()
    start = time.time()
    data = {}
    for i, scene in enumerate(scenes):
        folder = os.path.join(args.out, "grid", scene)
        sweep(scene, folder, grid, args.threads)
        data[scene] = load(folder)
        if tty:
            eta = (time.time() - start) / (i + 1) * (len(scenes) - i - 1)
            sys.stderr.write(f"\r[{i + 1}/{len(scenes)}] grid {scene:<14} ETA {eta:5.0f} s")
    if tty:
        sys.stderr.write("\n")

    metrics = data[scenes[0]][1]
    gt_free = [m for m in metrics if not m.startswith("gt-")]

    # 2. Tracking.
    rho = {s: {} for s in scenes}
    for s in scenes:
        table, ms, _ = data[s]
        for m in gt_free:
            rho[s][m] = sign(ms[m]) * spearman(table[m], table[GT])

    # 3. Picks.
    cands = candidates(gt_free)
    picks = {}
    for label, objective, constraints in cands:
        picks[label] = {}
        for s in scenes:
            table, ms, roi = data[s]
            ref = default_row(table)
            c = cost(table, ms, roi, objective, constraints, ref)
            picks[label][s] = judge(table, int(np.argmin(c)), ref)
    # Two oracles. The plain one, the grid's lowest gt-bad-2, is almost always the densest map
    # (gt-bad-2 counts a missing pixel as bad), with several times the default's outliers. The
    # constrained one is the lowest gt-bad-2 among the points that win against the default (more
    # gt-density, gt-err-2 not higher): the best a GT-free objective can hope to pick.
    oracle, constrained, default = {}, {}, {}
    for s in scenes:
        table = data[s][0]
        ref = default_row(table)
        oracle[s] = judge(table, int(np.nanargmin(table[GT])), ref)
        default[s] = judge(table, ref, ref)
        wins = ((table["gt-density"] > table["gt-density"][ref]) &
                (table["gt-err-2"] <= table["gt-err-2"][ref] + ERR_TOLERANCE))
        masked = np.where(wins, table[GT], np.inf)
        constrained[s] = judge(table, int(np.argmin(masked)) if wins.any() else ref, ref)

    def split(name):
        return [s for s in scenes if SCENES[s][2] == name] or scenes

    train, test = split("train"), split("test")

    def score(label, group):
        """Mean gap to the constrained oracle [gt-bad-2 points] and wins against the default."""
        gaps = [picks[label][s][GT] - constrained[s][GT] for s in group]
        wins = sum(picks[label][s]["win"] for s in group)
        return float(np.mean(gaps)), wins

    # Wins first (the paper's promise: fewer outliers while keeping enough voxels), then the gap.
    ranked = sorted(cands, key=lambda c: (-score(c[0], train)[1], score(c[0], train)[0]))
    best = ranked[0][0]

    # Actuator sets for the best objective: the grid restricted to points where the other
    # parameters keep OpenCV's defaults.
    subsets = [("uniquenessRatio", ["uniquenessRatio"]),
               ("uniquenessRatio, blockSize", ["uniquenessRatio", "blockSize"]),
               ("uniquenessRatio, textureThreshold, speckleWindowSize",
                ["uniquenessRatio", "textureThreshold", "speckleWindowSize"]),
               ("all four", ACTUATORS)]
    best_terms = next(c for c in cands if c[0] == best)
    by_subset = {}
    for label, names in subsets:
        by_subset[label] = {}
        for s in scenes:
            table, ms, roi = data[s]
            ref = default_row(table)
            keep = np.ones(len(table[GT]), dtype=bool)
            for k, v in OPENCV_DEFAULT.items():
                if k not in names:
                    keep &= table[k] == v
            c = cost(table, ms, roi, best_terms[1], best_terms[2], ref)
            c[~keep] = np.inf
            by_subset[label][s] = judge(table, int(np.argmin(c)), ref)

    # 4. The closed loop with tune's defaults on the held-out scenes.
    loop = {}
    if not args.no_tune:
        for s in test:
            r = tune_recommended(s, os.path.join(args.out, "tune", s))
            table = data[s][0]
            ref = default_row(table)
            loop[s] = {k: r["metrics"].get(k) for k in ("gt-bad-2", "gt-err-2", "gt-density")}
            loop[s]["win"] = (loop[s]["gt-density"] > table["gt-density"][ref] and
                              loop[s]["gt-err-2"] <= table["gt-err-2"][ref] + ERR_TOLERANCE)
            loop[s]["objective"] = r.get("objective")
            loop[s]["evaluations"] = r["evaluations"]
            loop[s]["best"] = {k: r["best"][k] for k in ACTUATORS if k in r["best"]}

    # Report.
    L = []
    L.append(f"Scenes: {len(scenes)} ({len(train)} train: {', '.join(train)}; {len(test)} test: "
             f"{', '.join(test)}). Grid: {' x '.join(grid)} ({len(data[scenes[0]][0][GT])} "
             f"points per scene), opencv-bm, {', '.join(FIXED)}.\n")
    L.append("### Tracking: Spearman rank correlation with gt-bad-2 (+1 = the metric ranks the "
             "grid exactly as the ground truth does)\n")
    L.append("| metric | " + " | ".join(scenes) + " | median |")
    L.append("|---|" + "---:|" * (len(scenes) + 1))
    for m in gt_free:
        vals = [rho[s][m] for s in scenes]
        L.append(f"| {m} | " + " | ".join(fmt(v) for v in vals) +
                 f" | {fmt(float(np.nanmedian(vals)) if any(np.isfinite(vals)) else math.nan)} |")
    L.append("\n### Candidate objectives on the train scenes (ranked by wins against OpenCV's "
             "default, then by the mean gap to the constrained oracle)\n")
    L.append("| objective | mean gt-bad-2 [%] | mean gap [pts] | wins vs OpenCV default "
             "| test: mean gap | test: wins |")
    L.append("|---|---:|---:|---:|---:|---:|")
    for label, _, _ in ranked[:15] + [c for c in ranked[15:] if c[0] in
                                      ("p8-entropy", "p8-entropy s.t. voxel-count>=0.5x default")]:
        g, w = score(label, train)
        tg, tw = score(label, test)
        mean = float(np.mean([picks[label][s][GT] for s in train]))
        L.append(f"| {label} | {fmt(mean)} | {fmt(g)} | {w}/{len(train)} | {fmt(tg)} "
                 f"| {tw}/{len(test)} |")
    L.append(f"\n### The best train candidate, `{best}`, on the held-out test scenes\n")
    L.append("| scene | default gt-bad-2 | default gt-err-2 | default gt-density | pick gt-bad-2 "
             "| pick gt-err-2 | pick gt-density | constrained oracle gt-bad-2 | oracle gt-bad-2 "
             "(its gt-err-2) | win |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    for s in test:
        d, p, c, o = default[s], picks[best][s], constrained[s], oracle[s]
        L.append(f"| {s} | {fmt(d[GT])} | {fmt(d['gt-err-2'])} | {fmt(d['gt-density'])} "
                 f"| {fmt(p[GT])} | {fmt(p['gt-err-2'])} | {fmt(p['gt-density'])} "
                 f"| {fmt(c[GT])} | {fmt(o[GT])} ({fmt(o['gt-err-2'])}) "
                 f"| {'yes' if p['win'] else 'no'} |")
    L.append(f"\n### Actuator sets for `{best}` (the other parameters at OpenCV's defaults)\n")
    L.append("| actuators | train: mean gt-bad-2 | train: wins | test: mean gt-bad-2 | test: wins |")
    L.append("|---|---:|---:|---:|---:|")
    for label, _ in subsets:
        r = by_subset[label]
        L.append(f"| {label} | {fmt(float(np.mean([r[s][GT] for s in train])))} "
                 f"| {sum(r[s]['win'] for s in train)}/{len(train)} "
                 f"| {fmt(float(np.mean([r[s][GT] for s in test])))} "
                 f"| {sum(r[s]['win'] for s in test)}/{len(test)} |")
    L.append(f"\nFor reference: OpenCV's default gives a mean gt-bad-2 of "
             f"{fmt(float(np.mean([default[s][GT] for s in train])))} (train) and "
             f"{fmt(float(np.mean([default[s][GT] for s in test])))} (test); the constrained "
             f"oracle {fmt(float(np.mean([constrained[s][GT] for s in train])))} and "
             f"{fmt(float(np.mean([constrained[s][GT] for s in test])))}.")
    if loop:
        L.append(f"\n### The closed loop: `stereoloop tune --objective {RECOMMENDED['objective']} "
                 f"--controller {RECOMMENDED['controller']} --budget {RECOMMENDED['budget']}` "
                 f"over {', '.join(RECOMMENDED['actuators'])} on the test scenes\n")
        L.append("| scene | evaluations | gt-bad-2 | gt-err-2 | gt-density | default gt-bad-2 "
                 "| default gt-err-2 | default gt-density | constrained oracle gt-bad-2 "
                 "| win vs default |")
        L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
        for s in test:
            r, d = loop[s], default[s]
            L.append(f"| {s} | {r['evaluations']} | {fmt(r[GT])} | {fmt(r['gt-err-2'])} "
                     f"| {fmt(r['gt-density'])} | {fmt(d[GT])} | {fmt(d['gt-err-2'])} "
                     f"| {fmt(d['gt-density'])} | {fmt(constrained[s][GT])} "
                     f"| {'yes' if r['win'] else 'no'} |")
        wins = sum(loop[s]["win"] for s in test)
        L.append(f"\nWins against OpenCV's default: {wins}/{len(test)}; mean gt-bad-2 "
                 f"{fmt(float(np.mean([loop[s][GT] for s in test])))} (default "
                 f"{fmt(float(np.mean([default[s][GT] for s in test])))}, constrained oracle "
                 f"{fmt(float(np.mean([constrained[s][GT] for s in test])))}); median "
                 f"{fmt(float(np.median([loop[s]['evaluations'] for s in test])), 0)} "
                 f"evaluations.")
    report = "\n".join(L) + "\n"
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "report.md"), "w") as f:
        f.write(report)
    with open(os.path.join(args.out, "study.json"), "w") as f:
        json.dump({"scenes": scenes, "train": train, "test": test, "grid": grid, "rho": rho,
                   "best": best, "picks": picks, "oracle": oracle, "constrained_oracle": constrained,
                   "actuator_sets": by_subset,
                   "default": default,
                   "tune": loop}, f, indent=1, default=float)
    plot(args.out, scenes, gt_free, rho)
    print(report)


def plot(out, scenes, gt_free, rho):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    m = np.array([[rho[s][k] for s in scenes] for k in gt_free])
    fig, ax = plt.subplots(figsize=(1.0 + 0.55 * len(scenes), 1.2 + 0.4 * len(gt_free)))
    im = ax.imshow(m, cmap="RdBu", vmin=-1, vmax=1, aspect="auto")
    ax.set_xticks(range(len(scenes)), scenes, rotation=60, ha="right")
    ax.set_yticks(range(len(gt_free)), gt_free)
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            if np.isfinite(m[i, j]):
                ax.text(j, i, f"{m[i, j]:.2f}", ha="center", va="center", fontsize=7)
    fig.colorbar(im, ax=ax, label="Spearman rho with gt-bad-2 (signed)")
    ax.set_title("How well each GT-free metric ranks the BM grid like the ground truth")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "tracking.png"), dpi=110)


if __name__ == "__main__":
    main()
