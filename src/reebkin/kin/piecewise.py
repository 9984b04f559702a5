"""The piecewise kinematic structure of one fitting interval and its kin.json (Sec 2.5).

:class:`PiecewiseStructure` is what the cluster stage
(:func:`reebkin.kin.cluster.piecewise_structure`) gives per interval and the
integrate stage reads: segments, branch labels, the joint tree and each
joint's track. :func:`save_structure` and :func:`load_structure` write and
read it as ``results/kin/{ds}/{interval}.kin.json``.
"""

import dataclasses
import json

import numpy as np

from ..atomic import write_json
from ..errors import ReebkinError

__all__ = ["PiecewiseStructure", "save_structure", "load_structure"]


@dataclasses.dataclass(frozen=True, eq=False)
class PiecewiseStructure:
    """The kinematic structure of one fitting interval.

    Attributes
    ----------
    frames : (T,) int64
    node_segment : (n,) int64
        Segment of each model node.
    node_branch : tuple of str, length n
        Branch of each model node (``"trunk"`` off the end chains).
    segment_branch : tuple of str, length S
    joint_names, joint_branches : tuple of str, length J
    joint_parents : (J,) int64
        Parent joint, -1 for the root; ``joint_parents[j] < j``.
    joint_kinds : tuple of str, length J
        ``"root"``, ``"joint"`` (between two segments) or ``"end"`` (graph end-point).
    joint_segment : (J,) int64
        Segment that a joint leads into (its children lie in it); end sites: their own.
    joint_positions : (T, J, 3) float64
        World metres.
    edge_rigidity : (e,) float64
        The edge measure (r of Eq 10, or distance std); NaN where undefined.
    facing : (3,) float64
        Unit horizontal facing direction used for left/right.
    notes : tuple of str
        What was degenerate and how it was handled.
    """

    frames: np.ndarray
    node_segment: np.ndarray
    node_branch: tuple
    segment_branch: tuple
    joint_names: tuple
    joint_parents: np.ndarray
    joint_branches: tuple
    joint_kinds: tuple
    joint_segment: np.ndarray
    joint_positions: np.ndarray
    edge_rigidity: np.ndarray
    facing: np.ndarray
    notes: tuple = ()

    def link_lengths(self):
        """Per-frame length of the link to each joint's parent.

        Returns
        -------
        (T, J) float64
            NaN in the root's column.
        """
        lengths = np.full(self.joint_positions.shape[:2], np.nan)
        for j, p in enumerate(self.joint_parents):
            if p >= 0:
                lengths[:, j] = np.linalg.norm(self.joint_positions[:, j] - self.joint_positions[:, p],
                                               axis=1)
        return lengths


def save_structure(path, structure, *, extra=None):
    """Write a piecewise structure as kin.json (atomically).

    Parameters
    ----------
    path : str or Path
    structure : PiecewiseStructure
    extra : dict, optional
        More top-level keys (model_frame, params, source file).
    """
    s = structure
    lengths = s.link_lengths()
    segments = []
    for k, branch in enumerate(s.segment_branch):
        into = [s.joint_names[j] for j in range(len(s.joint_names))
                if s.joint_segment[j] == k and s.joint_kinds[j] != "end"]
        segments.append({"id": k, "branch": branch,
                         "nodes": np.flatnonzero(s.node_segment == k).tolist(),
                         "joint": into[0] if into else None})
    joints = [{"name": s.joint_names[j],
               "parent": s.joint_names[p] if p >= 0 else None,
               "branch": s.joint_branches[j], "kind": s.joint_kinds[j],
               "segment": int(s.joint_segment[j]),
               "positions_m": np.round(s.joint_positions[:, j], 9).tolist()}
              for j, p in enumerate(s.joint_parents)]
    links = [{"parent": s.joint_names[p], "child": s.joint_names[j],
              "length_m": float(np.mean(lengths[:, j])), "length_std_m": float(np.std(lengths[:, j]))}
             for j, p in enumerate(s.joint_parents) if p >= 0]
    doc = {"frames": s.frames.tolist(), "node_segment": s.node_segment.tolist(),
           "node_branch": list(s.node_branch), "segments": segments, "joints": joints,
           "links": links, "edge_rigidity": [None if not np.isfinite(v) else float(v)
                                             for v in s.edge_rigidity],
           "facing": s.facing.tolist(), "notes": list(s.notes)}
    doc.update(extra or {})
    write_json(path, doc)


def load_structure(path):
    """Read a kin.json written by :func:`save_structure`.

    Returns
    -------
    PiecewiseStructure
    """
    try:
        with open(path) as fh:
            doc = json.load(fh)
        joints = doc["joints"]
        index = {j["name"]: k for k, j in enumerate(joints)}
        positions = np.array([j["positions_m"] for j in joints], dtype=np.float64)
        return PiecewiseStructure(
            frames=np.array(doc["frames"], dtype=np.int64),
            node_segment=np.array(doc["node_segment"], dtype=np.int64),
            node_branch=tuple(doc["node_branch"]),
            segment_branch=tuple(seg["branch"] for seg in doc["segments"]),
            joint_names=tuple(j["name"] for j in joints),
            joint_parents=np.array([index[j["parent"]] if j["parent"] is not None else -1
                                    for j in joints], dtype=np.int64),
            joint_branches=tuple(j["branch"] for j in joints),
            joint_kinds=tuple(j["kind"] for j in joints),
            joint_segment=np.array([j["segment"] for j in joints], dtype=np.int64),
            joint_positions=positions.transpose(1, 0, 2).reshape(len(doc["frames"]), len(joints), 3),
            edge_rigidity=np.array([np.nan if v is None else v for v in doc["edge_rigidity"]],
                                   dtype=np.float64),
            facing=np.array(doc["facing"], dtype=np.float64), notes=tuple(doc["notes"]))
    except (OSError, ValueError, KeyError, TypeError, IndexError) as exc:
        raise ReebkinError(f"{path}: not a readable kin.json ({exc}); re-run the cluster stage")
