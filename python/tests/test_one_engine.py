"""The Python module and the CLI are faces over one engine: the same call gives the same run."""
import csv
import json
import os
import pathlib
import subprocess

import pytest

import stereoloop

CLI = os.environ.get("STEREOLOOP_CLI", "")
DATA = pathlib.Path(os.environ.get("STEREOLOOP_DATA",
                                   pathlib.Path(__file__).resolve().parents[3] / "shared" / "data"))
# Fields that measure time, not the run.
TIMING = {"wall_seconds", "seconds", "mean_wall_seconds", "measuring_seconds", "controller_seconds"}


def cli(*args):
    assert CLI, "STEREOLOOP_CLI must name the stereoloop binary (ctest sets it)"
    r = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return r


def without_timing(value):
    if isinstance(value, dict):
        return {k: without_timing(v) for k, v in value.items() if k not in TIMING}
    if isinstance(value, list):
        return [without_timing(v) for v in value]
    return value


def test_tune_with_no_loop_arguments_is_the_cli_tune(tmp_path):
    teddy = DATA / "middlebury2001_2003" / "teddy"
    assert teddy.is_dir(), f"{teddy} is missing: set STEREOLOOP_DATA to the shared data folder"
    cli("tune", "--scene", teddy, "--matcher", "opencv-bm", "--set", "numDisparities=80",
        "--out", tmp_path / "cli", "--no-plot")
    from_cli = json.loads((tmp_path / "cli" / "result.json").read_text())
    from_python = stereoloop.tune(stereoloop.load_scene(str(teddy)), "opencv-bm",
                                  parameters={"numDisparities": 80})
    # The recommended preset of opencv-bm, as the CLI chose it.
    assert from_python["controller"] == from_cli["controller"] == "bayes"
    assert from_python["objective_source"] == "preset bm-expected-error"
    assert from_python["best"] == from_cli["best"]
    assert from_python["cost"] == from_cli["cost"]
    for key in from_cli:
        if key not in TIMING and key != "files":
            assert from_python[key] == from_cli[key], key
    assert len(from_python["trace"]) == from_cli["calls"]


def test_presets_are_the_clis(tmp_path):
    presets = stereoloop.presets()
    assert {"paper", "p8-voxels", "bm-recommended", "bm-expected-error"} <= set(presets)
    assert presets["bm-expected-error"]["recommended_for"] == ["opencv-bm", "fast-bm"]
    assert presets["paper"]["controller"] == "es"
    # What the CLI prints for --preset paper is the registry's entry.
    r = cli("tune", "--preset", "paper", "--scene", "synthetic:width=96,height=72",
            "--matcher", "opencv-bm", "--budget", "3", "--out", tmp_path, "--no-plot")
    assert "es preset=paper" in r.stdout
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["objective"] == presets["paper"]["objective"]


EXPERIMENT = """name: faces
scenes:
  - synthetic:width=96,height=72,seed=3
  - {scene: "synthetic:width=96,height=72,seed=4,noise=3", name: noisy}
matchers:
  - {name: opencv-bm, set: {numDisparities: 32}}
actuators:
  - [uniquenessRatio=0:40]
objectives:
  - default
controllers:
  - es
  - {name: sweep, options: {allow_partial: true}}
budget: 6
seeds: [1]
oracle:
  metric: gt-bad-2
  max_points: 12
"""


def read_outputs(folder):
    files = {}
    for path in sorted(folder.rglob("*")):
        if path.is_dir() or path.suffix == ".png":
            continue
        name = str(path.relative_to(folder))
        text = path.read_text()
        if path.suffix == ".json":
            files[name] = without_timing(json.loads(text))
        elif path.suffix == ".jsonl":
            files[name] = [without_timing(json.loads(line)) for line in text.splitlines()]
        elif path.suffix == ".csv":
            files[name] = [without_timing(row) for row in csv.DictReader(text.splitlines())]
        elif path.suffix == ".md":
            # The markdown's table has a wall-time column; everything else must agree.
            files[name] = [line for line in text.splitlines() if "|" not in line]
        else:
            files[name] = text
    return files


