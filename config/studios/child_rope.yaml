# The real 10-camera capture ../shared/data/real/child_rope as published (read-only there): a
# projection-matrix file camNN/cam_par.txt and unpadded masks camNN/{frame}.png per camera, Z up,
# metres, frames 0-159 at 25 fps, no ground truth. The data directory is the config entry's 'path'
# (config/child_rope.yaml); this manifest only describes its layout.
fps: 25
frames: {first: 0, last: 159}
cameras: [cam00, cam01, cam02, cam03, cam04, cam05, cam06, cam07, cam08, cam09]
up: z
unit: 1.0
calibration: {format: pmatrix, path: "{camera}/cam_par.txt"}
silhouettes: "{camera}/{frame}.png"
