# The first 40 frames of the walk on every CG body: a quick look at config/bodies.yaml (all
# development data). About 8 minutes per body on 2 idle cores.
#   .venv/bin/snakemake --workflow-profile workflow/profiles/default --configfile config/bodies_quick.yaml
#   .venv/bin/python benchmarks/bench_regression.py
# Every key not given here takes its default (config/README.md).
seed: 0

datasets:
  walk40:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    max_frames: 40
  walk40_child:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    max_frames: 40
    body: child
  walk40_heavy:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    max_frames: 40
    body: heavy
  walk40_dress:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    max_frames: 40
    body: dress
  walk40_loose_top:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    max_frames: 40
    body: loose_top
  walk40_long_hair:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    max_frames: 40
    body: long_hair
