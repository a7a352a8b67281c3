#!/usr/bin/python3
"""Study 6: the expected-error objective of the learned confidence against the earlier GT-free
objectives, for BM and SGBM, judged by ground truth on scenes the model was not trained on.

Usage: experiments/confidence/study.py [--out DIR] [--family bm|sgbm ...] [--quick] [--no-tune]
                                        [--controller NAME] [--scenes all|training|test]
                                        [--loop "TUNE FLAGS"]

1. Grid. Per scene and family, one `stereoloop sweep` over a grid of the family's actuators
   records every metric (GT-free, the confidence's predictions, GT) at every point; the
   baselines (OpenCV's default BM; OpenCV's sample SGBM and ROS 2 stereo_image_proc's SGBM) are
   run with `stereoloop match`.
2. Prediction. Per scene: Spearman's rank correlation of predicted-bad-2 with gt-bad-2 over the
   grid, and predicted-err-2 against gt-err-2 at the baseline.
3. Picks. Each candidate objective picks its minimum of the grid; a pick *dominates* the baseline
   when its gt-density is not lower and its gt-err-2 at most 0.25 points higher. The constrained
   oracle is the least gt-bad-2 among the grid points that dominate the baseline.
4. Closed loop (unless --no-tune): `stereoloop tune --preset` with the family's expected-error
   preset (bm-expected-error, tune's default for BM; sgbm-expected-error) on every scene, judged
   the same way.

The split (scenes.py) was fixed before any result: FIT and CALIBRATION trained the model, TEST
judges it. A loop is chosen on the training scenes (`--scenes training --loop "--objective ...
--constraint ..."`: flags added to the preset's `tune`) and then judged on the test scenes. Writes OUT/report.md and OUT/study.json; prints the report.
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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                "objectives"))
from scenes import CALIBRATION, DATA, FIT, ROOT, SCENES, TEST  # noqa: E402
from run import spearman  # noqa: E402  Study 1's rank correlation (ties averaged).

BIN = os.path.join(os.environ.get("BUILD_DIR", os.path.join(ROOT, "build")), "bin", "stereoloop")
ERR_TOLERANCE = 0.25  # gt-err-2 may rise this much [points] and still count as not higher.

FAMILIES = {
    "bm": {
        "matcher": "opencv-bm",
        # 432 points; OpenCV's default (blockSize 21, uniquenessRatio 15 is not on it: the
        # baseline is a `match` of its own).
        "grid": ["uniquenessRatio=0:50:10", "blockSize=7:35:4", "textureThreshold=0:20:10",
                 "speckleWindowSize=0:200:100"],
        "quick_grid": ["uniquenessRatio=0:45:15", "blockSize=9:21:6",
                       "textureThreshold=0:20:10", "speckleWindowSize=0:100:100"],
        "fixed": {"speckleRange": 4},
        "preset": "bm-expected-error",
        "baselines": {"opencv-default": {}},
    },
    "sgbm": {
        "matcher": "opencv-sgbm",
        # 64 points around OpenCV's sample (which is on it).
        "grid": ["blockSize=3:9:2", "P1=200:800:600", "P2=800:3200:2400",
                 "uniquenessRatio=0:10:10", "speckleWindowSize=0:100:100"],
        "scenes": TEST,  # SGBM runs 10-50x longer than BM: the test scenes only.
        "preset": "sgbm-expected-error",  # At tune's default budget (200), as BM's.
        "quick_grid": ["blockSize=3:7:4", "P1=50:800:750", "P2=800:3200:2400",
                       "uniquenessRatio=0:10:10", "speckleWindowSize=0:100:100"],
        "fixed": {"speckleRange": 2, "disp12MaxDiff": 1, "preFilterCap": 63},
        # samples/cpp/stereo_match.cpp for grey images (speckleRange 2: the sample's 32 is
        # beyond stereoloop's bound), and ROS 2 stereo_image_proc's disparity node defaults.
        "baselines": {
            "opencv-sample": {"blockSize": 5, "P1": 200, "P2": 800, "uniquenessRatio": 10,
                              "speckleWindowSize": 100, "speckleRange": 2, "disp12MaxDiff": 1,
                              "preFilterCap": 63, "mode": 0},
            "ros2-default": {"blockSize": 15, "P1": 200, "P2": 400, "uniquenessRatio": 15,
                             "speckleWindowSize": 100, "speckleRange": 4, "disp12MaxDiff": 0,
                             "preFilterCap": 31, "mode": 0},
        },
    },
}

GT_KEYS = ("gt-bad-2", "gt-err-2", "gt-density")


def run(cmd):
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{r.stderr}")


def scene_args(scene, family, extra=None):
    folder, ndisp = SCENES[scene]
    args = ["--scene", os.path.join(DATA, folder), "--matcher", FAMILIES[family]["matcher"],
            "--set", f"numDisparities={ndisp}"]
    for k, v in dict(FAMILIES[family]["fixed"], **(extra or {})).items():
        args += ["--set", f"{k}={v:g}"]
    return args


def sweep(scene, family, out, quick):
    path = os.path.join(out, "sweep.csv")
    if not os.path.exists(path):
        grid = FAMILIES[family]["quick_grid" if quick else "grid"]
        cmd = [BIN, "sweep"] + scene_args(scene, family) + ["--no-plot", "--out", out]
        for a in grid:
            cmd += ["--actuator", a]
        run(cmd)
    with open(os.path.join(out, "sweep.json")) as f:
        info = json.load(f)
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    table = {}
    for name in rows[0].keys():
        col = []
        for r in rows:
            try:
                col.append(float(r[name]))
            except (TypeError, ValueError):
                col.append(math.nan)
        table[name] = np.array(col)
    return table, {m["name"]: m for m in info["metrics"]}


def match(scene, family, params, out):
    path = os.path.join(out, "metrics.json")
    if not os.path.exists(path):
        run([BIN, "match"] + scene_args(scene, family, params) + ["--out", out])
    with open(path) as f:
        m = json.load(f)
    values = m.get("metrics", m)
    return {k: (v if isinstance(v, (int, float)) else math.nan) for k, v in values.items()}


CONTROLLER = ""  # --controller: replaces the preset's controller in the closed loops.
LOOP = []  # --loop: more tune flags (e.g. --objective/--constraint) over the preset's.
BUDGET = 0  # --budget: the closed loops' budget instead of tune's default (200).


def tune_flags():
    """What --budget, --controller and --loop add to the preset's `tune`."""
    return ((["--budget", str(BUDGET)] if BUDGET else []) +
            (["--controller", CONTROLLER] if CONTROLLER else []) + LOOP)


