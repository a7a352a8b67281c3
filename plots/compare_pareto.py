"""pareto.png of `stereoloop compare`: for each oracle sweep, gt-density against gt-err-2 of
every grid point, its Pareto front (denser and fewer outliers), the oracle's, the defaults' and
each controller's pick.

    python3 plots/compare_pareto.py out/plot_data.json pareto.png
"""
import math

from _common import pyplot, save
from _compare import MARKERS, arguments, default_marker, finite, oracle_panels


def main():
    args, data = arguments(__doc__.split("\n\n")[0])
    plt = pyplot()
    metric = data["metric"]

    def draw(ax, panel):
        p = panel.p
        if "gt-density" not in panel.names or "gt-err-2" not in panel.names:
            ax.text(0.5, 0.5, "no gt-density / gt-err-2 in the grid", ha="center",
                    transform=ax.transAxes)
            return False
        dens, err = panel.column("gt-density"), panel.column("gt-err-2")
        ax.scatter(dens, err, s=8, c="0.7", label="oracle grid")
        points = sorted([(d, e) for d, e in zip(dens, err) if finite(d) and finite(e)],
                        key=lambda t: (-t[0], t[1]))
        front, best_e = [], math.inf
        for d, e in points:
            if e < best_e:
                front.append((d, e))
                best_e = e
        front.sort()
        ax.plot([f[0] for f in front], [f[1] for f in front], "-", color="C3",
                label="Pareto front")
        bm = p["best_metrics"]
        if bm.get("gt-density") is not None and bm.get("gt-err-2") is not None:
            ax.plot([bm["gt-density"]], [bm["gt-err-2"]], "*", ms=13, color="k",
                    label="oracle (%s)" % metric)
        for d in p["defaults"]:
            m = d["metrics"]
            if m.get("gt-density") is not None and m.get("gt-err-2") is not None:
                ax.plot([m["gt-density"]], [m["gt-err-2"]], default_marker(d), ms=7,
                        mfc="none", color="k", label=panel.label(d["label"]))
        for q in p["picks"]:
            m = q["metrics"]
            if m.get("gt-density") is not None and m.get("gt-err-2") is not None:
                i = panel.pick_labels.index(q["label"])
                ax.plot([m["gt-density"]], [m["gt-err-2"]], MARKERS[i % len(MARKERS)], ms=7,
                        color="C%d" % (1 + i % 8), label=panel.label(q["label"]))
        ax.set_xlabel("gt-density [%] (higher is better)")
        ax.set_ylabel("gt-err-2 [%] (lower is better)")

    save(oracle_panels(plt, data, draw), args.output)


if __name__ == "__main__":
    main()
