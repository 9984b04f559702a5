# The default run: the paper's CG experiment (Sec 3.2) on real motion capture, with the
# chain-fitting integration (the paper's own integration is `integrate: {method: paper}`, the
# library default; config/paper.yaml runs it). Every key is explained in config/README.md.
seed: 0

datasets:
  walk:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30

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

# The per-frame kimimaro peer reduced to the same joint budget as the acquired structure (23).
peer:
  budget: 23
