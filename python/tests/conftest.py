"""Shared fixtures of the binding tests: a small synthetic scene (exact ground truth, a camera)."""
import pytest

import stereoloop

SCENE = "synthetic:width=160,height=120"


@pytest.fixture(scope="session")
def scene():
    return stereoloop.load_scene(SCENE)
