"""stereoloop.plot() and plots_dir(): the command line's plotting scripts, run through its runner."""
import os
import pathlib
import subprocess
import sys

import matplotlib.image
import numpy as np
import pytest

import stereoloop

ROOT = pathlib.Path(__file__).resolve().parents[2]

TRACE = ("index,cost,cached,uniquenessRatio\n"
         "0,2.5,0,10\n1,2.1,0,12\n2,1000,0,40\n3,2.1,1,12\n4,1.8,0,14\n")
SWEEP = ("uniquenessRatio,p8-entropy,gt-density,status\n"
         "0,3.1,80.5,ok\n10,2.7,70.1,ok\n20,,60.2,error\n")
TRACK = ("frame,uniquenessRatio,cost,fixed_uniquenessRatio,fixed_cost\n"
         "0,10,2.5,10,2.5\n1,12,2.2,10,2.6\n2,14,2.0,10,2.8\n")


def scripts():
    return sorted(p.stem for p in pathlib.Path(stereoloop.plots_dir()).glob("[!_]*.py"))


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def test_plots_dir_is_the_source_tree_scripts_from_a_build_tree():
    if os.environ.get("STEREOLOOP_PLOTS"):
        pytest.skip("STEREOLOOP_PLOTS chooses the folder")
    assert pathlib.Path(stereoloop.plots_dir()).resolve() == ROOT / "plots"
    assert {"sweep", "convergence", "track", "compare_per_scene", "compare_convergence",
            "compare_io_curves", "compare_pareto"} <= set(scripts())


@pytest.mark.parametrize("name", scripts())
def test_every_script_runs_by_hand(name):
    script = pathlib.Path(stereoloop.plots_dir()) / (name + ".py")
    r = subprocess.run([sys.executable, "-B", str(script), "--help"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("usage: ") and "input" in r.stdout and "output" in r.stdout


def test_plot_draws_what_the_script_draws_by_hand(tmp_path):
    trace = tmp_path / "trace.csv"
    trace.write_text(TRACE)
    out = stereoloop.plot("convergence", trace, tmp_path / "convergence.png", title="a run",
                          degenerate_cost=1e3)
    assert out == str(tmp_path / "convergence.png")
    assert png_size(tmp_path / "convergence.png") == (825, 462)  # 7.5 x 4.2 in at 110 dpi.
    assert (tmp_path / "convergence.png").stat().st_size > 8000

    script = pathlib.Path(stereoloop.plots_dir()) / "convergence.py"
    subprocess.run([sys.executable, "-B", str(script), str(trace), str(tmp_path / "hand.png"),
                    "--title", "a run", "--degenerate-cost", "1000"], check=True, timeout=120,
                   env=dict(os.environ, MPLBACKEND="Agg"))
    assert np.array_equal(matplotlib.image.imread(tmp_path / "convergence.png"),
                          matplotlib.image.imread(tmp_path / "hand.png"))


def test_plot_takes_repeated_and_multi_value_options(tmp_path):
    (tmp_path / "sweep.csv").write_text(SWEEP)
    stereoloop.plot("sweep", str(tmp_path / "sweep.csv"), str(tmp_path / "sweep.png"),
                    metric=[("p8-entropy", "bits", "minimize"), ["gt-density", "%", "maximize"]],
                    title="-a sweep", actuators=1)
    assert png_size(tmp_path / "sweep.png") == (1056, 396)  # Two panels of 4.8 x 3.6 in.

    (tmp_path / "track.csv").write_text(TRACK)
    stereoloop.plot("track", tmp_path / "track.csv", tmp_path / "track.png",
                    actuator=["uniquenessRatio"], gt_metric=None, title="a track")
    assert png_size(tmp_path / "track.png") == (825, 528)  # Two panels of 7.5 x 2.4 in.


def test_unknown_kinds_and_failing_scripts_raise(tmp_path):
    with pytest.raises(stereoloop.NotFound, match="unknown plot 'nope' .*known: .*sweep"):
        stereoloop.plot("nope", tmp_path / "x.csv", tmp_path / "x.png")
    (tmp_path / "trace.csv").write_text(TRACE)
    with pytest.raises(stereoloop.Error, match="(?s)no c.png: .*unrecognized arguments: --bogus"):
        stereoloop.plot("convergence", tmp_path / "trace.csv", tmp_path / "c.png", bogus=1)
    assert not (tmp_path / "c.png").exists()
    (tmp_path / "empty.csv").write_text("index,cost,cached\n")
    with pytest.raises(stereoloop.Error, match="the trace is empty"):
        stereoloop.plot("convergence", tmp_path / "empty.csv", tmp_path / "c.png")
