"""What the plots of `stereoloop compare` share: plot_data.json (report.cc writes it), the
markers of the controllers' picks and the grid of oracle panels (io_curves, pareto)."""
import json
import math

from _common import parser

MARKERS = ["o", "^", "v", "D", "P", "X", "<", ">", "h", "p"]


def arguments(description):
    """Parses INPUT (plot_data.json) and OUTPUT; returns (args, data)."""
    p = parser(description, "plot_data.json of a compare run")
    args = p.parse_args()
    with open(args.input) as f:
        return args, json.load(f)


def better(data):
    """(minimize, "lower" or "higher"): which way the report metric is better."""
    minimize = data["direction"] == "minimize"
    return minimize, "lower" if minimize else "higher"


def val(x):
    return math.nan if x is None else float(x)


def finite(v):
    return not math.isnan(v)


def default_marker(d):
    return "s" if d["label"] == "opencv-default" else "h"


class Panel:
    """One oracle sweep: its grid's columns and the de-duplicated legend labels."""

    def __init__(self, p):
        self.p = p
        self.names, self.table = p["grid"]["columns"], p["grid"]["rows"]
        self.pick_labels = sorted(set(q["label"] for q in p["picks"]))
        self.seen = set()

    def column(self, name):
        i = self.names.index(name)
        return [val(r[i]) for r in self.table]

    def label(self, text):
        """`text` the first time, then None, so that each label is in the legend once."""
        if text in self.seen:
            return None
        self.seen.add(text)
        return text


def oracle_panels(plt, data, draw):
    """Up to 12 oracle sweeps, 3 panels a row; draw(ax, Panel) returns False to leave a panel
    without title and legend."""
    panels = data["oracles"][:12]
    cols = min(3, len(panels))
    rows = (len(panels) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.2 * rows), squeeze=False)
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for k, p in enumerate(panels):
        ax = axes.flat[k]
        if draw(ax, Panel(p)) is False:
            continue
        ax.set_title(p["title"], fontsize=8)
        ax.legend(fontsize=6)
    return fig
