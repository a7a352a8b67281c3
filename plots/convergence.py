"""convergence.png of `stereoloop tune`: the cost of every plant call (memo hits hollow,
degenerate costs as crosses on a band at the top, so they do not squash the axis) and the best
cost so far, against the evaluation index.

    python3 plots/convergence.py out/trace.csv convergence.png --title "my run"
"""
import csv
import math

from _common import fail, parser, pyplot, save


def main():
    p = parser(__doc__.split("\n\n")[0], "trace.csv (columns index, cost, cached, ...)")
    p.add_argument("--title", default="", help="the figure's title")
    p.add_argument("--degenerate-cost", type=float, default=1e3,
                   help="the objective's degenerate cost; costs >= half of it are drawn on the "
                        "top band (default 1000)")
    args = p.parse_args()
    plt = pyplot()

    with open(args.input, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        fail("the trace is empty")
    bad = 0.5 * args.degenerate_cost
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
        ax.plot(cx, cy, "o", markersize=3.5, mfc="none", color="tab:gray",
                label="cost (memo hit)")
    dx = [i for i, c in zip(idx, cost) if c >= bad]
    if dx:
        ax.plot(dx, [top] * len(dx), "x", color="tab:red",
                label="degenerate (cost %g)" % args.degenerate_cost)
    ax.step(idx, best, where="post", color="black", linewidth=1.5, label="best so far")
    ax.set_ylim(lo - pad, top + pad)
    ax.set_xlabel("evaluation (plant call)")
    ax.set_ylabel("cost (lower is better)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(args.title, fontsize=10)
    save(fig, args.output)


if __name__ == "__main__":
    main()
