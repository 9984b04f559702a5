# The paper's method as published: its own integration (Sec 2.5), every other stage at its
# library default (config/README.md).
#   .venv/bin/snakemake --workflow-profile workflow/profiles/default --configfile config/paper.yaml
# Its datasets replace the default run's; it writes to the same results/walk/ as the default run.
seed: 0

datasets:
  walk:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30

integrate:
  method: paper
