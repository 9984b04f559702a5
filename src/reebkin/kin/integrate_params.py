"""The options of the integrate stage (config section ``integrate``).

One frozen dataclass, :class:`IntegrateParams`: the paper's integration of the
piecewise structures (``method: paper``; ``trunk``, ``snap``,
``constant_lengths``), the compact chains (``method: chains``; the
``chain_*`` keys, passed to :func:`reebkin.kin.chains.chain_structure` by
:func:`chain_options`) and the BVH export. The defaults written here are the
only ones: the config schema and config/README.md are generated from them.
"""

import dataclasses

from ..params import param
from .shapeweights import FIT_STARTS, ShapeFitWeights

__all__ = ["IntegrateParams", "chain_options", "METHODS", "TRUNKS", "POSE_FITS", "BVH_ORDERS"]

TRUNKS = ("piecewise", "human")
METHODS = ("paper", "chains")
POSE_FITS = ("none", "volume")
BVH_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


@dataclasses.dataclass(frozen=True)
class IntegrateParams:
    """Integration of the piecewise kinematic structures over all frames (Sec 2.5)."""

    constant_lengths: bool = param(True, "Place every joint at its link's mean length from its "
                                   "parent (directions kept), so the structure is rigid and "
                                   "skeleton.bvh reproduces joints.parquet; false keeps the "
                                   "carried positions (the BVH then deviates by the length "
                                   "changes).")
    trunk: str = param("piecewise", "Trunk joints: 'piecewise' keeps those of the most detailed "
                       "interval, every branch hung from its nearest one (paper); 'human' "
                       "replaces them by a pelvis at the mean of the legs' first joints, a "
                       "thorax at the mean of the arms' first joints and a spine joint halfway, "
                       "legs hung from the pelvis, arms and head from the thorax (branch points "
                       "(4,3) of Sec 2.3 (ii)).", choices=TRUNKS)
    snap: bool = param(False, "Move every joint, frame by frame, to the nearest point of that "
                       "frame's own Reeb graph (its edges at the fitted level), keeping the "
                       "links inside the body; needs the graphs (reebkin integrate --graphs). "
                       "Applied before constant_lengths.")
    method: str = param("chains", "'paper': the most detailed piecewise structure per branch, "
                        "carried over all frames (Sec 2.5); 'chains': a compact structure "
                        "(pelvis, chest (and spine joints), neck, (head,) head end, "
                        "shoulder/elbow/wrist/hand end, "
                        "hip/knee/ankle/foot end) with constant link lengths, fitted to each "
                        "frame's own Reeb graph at chain_level (needs --graphs); trunk, snap and "
                        "constant_lengths are then unused.", choices=METHODS)
    chain_level: int = param(5, "Reeb graph level whose nodes give each frame's branch "
                             "polylines (method 'chains'); the finest level stored is used when "
                             "it is deeper.", minimum=0)
    chain_smooth: int = param(7, "Savitzky-Golay window (frames, odd) over the trunk frames, "
                              "chain corners and end-points before the constant-length fit "
                              "(method 'chains'); 0 or 1: none.", minimum=0)
    chain_placement: str = param("compass", "Per-frame joints of a chain (method 'chains'): "
                                 "'compass' steps the fixed link lengths along the frame's "
                                 "branch polyline; 'ik' a two-link inverse kinematics towards "
                                 "the polyline's corners.", choices=("compass", "ik"))
    chain_trunk: str = param("rigid", "Trunk of method 'chains': 'rigid' one trunk frame per "
                             "frame (pelvis node to neck node) holds hips, shoulders, chest and "
                             "neck; 'split' a pelvis frame "
                             "(lower half of the trunk path) holds the hips and a thorax frame "
                             "(its upper half, square to the pelvis's left) the shoulders and "
                             "neck, joined at the chest (a body bending forward); 'thorax' the "
                             "rigid frame for the hips, the thorax frame above.",
                             choices=("rigid", "split", "thorax"))
    chain_wrist: str = param("area", "Hand link of method 'chains': 'none' the arm ends at the "
                             "hand's end node; 'area' a wrist where the level-set areas narrow "
                             "before the hand widens (median over the frames); 'fraction' a "
                             "wrist at an anthropometric share of the arm before its end.",
                             choices=("none", "area", "fraction"))
    chain_refine: bool = param(True, "Method 'chains': move each frame's joints together onto "
                               "its branch polylines by least squares (links keep their lengths, "
                               "pelvis and thorax their shapes), so a trunk bending or twisting "
                               "carries the hips and shoulders with it.")
    chain_symmetric: bool = param(True, "Method 'chains': a body symmetric left to right (hips "
                                  "and shoulders mirrored in the trunk frame, left and right "
                                  "limbs sharing their link lengths).")
    chain_arm_split: bool = param(True, "Method 'chains': an arm whose upper arm / forearm ratio "
                                  "is outside the human range 0.8-1.6 (its bend seldom seen) is "
                                  "split at the anthropometric ratio 1.27 (Winter 2009).")
    chain_missing_arm: str = param("model", "Method 'chains': an arm a frame's own Reeb graph does "
                                   "not show (touching the torso) is read off the deformed model "
                                   "('model') or interpolated in time from the frames that show "
                                   "it ('interpolate'); chain_pose_fit 'volume' then places it "
                                   "inside the body.",
                                   choices=("model", "interpolate"))
    chain_spine_joints: int = param(3, "Method 'chains': trunk joints between the pelvis and the "
                                    "neck: 1 the chest (the trunk path's middle); 2 also a "
                                    "spine joint a quarter up the path; 3 also an upper chest "
                                    "three quarters up (the "
                                    "shoulders hang from the last; with chain_refine the spine "
                                    "bends between the pelvis and the thorax).", minimum=1,
                                    maximum=3)
    chain_end_weight: float = param(1.0, "Method 'chains' with chain_refine: weight of a branch's "
                                    "end node in the per-frame fit, against one of its branch "
                                    "points (the square root of its residual's weight; "
                                    "reebkin.kin.refine.RefineWeights.ends): 1 weighs it as one "
                                    "branch point, more pulls the limb's end joint to it.",
                                    minimum=0.0)
    chain_pose_fit: str = param("volume", "Method 'chains': 'volume' fits each frame's joints, "
                                "read off its Reeb graph, to the frame's own shape (bones inside "
                                "its visual hull by a share of their learnt thickness and inside "
                                "every camera's silhouette, held to the Reeb-graph joints where "
                                "the data agree; chain_pose_starts says where each frame's "
                                "fit starts; reebkin.kin.shapefit), so that a limb the graph lost is still "
                                "placed in the body; it needs the hulls (reebkin integrate "
                                "--hulls) and reads the silhouettes the hull was carved from "
                                "(--silhouettes). 'none' keeps the Reeb-graph joints.",
                                choices=POSE_FITS)
    chain_pose_coverage: float = param(ShapeFitWeights.coverage, "Method 'chains' with "
                                       "chain_pose_fit 'volume': weight of the coverage term "
                                       "(reebkin.kin.shapefit.ShapeFitWeights.coverage): hull "
                                       "voxels farther from every bone than its thickness pull "
                                       "the nearest bone to them, which places a limb the Reeb "
                                       "graph lost (an arm against the torso) in its own voxels; "
                                       "0 leaves the bones only inside the hull and silhouettes.",
                                       minimum=0.0)
    chain_pose_starts: str = param(FIT_STARTS[0], "Method 'chains' with chain_pose_fit 'volume': "
                                   "where each frame's fit starts. 'track': from the frame's own "
                                   "joints read off its Reeb graph and from the previous frame's "
                                   "fit, moved with the root of the frame's own joints, and the "
                                   "fit of the lower cost is kept; the frames are fitted in order "
                                   "in runs of reebkin.kin.shapefit.TRACK_FRAMES, the runs in "
                                   "parallel (mean Edist of the development datasets 1.576 % of "
                                   "height, README, session 14). 'prior': from the frame's own "
                                   "joints only, every frame on its own (1.626 %).",
                                   choices=FIT_STARTS)
    chain_pose_smooth: bool = param(False, "Method 'chains' with chain_pose_fit 'volume': smooth "
                                    "the fitted joints in time (the chain_smooth window). The fit "
                                    "starts from joints already smoothed; smoothing its result "
                                    "again lowered Edist on the development clips by 0.4-2.7 mm "
                                    "(measured with session 8's fit), but moves fast limbs back "
                                    "out of the silhouettes (joints inside every silhouette: "
                                    "child_rope 99.9 -> 94.4 %, rg_dance_a 99.8 -> 95.3 %).")
    bvh_order: str = param("ZXY", "Euler order of the BVH rotation channels.", choices=BVH_ORDERS)
    bvh_unit_scale: float = param(0.01, "Metres per BVH file unit (0.01 writes centimetres).",
                                  exclusive_minimum=0.0)


def chain_options(params):
    """The keyword options of :func:`reebkin.kin.chains.chain_structure` set by `params`.

    Examples
    --------
    >>> opts = chain_options(IntegrateParams())
    >>> opts["trunk"], opts["spine_joints"], opts["smooth_window"]
    ('rigid', 3, 7)
    """
    return dict(smooth_window=params.chain_smooth, placement=params.chain_placement,
                trunk=params.chain_trunk, wrist=params.chain_wrist, refine=params.chain_refine,
                symmetric=params.chain_symmetric, arm_split=params.chain_arm_split,
                missing_arm=params.chain_missing_arm, spine_joints=params.chain_spine_joints,
                end_weight=params.chain_end_weight)
