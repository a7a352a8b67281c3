"""Tests of the stereoloop Python module: plugins, scenes, match, evaluate, tune, errors."""
import math

import numpy as np
import pytest

import stereoloop

from conftest import SCENE


def test_plugins_lists_every_kind():
    p = stereoloop.plugins()
    assert set(p) == {"matchers", "metrics", "scenes", "controllers"}
    assert "opencv-bm" in p["matchers"] and "opencv-sgbm" in p["matchers"]
    assert "p8-entropy" in p["metrics"]
    assert "es" in p["controllers"]
    assert "synthetic" in p["scenes"]


def test_load_scene_gives_images_camera_and_ground_truth(scene):
    assert scene.shape == (120, 160)
    assert scene.left.dtype == np.uint8 and scene.left.shape == (120, 160)
    assert scene.camera["focal_px"] > 0
    gt = scene.ground_truth
    assert gt.dtype == np.float32 and np.isfinite(gt).mean() > 0.5


def test_match_returns_float32_with_nan_where_invalid(scene):
    d = stereoloop.match(scene.left, scene.right, "opencv-bm", numDisparities=48, blockSize=11)
    assert d.dtype == np.float32 and d.shape == scene.shape
    valid = np.isfinite(d)
    assert 0.2 < valid.mean() < 1.0  # The left border has no disparity.
    assert (d[valid] >= 0).all() and (d[valid] < 48).all()
    # Close to the ground truth where both are known.
    gt = scene.ground_truth
    both = valid & np.isfinite(gt)
    assert np.median(np.abs(d[both] - gt[both])) < 1.0


def test_confidence_is_a_probability_map_that_knows_right_from_wrong(scene):
    # BM's costs (opencv-bm's from its twin fast-bm) pick the cost model; SGBM keeps none.
    for matcher, model in (("opencv-bm", "confidence-bm-costs.yml"),
                           ("fast-bm", "confidence-bm-costs.yml"),
                           ("opencv-sgbm", "confidence-sgbm.yml")):
        r = stereoloop.confidence(scene.left, scene.right, matcher, numDisparities=48,
                                  blockSize=7, uniquenessRatio=0)
        d, p = r["disparity"], r["confidence"]
        assert r["model"] == model
        assert p.dtype == np.float32 and p.shape == scene.shape
        assert (p >= 0).all() and (p <= 1).all()
        assert (p[np.isnan(d)] == 0).all()
        # Judged against the scene's ground truth, which the model never saw.
        gt = scene.ground_truth
        both = np.isfinite(d) & np.isfinite(gt)
        right = np.abs(d - gt) <= 2
        assert p[both & right].mean() > p[both & ~right].mean() + 0.1


def test_match_takes_colour_and_non_contiguous_views(scene):
    grey = stereoloop.match(scene.left, scene.right, numDisparities=32)
    bgr_l = np.repeat(scene.left[:, :, None], 3, axis=2)
    bgr_r = np.repeat(scene.right[:, :, None], 3, axis=2)
    colour = stereoloop.match(bgr_l, bgr_r, numDisparities=32)
    np.testing.assert_array_equal(np.isnan(grey), np.isnan(colour))
    # A strided view (every other column of a wider image) is accepted too.
    wide_l = np.repeat(scene.left, 2, axis=1)[:, ::2]
    wide_r = np.repeat(scene.right, 2, axis=1)[:, ::2]
    strided = stereoloop.match(wide_l, wide_r, numDisparities=32)
    np.testing.assert_array_equal(np.isnan(grey), np.isnan(strided))


def test_choice_labels_and_numbers_are_both_parameters(scene):
    a = stereoloop.match(scene.left, scene.right, numDisparities=32,
                         preFilterType="NORMALIZED_RESPONSE")
    b = stereoloop.match(scene.left, scene.right, numDisparities=32, preFilterType=0)
    np.testing.assert_array_equal(np.nan_to_num(a, nan=-1), np.nan_to_num(b, nan=-1))


def test_errors_are_python_exceptions_with_the_message(scene):
    with pytest.raises(stereoloop.InvalidArgument, match="blockSize = 4"):
        stereoloop.match(scene.left, scene.right, blockSize=4)
    with pytest.raises(ValueError):  # InvalidArgument is also a ValueError.
        stereoloop.match(scene.left, scene.right, blockSize=4)
    with pytest.raises(stereoloop.NotFound, match="no-such"):
        stereoloop.match(scene.left, scene.right, "no-such")
    with pytest.raises(stereoloop.NotFound, match="blockSiz"):
        stereoloop.match(scene.left, scene.right, blockSiz=5)
    with pytest.raises(stereoloop.InvalidArgument, match="uint8"):
        stereoloop.match(scene.left.astype(np.float32), scene.right)
    with pytest.raises(stereoloop.Error):
        stereoloop.load_scene("/no/such/folder")
    assert issubclass(stereoloop.Error, RuntimeError)


