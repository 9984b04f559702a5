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

integrate:
  method: chains
  chain_level: 5
  chain_smooth: 7
  chain_placement: compass
  chain_wrist: area
  chain_trunk: rigid
  chain_refine: true
  chain_symmetric: true
  chain_arm_split: true
  chain_missing_arm: surface
  chain_spine_joints: 3
  chain_head: narrowing
  chain_end_weight: 1.0

peer:
  budget: 23
