"""sweep.png of `stereoloop sweep` (the paper's Fig. 7): one panel per metric against the first
actuator, one line per combination of the other actuators' values, the best point starred.

    python3 plots/sweep.py out/sweep.csv sweep.png --actuators 1 \
        --metric p8-entropy bits minimize --metric gt-density % maximize --title "my sweep"
"""
import csv
import math

from _common import fail, number, parser, pyplot, save


def main():
    p = parser(__doc__.split("\n\n")[0], "sweep.csv: actuator columns first, then metric columns")
    p.add_argument("--actuators", type=int, default=1,
                   help="how many leading columns are actuators (>= 1; default 1)")
    p.add_argument("--metric", nargs=3, action="append", required=True,
                   metavar=("NAME", "UNIT", "DIRECTION"),
                   help="a metric column to plot, its unit ('' for none) and minimize or "
                        "maximize; once per panel, in order")
    p.add_argument("--title", default="", help="the figure's title")
    args = p.parse_args()
    plt = pyplot()

    n_act = args.actuators
    with open(args.input, newline="") as f:
        table = list(csv.reader(f))
    header, rows = table[0], table[1:]

    x_name, others = header[0], header[1:n_act]
    groups = {}
    for row in rows:
        groups.setdefault(tuple(row[1:n_act]), []).append(row)
    keys = sorted(groups, key=lambda k: [number(v) for v in k])

    metrics = [m for m in args.metric if m[0] in header]
    if not metrics:
        fail("no metric column to plot")
    cols = min(3, len(metrics))
    nrows = (len(metrics) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(4.8 * cols, 3.6 * nrows), squeeze=False)
    for i, (name, unit, direction) in enumerate(metrics):
        ax = axes[i // cols][i % cols]
        j = header.index(name)
        for key in keys:
            pts = sorted((number(r[0]), number(r[j])) for r in groups[key])
            label = ", ".join("%s=%s" % kv for kv in zip(others, key)) or None
            ax.plot([q[0] for q in pts], [q[1] for q in pts], marker="o", markersize=3,
                    label=label)
        finite = [(number(r[0]), number(r[j])) for r in rows if math.isfinite(number(r[j]))]
        if finite:
            pick = max if direction == "maximize" else min
            bx, by = pick(finite, key=lambda q: q[1])
            ax.plot([bx], [by], marker="*", color="black", markersize=11, linestyle="none",
                    label="best")
        better = "higher" if direction == "maximize" else "lower"
        shown_unit = " [%s]" % unit if unit else ""
        ax.set_title(name, fontsize=10)
        ax.set_xlabel(x_name)
        ax.set_ylabel("%s%s (%s is better)" % (name, shown_unit, better), fontsize=8)
        ax.grid(alpha=0.3)
        if len(keys) <= 10:
            ax.legend(fontsize=7)
    for k in range(len(metrics), nrows * cols):
        axes[k // cols][k % cols].axis("off")
    fig.suptitle(args.title, fontsize=11)
    save(fig, args.output)


if __name__ == "__main__":
    main()
