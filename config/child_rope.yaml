# The real child_rope capture (../shared/data/real/child_rope: 10 cameras, projection matrices,
# masks, Z up, metres, 160 frames at 25 fps, no ground truth) read in its published layout; the
# manifest that describes the layout lives in the repository (the data folder is read-only).
# Without ground truth the evaluation rules are skipped; the structure, joints and BVH are written
# in the capture's own axes (Z up), in mm. Run:
#   .venv/bin/snakemake --workflow-profile workflow/profiles/default --configfile config/child_rope.yaml
datasets:
  child_rope:
    kind: studio
    path: ../shared/data/real/child_rope
    manifest: config/studios/child_rope.yaml
