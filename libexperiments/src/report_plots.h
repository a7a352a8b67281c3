// The matplotlib script behind the plots of `stereoloop compare` (run through RunPlot).
#pragma once

namespace stereoloop::experiments {

// Reads plot_data.json (report.cc writes it) and draws spec["kind"]:
//  - "per_scene": bars of the report metric per scene for each baseline, the oracle and each
//    controller / objective (mean over seeds);
//  - "convergence": the report metric at the incumbent (lowest cost so far) against the number
//    of evaluations, mean over the jobs of each controller / objective, with the baselines' means
//    as dashed lines;
//  - "io_curves": for each oracle sweep, the report metric against the first actuator (best over
//    the other actuators), with each controller's pick and the defaults marked;
//  - "pareto": for each oracle sweep, gt-density against gt-err-2 of every grid point, its Pareto
//    front (denser and fewer outliers), the oracle's, the defaults' and each controller's pick.
inline constexpr const char* kComparePlotScript = R"PY(
with open(csv_path) as f:
    data = json.load(f)
kind = spec["kind"]
metric = data["metric"]
minimize = data["direction"] == "minimize"
better = "lower" if minimize else "higher"
markers = ["o", "^", "v", "D", "P", "X", "<", ">", "h", "p"]

def val(x):
    return math.nan if x is None else float(x)

def finite(v):
    return not math.isnan(v)

def default_marker(d):
    return "s" if d["label"] == "opencv-default" else "h"

if kind == "per_scene":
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
    ax.set_ylabel("%s (%s is better)" % (metric, better))
    ax.set_title("%s: %s per scene" % (data["title"], metric))
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
elif kind == "convergence":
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
else:
    panels = data["oracles"][:12]
    cols = min(3, len(panels))
    rows = (len(panels) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.2 * rows), squeeze=False)
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for k, p in enumerate(panels):
        ax = axes.flat[k]
        names, table = p["grid"]["columns"], p["grid"]["rows"]
        def column(name):
            i = names.index(name)
            return [val(r[i]) for r in table]
        seen = set()
        def label(text):
            if text in seen:
                return None
            seen.add(text)
            return text
        pick_labels = sorted(set(q["label"] for q in p["picks"]))
        if kind == "io_curves":
            x_name = names[0]
            best = {}
            for x, y in zip(column(x_name), column(metric)):
                if finite(y) and (x not in best or (y < best[x] if minimize else y > best[x])):
                    best[x] = y
            keys = sorted(best)
            other = " (best over the other actuators)" if len(p["actuators"]) > 1 else ""
            ax.plot(keys, [best[x] for x in keys], "-o", ms=3, color="0.35",
                    label="oracle grid" + other)
            for q in p["picks"]:
                x, y = q["actuators"].get(x_name), q["metrics"].get(metric)
                if x is not None and y is not None:
                    ax.plot([x], [y], markers[pick_labels.index(q["label"]) % len(markers)],
                            ms=7, color="C%d" % (1 + pick_labels.index(q["label"]) % 8),
                            label=label(q["label"]))
            for d in p["defaults"]:
                x, y = d["parameters"].get(x_name), d["metrics"].get(metric)
                if x is not None and y is not None:
                    ax.plot([x], [y], default_marker(d), ms=7, mfc="none", color="k",
                            label=label(d["label"]))
            ax.set_xlabel(x_name)
            ax.set_ylabel("%s (%s is better)" % (metric, better))
        else:
            if "gt-density" not in names or "gt-err-2" not in names:
                ax.text(0.5, 0.5, "no gt-density / gt-err-2 in the grid", ha="center",
                        transform=ax.transAxes)
                continue
            dens, err = column("gt-density"), column("gt-err-2")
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
                            mfc="none", color="k", label=label(d["label"]))
            for q in p["picks"]:
                m = q["metrics"]
                if m.get("gt-density") is not None and m.get("gt-err-2") is not None:
                    i = pick_labels.index(q["label"])
                    ax.plot([m["gt-density"]], [m["gt-err-2"]], markers[i % len(markers)], ms=7,
                            color="C%d" % (1 + i % 8), label=label(q["label"]))
            ax.set_xlabel("gt-density [%] (higher is better)")
            ax.set_ylabel("gt-err-2 [%] (lower is better)")
        ax.set_title(p["title"], fontsize=8)
        ax.legend(fontsize=6)
fig.tight_layout()
fig.savefig(png_path, dpi=110)
)PY";

}  // namespace stereoloop::experiments
