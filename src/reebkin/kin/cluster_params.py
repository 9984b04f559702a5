"""The options of the cluster stage (config section ``cluster``).

One frozen dataclass, :class:`ClusterParams`: the rigidity measure and its
threshold (Eq 10-11, :mod:`reebkin.kin.rigidsegments`), the trunk and the
per-chain budget (:mod:`reebkin.kin.chaincuts`), the joint placement
(:mod:`reebkin.kin.segmentjoints`) and the facing that tells left from right
(:mod:`reebkin.kin.branchlabels`). The defaults written here are the only
ones: the config schema and config/README.md are generated from them.
"""

import dataclasses

from ..params import param

__all__ = ["ClusterParams", "JOINTS", "FACINGS"]

JOINTS = ("boundary", "rotation_centre", "cut_midpoint")
FACINGS = ("motion", "+x", "-x", "+z", "-z")


@dataclasses.dataclass(frozen=True)
class ClusterParams:
    """Clustering of model nodes into rigid segments (Sec 2.5, Eq 10-11)."""

    rigidity: str = param("correlation", "Rigidity measure between neighbouring nodes: "
                          "'correlation' is the velocity cross-correlation r of Eq 10 (paper); "
                          "'distance' is the standard deviation of their distance over the "
                          "interval.", choices=("correlation", "distance"))
    threshold: float = param(0.9, "Neighbours with cross-correlation r (Eq 10) at least this "
                             "merge into one rigid segment (rigidity 'correlation').",
                             minimum=-1.0, maximum=1.0)
    distance_tolerance: float = param(0.005, "Neighbours whose distance varies by at most this "
                                      "standard deviation (m) merge (rigidity 'distance').",
                                      minimum=0.0)
    rigidity_check: float = param(0.0, "If > 0, refuse a merge when two nodes of the two "
                                  "clusters change their distance by more than this standard "
                                  "deviation (m); 0 merges on the edge measure alone (paper). "
                                  "Rigidity 'distance' always checks with distance_tolerance.",
                                  minimum=0.0)
    still_speed: float = param(0.0, "Nodes whose velocity varies by at most this RMS (m per "
                               "frame) count as still, like nodes without any velocity variance "
                               "(r undefined); > 0 keeps noise-dominated nodes out of Eq 10. "
                               "0: only exactly steady nodes (paper).", minimum=0.0)
    joints: str = param("boundary", "Joint placement: 'boundary' takes the boundary node that "
                        "moves most rigidly with both segments (paper); 'rotation_centre' the "
                        "least-squares point fixed in both segments; 'cut_midpoint' the mean of "
                        "the midpoints of the graph edges cut between the two segments (where "
                        "their level-set pieces meet).",
                        choices=JOINTS)
    facing: str = param("motion", "Facing direction that tells left from right: 'motion' is "
                        "the horizontal travel over the interval (falling back to +z when the "
                        "body does not travel), or a fixed world axis.", choices=FACINGS)
    trunk: str = param("threshold", "Trunk segments: 'threshold' clusters trunk nodes like any "
                       "other (paper); 'rigid' makes every trunk node (off the five end chains) "
                       "one rigid segment, the frame the limbs turn in.",
                       choices=("threshold", "rigid"))
    branch_segments: int = param(0, "If > 0, cut each end chain (head, arms, legs) into this "
                                 "many contiguous pieces of least summed variance of their node "
                                 "distances (its first nodes may join the trunk); 0 keeps the "
                                 "segments of the threshold (paper).", minimum=0)