def tune_label():
    """The closed loop's name in folders and tables, after the preset's."""
    return " ".join(tune_flags())


def tune_folder():
    label = tune_label()
    return "tune" + ("-" + "".join(c if c.isalnum() or c in "=<>.-" else "_" for c in label)
                     if label else "")


def tune(scene, family, out):
    path = os.path.join(out, "result.json")
    if not os.path.exists(path):
        run([BIN, "tune"] + scene_args(scene, family) +
            ["--preset", FAMILIES[family]["preset"], "--seed", "1", "--no-plot", "--out", out] +
            tune_flags())
    with open(path) as f:
        return json.load(f)


def dominates(point, base):
    return (point["gt-density"] >= base["gt-density"] and
            point["gt-err-2"] <= base["gt-err-2"] + ERR_TOLERANCE)


def candidates(table, start=None):
    """(label, cost over the grid rows). Costs follow objective.h: % / 100, fractions / 1, and a
    violated constraint adds 10 x its normalised violation. `start`: the start point's metrics,
    for constraints relative to it."""
    def col(m):
        v = table.get(m)
        return np.where(np.isfinite(v), v, np.inf) if v is not None else None
    out = []
    pb, pe = col("predicted-bad-2"), col("predicted-err-2")
    if pb is not None:
        out.append(("predicted-bad-2", pb / 100))
        for lam in (1, 2, 4, 8, 16):
            out.append((f"predicted-bad-2+{lam:g}*predicted-err-2", pb / 100 + lam * pe / 100))
        if start is not None:
            for margin in (0.0, 0.5, 1.0):
                bound = start["predicted-err-2"] + margin
                out.append((f"predicted-bad-2 s.t. predicted-err-2<=start+{margin:g}",
                            pb / 100 + 10 * np.maximum(0, pe - bound) / 100))
    dens, lr, of = col("density"), col("lr-consistency"), col("outlier-fraction")
    if dens is not None and lr is not None and of is not None:
        out.append(("density+2*lr-consistency+2*outlier-fraction (bm-recommended)",
                    -dens / 100 - 2 * lr + 2 * of))
    if col("p8-entropy") is not None:
        out.append(("p8-entropy", col("p8-entropy")))
    if dens is not None:
        out.append(("density", -dens / 100))
    return out


