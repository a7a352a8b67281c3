"""What every plotting script of stereoloop shares: the arguments, matplotlib, number parsing.

The scripts in this folder draw the PNG plots of the stereoloop commands (sweep.png,
convergence.png, track.png and the plots of `stereoloop compare`). The commands run them with
$STEREOLOOP_PYTHON (else /usr/bin/python3) and MPLBACKEND=Agg; each also runs by hand, e.g.

    python3 plots/sweep.py --help
    python3 plots/convergence.py out/tune/trace.csv convergence.png --title "my run"

Exit codes: 0 a plot was written, 2 bad arguments, 3 matplotlib cannot be imported, 4 the input
has nothing to plot, 1 (a traceback) the input is not what the script reads.
"""
import argparse
import math
import sys

# Resolution of every plot [dots per inch]: a figure of w x h inches is 110 w x 110 h pixels.
DPI = 110


def parser(description, input_help):
    """An argument parser with the two positionals every script takes: INPUT and OUTPUT."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("input", help=input_help)
    p.add_argument("output", help="the PNG to write")
    return p


def pyplot():
    """matplotlib.pyplot on the Agg backend; exits with 3 when matplotlib is not installed."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as error:
        sys.stderr.write("matplotlib is not available: %s\n" % error)
        sys.exit(3)
    return plt


def fail(message):
    """Nothing to plot: says why and exits with 4."""
    sys.stderr.write(message + "\n")
    sys.exit(4)


def number(text):
    """A CSV cell as a float; an empty or non-numeric cell (an undefined metric) is NaN."""
    try:
        return float(text)
    except ValueError:
        return math.nan


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
