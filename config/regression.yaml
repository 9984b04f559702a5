# The regression set (issue #14 item 4): every DeepMimic clip that pybullet ships, at most 60
# frames each (30 fps; the cyclic walk is looped to reach 60, the run to 30 (see rg_run), the
# others are not, so
# backflip, dance_a, jump, kick and spinkick have 38-53), on the adult body in a compact studio
# (below). Never tune on it; walk and dance_a are development clips (labelled so by
# benchmarks/bench_regression.py), the others are regression.
#   .venv/bin/snakemake --workflow-profile workflow/profiles/default --configfile config/regression.yaml \
#       --keep-going
# (its datasets replace config/config.yaml's, so the default run's walk does not join the run:
# reebkin.config.run_config; no --replace-workflow-config needed.)
#   .venv/bin/python benchmarks/bench_regression.py
# Every key not given here takes its default (config/README.md).
seed: 0

datasets:
  rg_backflip:
    kind: deepmimic
    clip: backflip
    fps: 30
    max_frames: 60
  rg_cartwheel:
    kind: deepmimic
    clip: cartwheel
    fps: 30
    max_frames: 60
  rg_crawl:
    kind: deepmimic
    clip: crawl
    fps: 30
    max_frames: 60
  rg_dance_a:
    kind: deepmimic
    clip: dance_a
    fps: 30
    max_frames: 60
  rg_dance_b:
    kind: deepmimic
    clip: dance_b
    fps: 30
    max_frames: 60
  rg_getup_facedown:
    kind: deepmimic
    clip: getup_facedown
    fps: 30
    max_frames: 60
  rg_getup_faceup:
    kind: deepmimic
    clip: getup_faceup
    fps: 30
    max_frames: 60
  rg_jump:
    kind: deepmimic
    clip: jump
    fps: 30
    max_frames: 60
  rg_kick:
    kind: deepmimic
    clip: kick
    fps: 30
    max_frames: 60
  rg_punch:
    kind: deepmimic
    clip: punch
    fps: 30
    max_frames: 60
  rg_roll:
    kind: deepmimic
    clip: roll
    fps: 30
    max_frames: 60
  rg_run:
    # 30 frames (1 s, about 3.5 m of travel): 60 frames run 7 m, past the compact studio's
    # 4.5 m camera ring; with the ring widened just enough (4.64 m) the nearest cameras lose
    # the runner and the hull is empty.
    kind: deepmimic
    clip: run
    loops: 3
    fps: 30
    max_frames: 30
  rg_spin:
    kind: deepmimic
    clip: spin
    fps: 30
    max_frames: 60
  rg_spinkick:
    kind: deepmimic
    clip: spinkick
    fps: 30
    max_frames: 60
  rg_walk:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
    max_frames: 60

# The compact studio: the paper's 15 cameras at 400x300 instead of 640x480 (0.39 of the pixels
# to render, encode and segment; about 7 mm per pixel at the subject, below the 17 mm voxels).
synth:
  width: 400
  height: 300