def test_compare_writes_what_the_cli_writes(tmp_path):
    experiment = tmp_path / "faces.yaml"
    experiment.write_text(EXPERIMENT)
    cli("compare", experiment, "--out", tmp_path / "cli", "--no-plot", "--quiet", "--jobs", "2")
    summary = stereoloop.compare(str(experiment), str(tmp_path / "py"), jobs=2, plots=False)
    assert summary["ok"] and summary["failed"] == 0
    assert summary["jobs"] == summary["records"] == summary["ran"]["run"]
    assert "summary.csv" in summary["written"]
    cli_files = read_outputs(tmp_path / "cli")
    py_files = read_outputs(tmp_path / "py")
    assert sorted(cli_files) == sorted(py_files)
    for name in cli_files:
        assert py_files[name] == cli_files[name], name
    table = list(csv.DictReader((tmp_path / "py" / "summary.csv").read_text().splitlines()))
    assert len(summary["summary"]) == len(table) > 0
    for row, line in zip(summary["summary"], table):
        assert set(line) <= set(row)  # Plus the counts behind the rates and the scenes.
        for key, text in line.items():
            value = row[key]
            if value is None:
                assert text == "", key
            elif isinstance(value, str):
                assert value == text, key
            else:
                assert value == pytest.approx(float(text), rel=1e-5), key
    # A rerun resumes: every record is kept.
    again = stereoloop.compare(str(experiment), str(tmp_path / "py"), plots=False)
    assert again["ran"]["run"] == 0 and again["ran"]["reused"] == summary["jobs"]


def test_compare_rejects_a_bad_experiment_before_any_job(tmp_path):
    experiment = tmp_path / "bad.yaml"
    experiment.write_text(EXPERIMENT.replace("opencv-bm", "opencv-bn"))
    with pytest.raises(stereoloop.Error, match="unknown matcher"):
        stereoloop.compare(str(experiment), str(tmp_path / "out"))
    assert not (tmp_path / "out" / "jobs").exists()


def test_plant_measures_what_tune_measures():
    # The plant outside optimisers drive is tune's: the same default loop, the same costs.
    scene = stereoloop.load_scene("synthetic:width=160,height=120")
    result = stereoloop.tune(scene, "opencv-bm", parameters={"numDisparities": 32}, budget=6,
                             controller="bayes", preset="bm-expected-error")
    plant = stereoloop.Plant(scene, "opencv-bm", parameters={"numDisparities": 32},
                             preset="bm-expected-error")
    assert [a["name"] for a in plant.actuators] == list(result["best_actuators"])
    assert plant.objective.startswith("predicted-bad-2")
    for entry in result["trace"]:
        got = plant.evaluate(entry["actuators"])
        assert got["cost"] == entry["cost"]
        assert got["feasible"] == entry["feasible"]
    assert plant.evaluations == len({tuple(e["actuators"].values()) for e in result["trace"]})
    assert plant.evaluate(plant.start)["cached"]
    with pytest.raises(Exception, match="not an actuator"):
        plant.evaluate(dict(plant.start, preFilterCap=20))
    with pytest.raises(Exception, match="no value for actuator"):
        plant.evaluate({"blockSize": 9})


def test_tune_warm_start_from_a_list_of_points(tmp_path):
    scene = stereoloop.load_scene("synthetic:width=160,height=120")
    points = [{"uniquenessRatio": 3, "textureThreshold": 4}, {"uniquenessRatio": 30, "textureThreshold": 0}]
    (tmp_path / "points.json").write_text(json.dumps(points))
    common = dict(parameters={"numDisparities": 32}, objective="density", controller="bayes",
                  actuators=["uniquenessRatio=0:40", "textureThreshold=0:20"], budget=8)
    result = stereoloop.tune(scene, "opencv-bm", warm_start=str(tmp_path / "points.json"), **common)
    assert result["warm_start"]["kind"] == "points"
    assert [p["uniquenessRatio"] for p in result["warm_start"]["points"]] == [3, 30]
    # The start first, then the warm points, then the controller's own.
    first = [e["actuators"] for e in result["trace"][:3]]
    assert first[1] == points[0] and first[2] == points[1]
    assert result["evaluations"] == 8
    (tmp_path / "other.json").write_text(json.dumps([{"uniquenessRatio": 3}]))
    with pytest.raises(Exception, match="no value for 'textureThreshold'"):
        stereoloop.tune(scene, "opencv-bm", warm_start=str(tmp_path / "other.json"), **common)
