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
sweeps: [cameras, voxel, resolution, sigma]
