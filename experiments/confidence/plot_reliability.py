#!/usr/bin/python3
"""Reliability diagrams of the confidence models: predicted P against the observed share of right
pixels, per 10 bins, on the calibration and the test scenes (from the reports `train` writes).

Usage: experiments/confidence/plot_reliability.py REPORT.json [REPORT.json ...] --out PNG
"""
import argparse
import json
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("reports", nargs="+")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    fig, axes = plt.subplots(1, len(args.reports), figsize=(4.2 * len(args.reports), 4.2),
                             squeeze=False)
    for ax, path in zip(axes[0], args.reports):
        with open(path) as f:
            r = json.load(f)
        name = os.path.basename(path).replace(".report.json", "")
        ax.plot([0, 1], [0, 1], color="0.7", lw=1, label="perfect calibration")
        for split, style in (("calibration", "s--"), ("test", "o-")):
            s = r[split]
            xs = [p for p, c in zip(s["bin_predicted"], s["bin_count"]) if c > 0]
            ys = [o for o, c in zip(s["bin_observed"], s["bin_count"]) if c > 0]
            ax.plot(xs, ys, style, ms=4,
                    label=f"{split} scenes (ECE {s['ece']:.3f}, {s['pixels']} px)")
        ax.set_title(f"{name} ({r['matcher']})")
        ax.set_xlabel("predicted P(|d - gt| <= 2 px)")
        ax.set_ylabel("observed share of right pixels")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)


if __name__ == "__main__":
    main()
