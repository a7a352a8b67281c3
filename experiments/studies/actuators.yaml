# Study 5, beyond SISO: one, two and four actuators at the same budget. The closed loop is the
# recommended one (docs/results.md, Study 1: nlopt:LN_SBPLX on density + 2 lr-consistency + 2
# outlier-fraction), and the paper's extremum seeking on the same objective; the actuator sets
# grow from uniquenessRatio to the recommended four. Every shared scene with ground truth;
# block matching as fast-bm (cv::StereoBM's disparities exactly), speckleRange 4.
# Run from the repository root (about 15 minutes on 2 cores):
#   STEREOLOOP_DATA=../shared/data build/bin/stereoloop compare experiments/studies/actuators.yaml \
#       --out out/studies/actuators
# Results: docs/results.md, "Study 5".
name: actuators
description: 1 vs 2 vs 4 actuators at equal budget, recommended GT-free objective, SBPLX and es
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
  - {name: fast-bm, label: bm, set: {speckleRange: 4}}
actuators:
  - {label: "1: u", list: [uniquenessRatio=0:50]}
  - {label: "2: u+block", list: [uniquenessRatio=0:50, blockSize=7:35]}
  - {label: "4: u+block+texture+speckle",
     list: [uniquenessRatio=0:50, blockSize=7:35, textureThreshold=0:20, speckleWindowSize=0:200]}
objectives:
  - {expression: "density+2*lr-consistency+2*outlier-fraction", label: recommended}
controllers:
  - nlopt:LN_SBPLX
  - es
budget: 100
seeds: [1]
# 1296 = 6^4: the four-actuator oracle gets 6 values per axis, the two-actuator one 36 x 15.
oracle: {metric: gt-bad-2, max_points: 1296}
baselines: {ros: true, keep_fixed: true}
