"""Tiny limb polylines and star-shaped Reeb-like graphs (tests of reebkin.kin's chain modules)."""

import numpy as np

FIVE = ("head", "left_arm", "right_arm", "left_leg", "right_leg")


def bent(elbow_angle, upper=0.3, lower=0.25):
    """Root, elbow and end of a two-link arm in the xy plane bent by `elbow_angle`."""
    root = np.zeros(3)
    elbow = root + upper * np.array([0.0, -1.0, 0.0])
    end = elbow + lower * np.array([np.sin(elbow_angle), -np.cos(elbow_angle), 0.0])
    return root, elbow, end


def sliding_nodes(points, spacing, offset):
    """Nodes every `spacing` along a polyline, shifted along it by `offset` (sliding)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    arc = np.r_[0.0, np.cumsum(seg)]
    s = np.r_[np.arange(offset, arc[-1], spacing), arc[-1]]
    return np.stack([np.interp(s, arc, points[:, k]) for k in range(3)], axis=1)


def star_graph(centre_low, centre_high, ends, per_chain=4):
    """A tree: trunk low-high, head and arms from high, legs from low, nodes along each."""
    nodes = [centre_low, centre_high]
    edges = [(0, 1)]
    end_index = {}
    for b, tips in ends.items():
        start = 0 if b.endswith("leg") else 1
        prev = start
        for p in tips:
            nodes.append(p)
            edges.append((prev, len(nodes) - 1))
            prev = len(nodes) - 1
        end_index[b] = prev
    return np.array(nodes, dtype=np.float64), np.array(edges, dtype=np.int64), end_index
