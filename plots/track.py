"""track.png of `stereoloop track`: per frame, one panel per actuator, one for the cost and one
for a ground-truth metric, each closed loop (the columns as named) against open loop (the same
names prefixed fixed_).

    python3 plots/track.py out/track.csv track.png --actuator uniquenessRatio \
        --gt-metric gt-err-2 --title "my track"
"""
import csv
import math

from _common import fail, number, parser, pyplot, save


def main():
    p = parser(__doc__.split("\n\n")[0], "track.csv (columns frame, then the panels' columns)")
    p.add_argument("--actuator", action="append", default=[],
                   help="an actuator column to draw, once per actuator")
    p.add_argument("--gt-metric", default="",
                   help="a ground-truth metric column for the last panel (default: none)")
    p.add_argument("--title", default="", help="the figure's title")
    p.add_argument("--degenerate-cost", type=float, default=1e3,
                   help="the objective's degenerate cost; costs >= half of it are not drawn "
                        "(default 1000)")
    args = p.parse_args()
    plt = pyplot()

    with open(args.input, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        fail("the track is empty")

    frames = [int(r["frame"]) for r in rows]
    panels = [(a, a) for a in args.actuator] + [("cost", "cost (lower is better)")]
    if args.gt_metric:
        panels.append((args.gt_metric, args.gt_metric + " (ground truth)"))
    fig, axes = plt.subplots(len(panels), 1, figsize=(7.5, 2.4 * len(panels)), sharex=True,
                             squeeze=False)
    bad = 0.5 * args.degenerate_cost
    for ax, (column, label) in zip(axes[:, 0], panels):
        for prefix, style, name in (("", "-o", "closed loop"),
                                    ("fixed_", "--", "open loop (fixed)")):
            values = [number(r.get(prefix + column, "")) for r in rows]
            if column == "cost":
                values = [v if v < bad else math.nan for v in values]
            ax.plot(frames, values, style, markersize=3, label=name)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    axes[-1, 0].set_xlabel("frame")
    fig.suptitle(args.title, fontsize=10)
    save(fig, args.output)


if __name__ == "__main__":
    main()
