# The development clips on every CG body (issue #14 item 2): DeepMimic walk and dance_a, and the
# CMU walk 131_01 in full (249 frames), each on the adult body and on the five variants of
# `body` (config/README.md, datasets): child, heavy, dress, loose_top, long_hair. The ground truth
# of every dataset is the skeleton its body is posed on. All of these are development data.
#   .venv/bin/snakemake --workflow-profile workflow/profiles/default --configfile config/bodies.yaml
#   .venv/bin/python benchmarks/bench_regression.py
# Every key not given here takes its default (config/README.md).
seed: 0

datasets:
  walk:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
  walk_child:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    body: child
  walk_heavy:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    body: heavy
  walk_dress:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    body: dress
  walk_loose_top:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    body: loose_top
  walk_long_hair:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    body: long_hair
  dance_a:
    kind: deepmimic
    clip: dance_a
    fps: 30
    max_frames: 80
  dance_a_child:
    kind: deepmimic
    clip: dance_a
    fps: 30
    max_frames: 80
    body: child
  dance_a_heavy:
    kind: deepmimic
    clip: dance_a
    fps: 30
    max_frames: 80
    body: heavy
  dance_a_dress:
    kind: deepmimic
    clip: dance_a
    fps: 30
    max_frames: 80
    body: dress
  dance_a_loose_top:
    kind: deepmimic
    clip: dance_a
    fps: 30
    max_frames: 80
    body: loose_top
  dance_a_long_hair:
    kind: deepmimic
    clip: dance_a
    fps: 30
    max_frames: 80
    body: long_hair
  cmu:
    kind: bvh
    path: ../shared/data/cmu/131_01.bvh
    unit_scale: 0.056444
    fps: 30
  cmu_child:
    kind: bvh
    path: ../shared/data/cmu/131_01.bvh
    unit_scale: 0.056444
    fps: 30
    body: child
  cmu_heavy:
    kind: bvh
    path: ../shared/data/cmu/131_01.bvh
    unit_scale: 0.056444
    fps: 30
    body: heavy
  cmu_dress:
    kind: bvh
    path: ../shared/data/cmu/131_01.bvh
    unit_scale: 0.056444
    fps: 30
    body: dress
  cmu_loose_top:
    kind: bvh
    path: ../shared/data/cmu/131_01.bvh
    unit_scale: 0.056444
    fps: 30
    body: loose_top
  cmu_long_hair:
    kind: bvh
    path: ../shared/data/cmu/131_01.bvh
    unit_scale: 0.056444
    fps: 30
    body: long_hair
