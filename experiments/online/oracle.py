#!/usr/bin/env python3
"""Study 7's oracle on the tuning scenes: where the gains of an online loop on fast-bm are.

On the first and the last frame of every schedule of experiments/online/run.py, over the tuning
scenes (teddy, Aloe, Monopoly, Bowling1; never the test scenes), a grid of blockSize 15..25 x
speckleWindowSize {0, 50, 100, 200} (speckleRange 4) x uniquenessRatio (9 values over 0..50) x
textureThreshold {0, 5, 10, 15, 20} is measured with stereoloop.Plant (the engine of tune and
track), ground truth and bm-online's GT-free metrics at every point. It reports:

  - per subset of the grid (the decision axes at OpenCV's blockSize 21, plus the speckle filter,
    plus blockSize), the oracle's mean gain: the least gt-bad-2 among points whose gt-err-2 is no
    higher than the open loop's, less the open loop's gt-bad-2, over the frames;
  - per blockSize step away from 21 (at OpenCV's decisions), the mean change of
    search-predicted-err-2 and of gt-err-2: how the confidence model's error estimate follows
    the block.

Usage: experiments/online/oracle.py [--out DIR]. About 3 minutes on 2 cores. Writes
OUT/oracle.md and OUT/grid.json (atomically); needs the Python module (build/python).
"""
import argparse
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.environ.get("STEREOLOOP_DATA", os.path.join(ROOT, "..", "shared", "data"))
BUILD = os.environ.get("BUILD_DIR", os.path.join(ROOT, "build"))
sys.path.insert(0, os.path.join(BUILD, "python"))
sys.path.insert(0, os.path.join(ROOT, "experiments", "confidence"))
import importlib.util  # noqa: E402

import stereoloop  # noqa: E402
from scenes import SCENES  # noqa: E402

# Study 7's script (its schedules, tuning scenes and helpers), under a name of its own: Study 4's
# script, which it imports, is also called run.py.
_spec = importlib.util.spec_from_file_location(
    "online_study", os.path.join(ROOT, "experiments", "online", "run.py"))
online = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(online)
SCHEDULES, TUNING_SCENES, schedule_text = online.SCHEDULES, online.TUNING_SCENES, online.schedule_text
mean, write_atomically = online.mean, online.write_atomically

FRAMES = 15  # As the study's sequences; frames 0 and FRAMES - 1 are measured.
BLOCKS = [15, 17, 19, 21, 23, 25]
WINDOWS = [0, 50, 100, 200]
RATIOS = [0, 6, 12, 15, 18, 25, 31, 37, 50]  # The 9-value grid over 0..50, and OpenCV's 15.
TEXTURES = [0, 5, 10, 15, 20]
START = (21, 0, 15, 10)  # OpenCV's blockSize, speckleWindowSize, uniquenessRatio, texture.
SUBSETS = [
    ("uniquenessRatio x textureThreshold at blockSize 21", lambda p: p[0] == 21 and p[1] == 0),
    ("... and speckleWindowSize", lambda p: p[0] == 21),
    ("... and blockSize 19..23", lambda p: p[0] in (19, 21, 23)),
    ("... and blockSize 15..25", lambda p: True),
]


def measure(scene, schedule, t):
    folder, ndisp = SCENES[scene]
    frame = stereoloop.load_scene(os.path.join(DATA, folder)).frame(schedule, t)
    plant = stereoloop.Plant(
        frame, matcher="fast-bm", parameters={"numDisparities": ndisp, "speckleRange": 4},
        actuators=["uniquenessRatio=0:50", "textureThreshold=0:20", "blockSize=7:35",
                   "speckleWindowSize=0:200"],
        objective="search-predicted-bad-2",
        constraints=["search-predicted-wrong-2<=start", "search-predicted-err-2<=start"])
    rows = []
    for bs in BLOCKS:
        for w in WINDOWS:
            for u in RATIOS:
                for tex in TEXTURES:
                    m = plant.evaluate({"blockSize": bs, "speckleWindowSize": w,
                                        "uniquenessRatio": u, "textureThreshold": tex})["metrics"]
                    rows.append([bs, w, u, tex, m["gt-bad-2"], m["gt-err-2"],
                                 m["search-predicted-err-2"]])
    return rows


def report(grid):
    lines = ["Oracle over the grid, tuning scenes " + ", ".join(TUNING_SCENES) +
             f", frames 0 and {FRAMES - 1} of each schedule ({len(grid)} frames).", "",
             "| grid | mean oracle gain in gt-bad-2 [points] (gt-err-2 no higher than the open "
             "loop's) | frames with a gain |", "|---|---:|---:|"]
    for name, keep in SUBSETS:
        gains = []
        for rows in grid.values():
            start = next(r for r in rows if tuple(r[:4]) == START)
            ok = [r for r in rows if keep(r) and r[5] <= start[5]]
            gains.append(min(r[4] for r in ok) - start[4])
        lines.append(f"| {name} | {mean(gains):.2f} | {sum(g < 0 for g in gains)}/{len(gains)} |")
    lines += ["", "| blockSize | mean change of search-predicted-err-2 [points] | mean change of "
              "gt-err-2 [points] |", "|---:|---:|---:|"]
    for bs in BLOCKS:
        predicted, true = [], []
        for rows in grid.values():
            start = next(r for r in rows if tuple(r[:4]) == START)
            here = next(r for r in rows if tuple(r[:4]) == (bs, 0, 15, 10))
            predicted.append(here[6] - start[6])
            true.append(here[5] - start[5])
        lines.append(f"| {bs} | {mean(predicted):+.2f} | {mean(true):+.2f} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "online_oracle"))
    args = ap.parse_args()
    jobs = [(s, n, t) for s in TUNING_SCENES for n in SCHEDULES for t in (0, FRAMES - 1)]
    progress, grid = online.Progress(len(jobs)), {}
    for scene, name, t in jobs:
        grid[f"{scene}/{name}/{t}"] = measure(scene, schedule_text(name, FRAMES), t)
        progress.advance(f"{scene}, {name}, frame {t}")
    progress.done()
    os.makedirs(args.out, exist_ok=True)
    write_atomically(os.path.join(args.out, "grid.json"), json.dumps(grid))
    text = report(grid)
    write_atomically(os.path.join(args.out, "oracle.md"), text)
    print(text)


if __name__ == "__main__":
    main()
