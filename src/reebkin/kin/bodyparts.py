"""The body's vocabulary: branch names, joint names and the human-like topology.

Every kinematic module names the same parts of a person: a trunk and five
branches (Sec 2.3: five end-points, branch points (4, 3) or (3, 3, 3)), the
limb chains hung from it and the joints of the compact structure. They are
written here once, so that a module that labels branches (``cluster``), one
that joins intervals (``integrate``) and one that fits chains (``chains``)
agree on them without importing each other.
"""

__all__ = ["BRANCHES", "FIVE", "LIMBS", "PAIRS", "LIMB_LINKS", "LIMB_NAMES", "SPINE_NAMES",
           "SPINE_SHARES", "PELVIS_BRANCHES", "THORAX_BRANCHES", "end_joint",
           "limb_kind", "rigid_groups"]

#: The trunk and the five branches, in the order tables and figures list them.
BRANCHES = ("trunk", "head", "left_arm", "right_arm", "left_leg", "right_leg")
#: The five branches with an end-point, in the order of every (..., 5, 3) end-point array.
FIVE = BRANCHES[1:]
#: The four limbs: chains hung from the trunk by a root joint (shoulder, hip).
LIMBS = FIVE[1:]
#: Left and right limbs of each pair, arms first.
PAIRS = (("left_arm", "right_arm"), ("left_leg", "right_leg"))
#: Links of each limb chain from its root joint: upper limb, lower limb (+ foot); the wrist
#: of a nearly straight arm bends too little to be seen, so the arm ends at the hand.
LIMB_LINKS = {"left_arm": 2, "right_arm": 2, "left_leg": 3, "right_leg": 3}
#: Joint names along each kind of limb from its root.
LIMB_NAMES = {"arm": ("shoulder", "elbow", "wrist"), "leg": ("hip", "knee", "ankle")}
#: Trunk joints between the pelvis and the neck, by their number, and their shares of the
#: trunk path's arc length: the chest at its middle (where the split trunk's two frames
#: meet, so no link crosses from one frame to the other), the spine and upper chest halfway
#: to either end.
SPINE_NAMES = {1: ("chest",), 2: ("spine", "chest"), 3: ("spine", "chest", "upper_chest")}
SPINE_SHARES = {1: (0.5,), 2: (0.25, 0.5), 3: (0.25, 0.5, 0.75)}
#: Branches whose first joints define the pelvis and the thorax (Sec 2.3 (ii): the three-way
#: and the four-way branch point).
PELVIS_BRANCHES = ("left_leg", "right_leg")
THORAX_BRANCHES = ("left_arm", "right_arm")


def end_joint(branch):
    """Name of a branch's end joint (end site), in the piecewise and the compact structures.

    Examples
    --------
    >>> end_joint("head"), end_joint("left_arm")
    ('head_end', 'left_arm_end')
    """
    return f"{branch}_end"


def limb_kind(branch):
    """``"arm"`` or ``"leg"`` for a limb branch.

    Examples
    --------
    >>> limb_kind("right_leg")
    'leg'
    """
    return branch.split("_")[1]


def rigid_groups(spine):
    """Joint names of the pelvis and the thorax, the two rigid groups of the trunk.

    Parameters
    ----------
    spine : sequence of str
        The trunk joints between the pelvis and the neck, bottom up (at least one).

    Returns
    -------
    tuple of two tuples of str
        The pelvis, the first spine joint and the hips; the last spine joint,
        the neck and the shoulders.

    Examples
    --------
    >>> rigid_groups(("spine", "chest"))[1]
    ('chest', 'neck', 'left_shoulder', 'right_shoulder')
    """
    return (("pelvis", spine[0], "left_hip", "right_hip"),
            (spine[-1], "neck", "left_shoulder", "right_shoulder"))
