# Several clips side by side (issue: DeepMimic walk and dance_a, and the CMU walk in ../shared):
#   .venv/bin/snakemake --workflow-profile workflow/profiles/default --configfile config/clips.yaml
# Every key not given here takes its default (config/README.md).
seed: 0

datasets:
  walk:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
  dance_a:
    kind: deepmimic
    clip: dance_a
    fps: 30
    max_frames: 80
  cmu_walk:
    kind: bvh
    path: ../shared/data/cmu/131_01.bvh
    unit_scale: 0.056444
    fps: 30
    max_frames: 80