def fmt(v, d=2):
    return "n/a" if v is None or not math.isfinite(v) else f"{v:.{d}f}"


def study_family(family, scenes, out, quick, do_tune):
    fam = FAMILIES[family]
    res = {}
    t0 = time.time()
    for i, scene in enumerate(scenes):
        table, _ = sweep(scene, family, os.path.join(out, family, "grid", scene), quick)
        bases = {b: match(scene, family, p, os.path.join(out, family, "baseline", b, scene))
                 for b, p in fam["baselines"].items()}
        r = {"baselines": {b: {k: v.get(k, math.nan) for k in GT_KEYS + ("predicted-bad-2",
                                                                          "predicted-err-2")}
                           for b, v in bases.items()}}
        r["spearman"] = spearman(table["predicted-bad-2"], table["gt-bad-2"])
        base = r["baselines"][next(iter(fam["baselines"]))]
        ok = np.array([dominates({k: table[k][j] for k in GT_KEYS}, base)
                       for j in range(len(table["gt-bad-2"]))])
        r["constrained_oracle"] = float(np.min(table["gt-bad-2"][ok])) if ok.any() else math.nan
        r["oracle"] = float(np.nanmin(table["gt-bad-2"]))
        r["picks"] = {}
        for label, c in candidates(table, base):
            j = int(np.argmin(c))
            p = {k: float(table[k][j]) for k in GT_KEYS}
            p["dominates"] = {b: dominates(p, v) for b, v in r["baselines"].items()}
            r["picks"][label] = p
        if do_tune:
            t = tune(scene, family, os.path.join(out, family, tune_folder(), scene))
            best = t.get("metrics", {})
            p = {k: best.get(k, math.nan) for k in GT_KEYS}
            p = {k: (v if isinstance(v, (int, float)) else math.nan) for k, v in p.items()}
            p["dominates"] = {b: dominates(p, v) for b, v in r["baselines"].items()}
            p["evaluations"] = t.get("evaluations")
            p["objective"] = t.get("objective")
            r["tune"] = p
        res[scene] = r
        done = i + 1
        left = (time.time() - t0) / done * (len(scenes) - done)
        if sys.stderr.isatty():
            print(f"\r{family}: {done}/{len(scenes)} scenes, about {left:.0f} s left", end="",
                  file=sys.stderr, flush=True)
    if sys.stderr.isatty():
        print(file=sys.stderr)
    return res


