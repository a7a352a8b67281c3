# Study 3, the paper's SISO loop: extremum seeking on uniquenessRatio minimising the p8 entropy
# (the paper's objective, and stereoloop's with the voxel-count constraint), started from the
# fixed uniqueness values 12 and 15, against those fixed values and against the GT oracle (every
# uniquenessRatio 0..100). Every shared scene with ground truth; block matching as fast-bm
# (cv::StereoBM's disparities exactly), other parameters at OpenCV's defaults.
# Run from the repository root (about 10 minutes on 2 cores):
#   STEREOLOOP_DATA=../shared/data build/bin/stereoloop compare experiments/studies/siso.yaml \
#       --out out/studies/siso
# Results: docs/results.md, "Study 3".
name: siso
description: the paper's SISO loop (es, uniquenessRatio, p8 entropy) vs fixed uniqueness 12 and 15 vs the GT oracle
scenes:
  - {scene: middlebury2001_2003/tsukuba, name: tsukuba, set: {numDisparities: 16}}
  - {scene: middlebury2001_2003/venus, name: venus, set: {numDisparities: 32}}
  - {scene: middlebury2001_2003/teddy, name: teddy, set: {numDisparities: 64}}
  - {scene: middlebury2001_2003/cones, name: cones, set: {numDisparities: 64}}
  - {scene: middlebury2006/Aloe, name: Aloe, set: {numDisparities: 80}}
  - {scene: middlebury2006/Baby1, name: Baby1, set: {numDisparities: 48}}
  - {scene: middlebury2006/Bowling1, name: Bowling1, set: {numDisparities: 80}}
  - {scene: middlebury2006/Cloth1, name: Cloth1, set: {numDisparities: 64}}
  - {scene: middlebury2006/Cloth3, name: Cloth3, set: {numDisparities: 64}}
  - {scene: middlebury2006/Flowerpots, name: Flowerpots, set: {numDisparities: 64}}
  - {scene: middlebury2006/Lampshade1, name: Lampshade1, set: {numDisparities: 80}}
  - {scene: middlebury2006/Midd1, name: Midd1, set: {numDisparities: 80}}
  - {scene: middlebury2006/Monopoly, name: Monopoly, set: {numDisparities: 64}}
  - {scene: middlebury2006/Plastic, name: Plastic, set: {numDisparities: 80}}
  - {scene: middlebury2006/Rocks1, name: Rocks1, set: {numDisparities: 64}}
  - {scene: middlebury2014_Q/Motorcycle, name: Motorcycle, set: {numDisparities: 64}}
  - {scene: kitti2012/000070, name: KITTI-000070, set: {numDisparities: 128}}
matchers:
  # The baselines keep each matcher's fixed values: "u15" is OpenCV's default (uniquenessRatio 15),
  # "u12" the same with uniquenessRatio 12; the loops start there.
  - {name: fast-bm, label: u15}
  - {name: fast-bm, label: u12, set: {uniquenessRatio: 12}}
actuators:
  - {label: uniquenessRatio, list: [uniquenessRatio=0:100]}
objectives:
  - {expression: p8-entropy, label: p8}          # the paper's, unconstrained
  - {expression: default, label: p8+voxels}      # stereoloop's: voxel-count >= half the start's
controllers:
  - {name: es, options: {preset: paper}, label: es-paper}
budget: 100
seeds: [1]
oracle: {metric: gt-bad-2, max_points: 101, record: [p8-entropy, voxel-count]}
baselines: {ros: true, keep_fixed: true}
