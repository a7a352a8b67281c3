"""io_curves.png of `stereoloop compare`: for each oracle sweep, the report metric against the
first actuator (best over the other actuators), with each controller's pick and the defaults
marked.

    python3 plots/compare_io_curves.py out/plot_data.json io_curves.png
"""
from _common import pyplot, save
from _compare import MARKERS, arguments, better, default_marker, finite, oracle_panels


def main():
    args, data = arguments(__doc__.split("\n\n")[0])
    plt = pyplot()
    metric = data["metric"]
    minimize, direction = better(data)

    def draw(ax, panel):
        p = panel.p
        x_name = panel.names[0]
        best = {}
        for x, y in zip(panel.column(x_name), panel.column(metric)):
            if finite(y) and (x not in best or (y < best[x] if minimize else y > best[x])):
                best[x] = y
        keys = sorted(best)
        other = " (best over the other actuators)" if len(p["actuators"]) > 1 else ""
        ax.plot(keys, [best[x] for x in keys], "-o", ms=3, color="0.35",
                label="oracle grid" + other)
        for q in p["picks"]:
            x, y = q["actuators"].get(x_name), q["metrics"].get(metric)
            if x is not None and y is not None:
                i = panel.pick_labels.index(q["label"])
                ax.plot([x], [y], MARKERS[i % len(MARKERS)], ms=7, color="C%d" % (1 + i % 8),
                        label=panel.label(q["label"]))
        for d in p["defaults"]:
            x, y = d["parameters"].get(x_name), d["metrics"].get(metric)
            if x is not None and y is not None:
                ax.plot([x], [y], default_marker(d), ms=7, mfc="none", color="k",
                        label=panel.label(d["label"]))
        ax.set_xlabel(x_name)
        ax.set_ylabel("%s (%s is better)" % (metric, direction))

    save(oracle_panels(plt, data, draw), args.output)


if __name__ == "__main__":
    main()
