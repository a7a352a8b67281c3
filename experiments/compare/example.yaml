# A small comparison: two synthetic scenes and Middlebury teddy, OpenCV BM with one and two
# actuators, the default GT-free objective and a combination of the new GT-free metrics, three
# controllers. Run from the repository root:
#   STEREOLOOP_DATA=../shared/data stereoloop compare experiments/compare/example.yaml --out /tmp/cmp
# The format is in docs/experiments.md.
name: example
description: GT-free closed loop vs OpenCV/ROS defaults and the GT oracle, BM, 3 scenes.
scenes:
  - synthetic:width=320,height=240,seed=3
  - {scene: "synthetic:width=320,height=240,seed=4,noise=4,mismatch=1.2", name: synthetic-noisy}
  - middlebury2001_2003/teddy          # resolved against $STEREOLOOP_DATA
matchers:
  - {name: opencv-bm, label: bm64, set: {numDisparities: 64}}
actuators:
  - [uniquenessRatio=0:40]
  - {label: uniqueness+block, list: [uniquenessRatio=0:40, blockSize=5:31]}
objectives:
  - default                            # p8-entropy with voxel-count >= half the start's
  - {label: gt-free-mix, expression: "outlier-fraction+0.05*photometric-census+lr-consistency",
     constraints: ["density>=30"]}
controllers:
  - es
  - nlopt:LN_SBPLX
  - {name: sweep, options: {allow_partial: true}}
budget: 40
seeds: [1]
oracle:
  metric: gt-bad-2
  max_points: 200
baselines:
  ros: true
  keep_fixed: true
