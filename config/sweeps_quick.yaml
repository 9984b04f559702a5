# All four sweeps (config/sweeps/*.tsv) on the first 40 frames of the walk, about 8 minutes on 2 cores:
#   .venv/bin/snakemake --workflow-profile workflow/profiles/default --configfile config/sweeps_quick.yaml
seed: 0
datasets:
  # Its own name: a 40-frame 'walk' would overwrite the default run's 77-frame dataset.
  walk40:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    max_frames: 40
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
sweeps: [cameras, voxel, resolution, sigma]
