#!/usr/bin/env python3
"""Compares controllers on a few scenes with the stereoloop Python bindings.

Each controller tunes the same actuators of the same matcher on each scene with the same budget
and objective; the script writes compare_controllers.json (the result of every run) and
compare_controllers.png (best cost so far against matcher runs, one panel per scene).

    PYTHONPATH=build/python python3 experiments/python/compare_controllers.py --out out/compare-py
    ... --quick     (two small synthetic scenes, three controllers, budget 12: the CI check)

Real scenes need the data folder (STEREOLOOP_DATA); the default set is synthetic only.
"""
import argparse
import json
import os
import pathlib
import sys

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt  # noqa: E402

import stereoloop  # noqa: E402

FULL_SCENES = ["synthetic:width=320,height=240,seed=1", "synthetic:width=320,height=240,seed=2",
               "synthetic:width=320,height=240,seed=3"]
QUICK_SCENES = ["synthetic:width=160,height=120,seed=1", "synthetic:width=160,height=120,seed=2"]
FULL_CONTROLLERS = ["es", "sweep", "nlopt:LN_SBPLX", "ceres-surrogate"]
QUICK_CONTROLLERS = ["es", "sweep", "nlopt:LN_SBPLX"]


def best_so_far(trace):
    """Best cost after each matcher run (memo hits do not count as runs)."""
    out, best = [], float("inf")
    for t in trace:
        if t["cached"]:
            continue
        best = min(best, t["cost"])
        out.append(best)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="output folder (created)")
    ap.add_argument("--quick", action="store_true", help="small scenes and budget (CI)")
    ap.add_argument("--budget", type=int, default=None, help="matcher runs per controller")
    ap.add_argument("--objective", default="0.7*p8-entropy+0.3*gt-bad-2",
                    help="cost to minimise (default uses the synthetic ground truth)")
    ap.add_argument("--controllers", nargs="*", default=None)
    args = ap.parse_args(argv)

    scenes = QUICK_SCENES if args.quick else FULL_SCENES
    controllers = args.controllers or (QUICK_CONTROLLERS if args.quick else FULL_CONTROLLERS)
    budget = args.budget or (12 if args.quick else 60)
    known = set(stereoloop.plugins()["controllers"])
    controllers = [c for c in controllers if c in known]
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    runs = []
    fig, axes = plt.subplots(1, len(scenes), figsize=(4.5 * len(scenes), 3.6), squeeze=False)
    for ax, spec in zip(axes[0], scenes):
        scene = stereoloop.load_scene(spec)
        for controller in controllers:
            # The sweep evaluates an evenly spread subset of the grid that fits the budget.
            options = {"allow_partial": "true"} if controller == "sweep" else {}
            r = stereoloop.tune(scene, matcher="opencv-bm",
                                parameters={"numDisparities": 48, "blockSize": 11},
                                actuators={"uniquenessRatio": (0, 60), "blockSize": (5, 31)},
                                objective=args.objective, controller=controller,
                                options=options, budget=budget,
                                seed=1)
            curve = best_so_far(r.pop("trace"))
            runs.append({"scene": spec, "controller": controller, "cost": r["cost"],
                         "evaluations": r["evaluations"], "best": r["best_actuators"],
                         "metrics": r["metrics"], "curve": curve})
            ax.plot(range(1, len(curve) + 1), curve, label=controller)
            print(f"{spec:45s} {controller:18s} cost {r['cost']:.4f} after "
                  f"{r['evaluations']} runs: {r['best_actuators']}")
        ax.set_title(spec.replace("synthetic:", "synthetic "), fontsize=9)
        ax.set_xlabel("matcher runs")
        ax.set_ylabel("best cost so far")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(f"opencv-bm, {args.objective}, budget {budget}", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "compare_controllers.png", dpi=110)
    (out / "compare_controllers.json").write_text(json.dumps(
        {"objective": args.objective, "budget": budget, "controllers": controllers,
         "scenes": scenes, "runs": runs}, indent=2) + "\n")
    print(f"wrote {out}/compare_controllers.json, compare_controllers.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