def report(family, res, lines):
    fam = FAMILIES[family]
    # The scenes judged: the test scenes, or (--scenes training) the training scenes.
    test = [s for s in TEST if s in res] or list(res)
    split = "test" if set(test) <= set(TEST) else "training"
    lines.append(f"\n### {family} ({fam['matcher']})\n")
    judged = ("Test scenes (not used in training)" if split == "test" else
              "Training scenes (the model was fitted on them: for choosing a loop, not judging it)")
    lines.append(f"{judged}: {', '.join(test)}.\n")
    lines.append("| scene | split | Spearman(predicted-bad-2, gt-bad-2) | " +
                 " | ".join(f"{b}: predicted-err-2 / gt-err-2" for b in fam["baselines"]) + " |")
    lines.append("|---|---|---|" + "---|" * len(fam["baselines"]))
    for s, r in res.items():
        split = "test" if s in TEST else "training"
        cells = [f"{fmt(v['predicted-err-2'])} / {fmt(v['gt-err-2'])}"
                 for v in r["baselines"].values()]
        lines.append(f"| {s} | {split} | {fmt(r['spearman'])} | " + " | ".join(cells) + " |")
    rho = [res[s]["spearman"] for s in test]
    gaps = {b: [abs(res[s]["baselines"][b]["predicted-err-2"] - res[s]["baselines"][b]["gt-err-2"])
                for s in test] for b in fam["baselines"]}
    lines.append(f"\n{split.capitalize()} scenes: median Spearman {fmt(float(np.nanmedian(rho)))}; mean "
                 "|predicted-err-2 - gt-err-2| at the baseline " +
                 ", ".join(f"{b} {fmt(float(np.nanmean(g)))} points" for b, g in gaps.items()) + ".\n")
    first = next(iter(fam["baselines"]))
    labels = list(next(iter(res.values()))["picks"])
    if "tune" in next(iter(res.values())):
        labels.append(f"tune --preset {fam['preset']}" + (f" {tune_label()}" if tune_label() else ""))
    lines.append(f"| objective (grid pick) | {split}: dominates {first} | {split}: mean gt-bad-2 | "
                 f"{split}: mean gt-err-2 | {split}: mean gt-density |")
    lines.append("|---|---|---|---|---|")
    for label in labels:
        picks = [res[s]["tune"] if label.startswith("tune") else res[s]["picks"][label]
                 for s in test]
        wins = sum(p["dominates"][first] for p in picks)
        lines.append(f"| {label} | {wins}/{len(test)} | "
                     f"{fmt(float(np.nanmean([p['gt-bad-2'] for p in picks])))} | "
                     f"{fmt(float(np.nanmean([p['gt-err-2'] for p in picks])))} | "
                     f"{fmt(float(np.nanmean([p['gt-density'] for p in picks])))} |")
    b = [res[s]["baselines"][first] for s in test]
    lines.append(f"| baseline {first} | - | {fmt(float(np.nanmean([v['gt-bad-2'] for v in b])))} | "
                 f"{fmt(float(np.nanmean([v['gt-err-2'] for v in b])))} | "
                 f"{fmt(float(np.nanmean([v['gt-density'] for v in b])))} |")
    lines.append(f"| constrained oracle | - | "
                 f"{fmt(float(np.nanmean([res[s]['constrained_oracle'] for s in test])))} | | |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "confidence"))
    ap.add_argument("--family", action="append", choices=sorted(FAMILIES))
    ap.add_argument("--quick", action="store_true", help="three scenes and coarse grids")
    ap.add_argument("--no-tune", action="store_true")
    ap.add_argument("--controller", default="",
                    help="run the closed loops with this controller instead of the preset's "
                         "(e.g. bayes); the grids are shared")
    ap.add_argument("--scenes", choices=["all", "training", "test"], default="all",
                    help="all (default; SGBM runs on the test scenes only), the training scenes "
                         "(to choose a loop) or the test scenes")
    ap.add_argument("--budget", type=int, default=0,
                    help="the closed loops' evaluation budget (default: tune's, 200)")
    ap.add_argument("--loop", default="",
                    help="more `tune` flags over the preset's, e.g. \"--objective predicted-bad-2 "
                         "--constraint predicted-wrong-2<=start\"")
    args = ap.parse_args()
    global BUDGET, CONTROLLER, LOOP
    CONTROLLER = args.controller
    LOOP = args.loop.split()
    BUDGET = args.budget
    scenes = ["teddy", "cones", "Rocks1"] if args.quick else list(SCENES)
    if args.scenes != "all":
        scenes = [s for s in scenes if (s in TEST) == (args.scenes == "test")]
    lines = ["## Study 6: the learned confidence and the expected-error objective\n",
             f"Split (experiments/confidence/scenes.py, fixed before any result): training "
             f"{', '.join(FIT + CALIBRATION)} (the stumps on all of them, the calibration cross-"
             f"fitted, leave one scene out); test {', '.join(TEST)}."]
    study = {}
    for family in args.family or sorted(FAMILIES):
        fam_scenes = scenes if args.scenes != "all" else (
            [s for s in scenes if s in FAMILIES[family].get("scenes", scenes)] or scenes)
        study[family] = study_family(family, fam_scenes, args.out, args.quick, not args.no_tune)
        report(family, study[family], lines)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "study.json"), "w") as f:
        json.dump(study, f, indent=1)
    text = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, "report.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
