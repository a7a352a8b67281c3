"""Runs experiments/python/compare_controllers.py in its quick mode on synthetic scenes."""
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_compare_controllers_quick(tmp_path):
    script = ROOT / "experiments" / "python" / "compare_controllers.py"
    env = dict(os.environ, MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, str(script), "--quick", "--out", str(tmp_path)],
                       env=env, capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stdout + r.stderr
    summary = json.loads((tmp_path / "compare_controllers.json").read_text())
    assert len(summary["runs"]) >= 4  # At least two controllers on two scenes.
    assert {run["controller"] for run in summary["runs"]} >= {"es", "sweep"}
    assert all(run["evaluations"] <= summary["budget"] for run in summary["runs"])
    assert (tmp_path / "compare_controllers.png").stat().st_size > 1000
