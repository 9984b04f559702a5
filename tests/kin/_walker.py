"""Node tracks of small moving bodies for the tests of the piecewise structure (Sec 2.5).

A two-link arm about one hinge, and a stick figure walking with swinging two-link limbs.
"""

import numpy as np

# Boundary joints sit on a node; the nodes next to the hinge are GAP from it.
GAP = 0.01


def two_link_arm(n_frames=20, k=5, spacing=0.03):
    """Two rigid chains of k nodes rotating differently about one fixed hinge."""
    t = np.arange(n_frames)
    hinge = np.array([0.1, 1.0, 0.2])
    rho = GAP + spacing * np.arange(k)
    tracks = []
    for angle in (0.4 * np.sin(0.3 * t), np.pi + 0.8 * np.sin(0.25 * t + 1.0)):
        d = np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], axis=1)
        tracks.append(hinge + rho[None, :, None] * d[:, None, :])
    positions = np.concatenate(tracks, axis=1)
    edges = [[i, i + 1] for i in range(k - 1)] + [[k + i, k + i + 1] for i in range(k - 1)]
    edges.append([0, k])
    return t.astype(np.int64), positions, np.array(edges, dtype=np.int64), hinge


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def walker(n_frames=20, speed=0.02):
    """A stick figure walking along +z: rigid trunk and head, swinging two-link limbs.

    Returns frames, positions (T,n,3), edges, and the node index of each end-point.
    """
    t = np.arange(n_frames)
    rest, edges, ends, limbs = [], [], {}, []

    def chain(start, points, parent):
        ids = []
        for p in points:
            rest.append(np.asarray(p, dtype=float))
            ids.append(len(rest) - 1)
            edges.append([parent, ids[-1]])
            parent = ids[-1]
        return ids

    rest.append(np.array([0.0, 0.9, 0.0]))
    trunk = [0] + chain(0, [[0, 0.9 + 0.1 * i, 0] for i in range(1, 7)], 0)
    head = chain(0, [[0, 1.5 + 0.08 * i, 0] for i in range(1, 4)], trunk[-1])
    ends["head"] = head[-1]
    for side, x in (("left", 1.0), ("right", -1.0)):
        arm = chain(0, [[x * (0.15 + 0.02 * i), 1.4 - 0.07 * i, 0] for i in range(1, 9)],
                    trunk[-2])
        leg = chain(0, [[x * 0.1, 0.9 - 0.1 * i, 0] for i in range(1, 9)], trunk[0])
        ends[f"{side}_arm"], ends[f"{side}_leg"] = arm[-1], leg[-1]
        phase = 0.0 if side == "left" else np.pi
        limbs.append((arm, np.array([x * 0.15, 1.4, 0]), 0.5 * np.sin(0.4 * t + phase), 0.9))
        limbs.append((leg, np.array([x * 0.1, 0.9, 0]), 0.4 * np.sin(0.4 * t + phase + 2.0), -0.9))
    rest = np.array(rest)
    positions = np.repeat(rest[None], n_frames, axis=0)
    for ids, pivot, swing, bend in limbs:
        upper, lower = ids[:4], ids[4:]
        knee = rest[upper[-1]]
        for f in range(n_frames):
            r1 = rot_x(swing[f])
            r2 = r1 @ rot_x(bend * (1 + np.sin(0.7 * f)))
            positions[f, upper] = pivot + (rest[upper] - pivot) @ r1.T
            elbow = pivot + (knee - pivot) @ r1.T
            positions[f, lower] = elbow + (rest[lower] - knee) @ r2.T
    positions[:, :, 2] += speed * t[:, None]
    return t.astype(np.int64), positions, np.array(edges, dtype=np.int64), ends

