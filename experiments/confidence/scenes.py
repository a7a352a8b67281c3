"""The scenes of the confidence study and their split, fixed before any result was seen.

The split follows the objective study's (experiments/objectives/run.py): its 8 train scenes are
FIT + CALIBRATION, its 9 test scenes TEST, used only to judge. The shipped models are trained with
"calibration_method": "cross-fitted" (experiments/confidence/train): the stumps on all 8 training
scenes, the isotonic calibration on leave-one-scene-out scores of all 8. With "held-out", the
stumps are fitted on FIT and the calibration on CALIBRATION. KITTI is in TEST only, so every
reported KITTI figure is a model trained on Middlebury alone.
"""
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.environ.get("STEREOLOOP_DATA", os.path.join(ROOT, "..", "shared", "data"))

# name -> (folder under DATA, numDisparities covering the GT range (data README)).
SCENES = {
    "tsukuba": ("middlebury2001_2003/tsukuba", 16),
    "venus": ("middlebury2001_2003/venus", 32),
    "teddy": ("middlebury2001_2003/teddy", 64),
    "cones": ("middlebury2001_2003/cones", 64),
    "Aloe": ("middlebury2006/Aloe", 80),
    "Baby1": ("middlebury2006/Baby1", 48),
    "Bowling1": ("middlebury2006/Bowling1", 80),
    "Cloth1": ("middlebury2006/Cloth1", 64),
    "Cloth3": ("middlebury2006/Cloth3", 64),
    "Flowerpots": ("middlebury2006/Flowerpots", 64),
    "Lampshade1": ("middlebury2006/Lampshade1", 80),
    "Midd1": ("middlebury2006/Midd1", 80),
    "Monopoly": ("middlebury2006/Monopoly", 64),
    "Plastic": ("middlebury2006/Plastic", 80),
    "Rocks1": ("middlebury2006/Rocks1", 64),
    "Motorcycle": ("middlebury2014_Q/Motorcycle", 64),
    "KITTI-000070": ("kitti2012/000070", 128),
}

FIT = ["tsukuba", "Aloe", "Bowling1", "Cloth3", "Lampshade1", "Motorcycle"]
CALIBRATION = ["teddy", "Monopoly"]
TEST = ["venus", "cones", "Baby1", "Cloth1", "Flowerpots", "Midd1", "Plastic", "Rocks1",
        "KITTI-000070"]

# Leave-one-dataset-out splits for the validation (train on the first list, judge on the second).
DATASET = {name: folder.split("/")[0] for name, (folder, _) in SCENES.items()}


def scene_entry(name):
    folder, ndisp = SCENES[name]
    return {"name": name, "path": folder, "parameters": {"numDisparities": ndisp}}
