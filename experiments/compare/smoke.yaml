# A tiny comparison for checking the machinery (sharding, merging, a Slurm array) rather than the
# controllers: two small synthetic scenes, OpenCV BM on uniquenessRatio alone, the default
# objective and a GT-free mix, two controllers, 10 evaluations each. 2 x (1 baseline + 1 oracle +
# 2 x 2 tuning jobs) = 12 jobs, a second or so on one core. scripts/test-slurm runs it as a 3-task
# Slurm array. From the repository root:
#   stereoloop compare experiments/compare/smoke.yaml --out /tmp/smoke
name: smoke
description: Sharding and Slurm smoke test, 2 small synthetic scenes, BM, 12 jobs.
scenes:
  - synthetic:width=160,height=120,seed=1
  - {scene: "synthetic:width=160,height=120,seed=2,noise=3", name: synthetic-noisy}
matchers:
  - {name: opencv-bm, label: bm16, set: {numDisparities: 16, blockSize: 9}}
actuators:
  - [uniquenessRatio=0:30]
objectives:
  - default
  - {label: gt-free-mix, expression: "outlier-fraction+lr-consistency"}
controllers:
  - es
  - {name: sweep, options: {allow_partial: true}}
budget: 10
seeds: [1]
oracle: {metric: gt-bad-2, max_points: 31}