def test_evaluate_matches_the_library_metrics(scene):
    d = stereoloop.match(scene.left, scene.right, numDisparities=48, blockSize=11)
    m = stereoloop.evaluate(d, scene, metrics=["density", "gt-bad-2", "p8-entropy"])
    assert list(m) == ["density", "gt-bad-2", "p8-entropy"]
    assert m["density"] == pytest.approx(100.0 * np.isfinite(d).mean(), rel=1e-9)
    assert 0 <= m["gt-bad-2"] <= 100
    # The scene can also be given by its spec; None selects every applicable metric.
    every = stereoloop.evaluate(d, SCENE)
    assert {"density", "gt-bad-2", "p8-entropy"} <= set(every)
    # Nothing valid: undefined metrics are None, not numbers.
    empty = stereoloop.evaluate(np.full(scene.shape, np.nan, np.float32), scene,
                                metrics=["p8-entropy"])
    assert empty["p8-entropy"] is None


def test_tune_returns_result_json_content(scene):
    r = stereoloop.tune(scene, matcher="opencv-bm",
                        parameters={"numDisparities": 32, "blockSize": 11},
                        actuators={"uniquenessRatio": (0, 60)}, controller="es",
                        options={"preset": "paper"}, budget=10, seed=3)
    for key in ("controller", "termination", "best", "best_actuators", "cost", "metrics",
                "evaluations", "actuators", "objective", "constraints", "start_actuators",
                "scene", "image_size", "matcher", "seed", "budget"):
        assert key in r, key
    assert r["controller"] == "es"
    assert r["evaluations"] <= 10
    assert 0 <= r["best"]["uniquenessRatio"] <= 60
    assert r["best"]["blockSize"] == 11
    assert r["objective"] == "p8-entropy" and r["constraints"][0].startswith("voxel-count>=")
    assert r["cost"] == min(t["cost"] for t in r["trace"])
    # Deterministic for a seed.
    again = stereoloop.tune(scene, parameters={"numDisparities": 32, "blockSize": 11},
                            actuators={"uniquenessRatio": (0, 60)}, options={"preset": "paper"},
                            budget=10, seed=3)
    assert again["best"] == r["best"] and again["cost"] == r["cost"]
    with pytest.raises(stereoloop.NotFound):
        stereoloop.tune(scene, controller="no-such", budget=3)


def test_adaptive_matcher_steps_per_frame(scene, tmp_path):
    m = stereoloop.AdaptiveMatcher(matcher="opencv-bm",
                                   parameters={"numDisparities": 48, "blockSize": 11},
                                   actuators={"uniquenessRatio": (0, 60)}, horopter=(10, 40))
    seen = set()
    for _ in range(6):
        f = m.compute(scene.left, scene.right)
        assert f["adapted"] and math.isfinite(f["cost"])
        assert f["disparity"].dtype == np.float32
        seen.add(f["parameters"]["uniquenessRatio"])
    assert len(seen) > 1
    assert m.stats()["frames"] == 6
    m.reset()
    assert m.stats()["frames"] == 0

    fixed = stereoloop.AdaptiveMatcher(matcher="opencv-bm", mode="fixed",
                                       parameters={"numDisparities": 48, "blockSize": 11})
    f = fixed.compute(scene.left, scene.right)
    plain = stereoloop.match(scene.left, scene.right, numDisparities=48, blockSize=11)
    np.testing.assert_array_equal(np.nan_to_num(f["disparity"], nan=-1),
                                  np.nan_to_num(plain, nan=-1))
    assert not f["adapted"]

    # From a config file.
    config = tmp_path / "c.yaml"
    config.write_text("matcher: opencv-bm\nparameters: {numDisparities: 48}\n"
                      "adaptive: {mode: fixed}\n")
    from_file = stereoloop.AdaptiveMatcher(str(config))
    assert from_file.mode == "fixed" and from_file.parameters["numDisparities"] == 48
    config.write_text("matcher: opencv-bm\nparameters: {numDisparitie: 48}\n")
    with pytest.raises(stereoloop.NotFound, match="numDisparitie"):
        stereoloop.AdaptiveMatcher(str(config))


def test_scene_frame_applies_a_photometric_schedule(scene):
    last = scene.frame("frames=5,exposure=1:0.5,noise=0", 4)
    first = scene.frame("frames=5,exposure=1:0.5,noise=0", 0)
    assert np.array_equal(first.left, scene.left)
    ratio = last.left.astype(float).mean() / scene.left.astype(float).mean()
    assert 0.45 < ratio < 0.55
    assert np.array_equal(np.isnan(last.ground_truth), np.isnan(scene.ground_truth))
    with pytest.raises(Exception, match="frames"):
        scene.frame("frames=5", 5)
    with pytest.raises(Exception, match="exposure"):
        scene.frame("frames=5,exposure=-1", 0)
