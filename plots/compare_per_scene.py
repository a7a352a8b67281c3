"""per_scene.png of `stereoloop compare`: bars of the report metric per scene for each baseline,
the oracle and each controller / objective (mean over seeds).

    python3 plots/compare_per_scene.py out/plot_data.json per_scene.png
"""
from _common import pyplot, save
from _compare import arguments, better, val


def main():
    args, data = arguments(__doc__.split("\n\n")[0])
    plt = pyplot()
    metric = data["metric"]
    scenes, series = data["scenes"], data["series"]
    n = max(1, len(series))
    width = 0.8 / n
    # Wide enough for the bars, but no wider than a page can show (thin bars beyond that).
    fig, ax = plt.subplots(figsize=(min(16.0, max(6.0, 0.3 * n * len(scenes) + 3.0)), 4.8))
    colours = plt.get_cmap("tab20" if n > 10 else "tab10")
    for i, s in enumerate(series):
        xs = [j + (i - (n - 1) / 2.0) * width for j in range(len(scenes))]
        ax.bar(xs, [val(s["values"].get(sc)) for sc in scenes], width, label=s["label"],
               color=colours(i % colours.N))
    ax.set_xticks(range(len(scenes)))
    ax.set_xticklabels(scenes, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("%s (%s is better)" % (metric, better(data)[1]))
    ax.set_title("%s: %s per scene" % (data["title"], metric))
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    save(fig, args.output)


if __name__ == "__main__":
    main()
