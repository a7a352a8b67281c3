"""convergence.png of `stereoloop compare`: the report metric at the incumbent (lowest cost so
far) against the number of evaluations, mean over the jobs of each controller / objective, with
the baselines' means as dashed lines.

    python3 plots/compare_convergence.py out/plot_data.json convergence.png
"""
from _common import pyplot, save
from _compare import arguments, finite, val


def main():
    args, data = arguments(__doc__.split("\n\n")[0])
    plt = pyplot()
    metric = data["metric"]
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    for c in data["convergence"]:
        ys = [val(v) for v in c["curve"]]
        ax.plot(range(1, len(ys) + 1), ys, label=c["label"])
    styles = {"opencv-default": "C7", "ros-default": "C8", "oracle": "k"}
    for s in data["series"]:
        base = s["label"].split(" (")[0]  # "oracle (u+block)": one per actuator set / matcher.
        if base in styles:
            vs = [val(v) for v in s["values"].values()]
            vs = [v for v in vs if finite(v)]
            if vs:
                ax.axhline(sum(vs) / len(vs), ls="--", lw=1, color=styles[base],
                           label="%s (mean)" % s["label"])
    ax.set_xlabel("evaluations (matcher runs)")
    ax.set_ylabel("%s at the incumbent, mean over jobs" % metric)
    ax.set_title("%s: convergence" % data["title"])
    ax.legend(fontsize=7)
    save(fig, args.output)


if __name__ == "__main__":
    main()
