# CMU 131_01 in full (issue #14 target: Edist <= 2.5 % of height over all 249 frames): the real
# motion capture ../shared/data/cmu/131_01.bvh (120 fps, 994 frames) resampled to 30 fps on the
# adult CG body in the default run's studio. Development data (config/clips.yaml runs its first 80
# frames as cmu_walk; config/bodies.yaml runs it on every body as cmu, cmu_child, ...).
#   .venv/bin/snakemake --workflow-profile workflow/profiles/default --configfile config/cmu_full.yaml \
#       --replace-workflow-config
#   .venv/bin/python benchmarks/bench_generalise.py
# Every key not given here takes its default (config/README.md).
seed: 0

datasets:
  cmu_full:
    kind: bvh
    path: ../shared/data/cmu/131_01.bvh
    unit_scale: 0.056444
    fps: 30
