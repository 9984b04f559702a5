"""A small articulated body (pelvis, spine, hips, knees, chest, neck, shoulders, elbows) for the
tests of reebkin.kin.articulation and reebkin.kin.refine."""

import numpy as np

# A small body: pelvis 0 with spine 1 and hips 2, 3; knees 4, 5; chest 6 with neck 7 and
# shoulders 8, 9; elbows 10, 11.
BODY_PARENTS = np.array([-1, 0, 0, 0, 2, 3, 1, 6, 6, 6, 8, 9])
BODY = np.array([[0.0, 1.0, 0], [0, 1.1, 0], [0.1, 0.95, 0], [-0.1, 0.95, 0], [0.1, 0.5, 0.05],
                 [-0.1, 0.5, -0.05], [0, 1.4, 0.02], [0, 1.5, 0], [0.18, 1.45, 0],
                 [-0.18, 1.45, 0], [0.22, 1.15, 0.05], [-0.2, 1.15, -0.05]])


def body_pairs(pose):
    pairs = []
    for group in ((0, 1, 2, 3), (6, 7, 8, 9)):
        for i, a in enumerate(group):
            for b in group[i + 1:]:
                pairs.append((a, b, float(np.linalg.norm(pose[a] - pose[b]))))
    return pairs


def body_lengths(pose):
    out = np.zeros(len(BODY_PARENTS))
    out[1:] = np.linalg.norm(pose[1:] - pose[BODY_PARENTS[1:]], axis=1)
    return out


def along(pose, joints, n=8):
    """Points along the links to `joints` (none at their starts)."""
    s = np.linspace(0.1, 1.0, n)[:, None]
    starts = pose[BODY_PARENTS[joints]]
    return np.vstack([a + s * (b - a) for a, b in zip(starts, pose[joints])])
