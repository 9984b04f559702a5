# The default run: the paper's CG experiment (Sec 3.2) on real motion capture, with the
# recommended options (the library's defaults: the chain-fitting integration, `integrate.method:
# chains`); config/paper.yaml runs the paper's own integration. Every key not given here takes
# its default; config/README.md explains every key.
seed: 0

datasets:
  walk:
    kind: deepmimic
    clip: walk
    loops: 2
    fps: 30
