"""Body variants of the synthetic subject: other proportions, builds, clothes and hair.

The CG experiment so far films one body (:mod:`reebkin.synth.body`, called
``"adult"`` here). A real capture films other people: children, heavy
builds, people in dresses, loose tops or with long hair, whose visual hulls
merge parts that the adult body keeps apart. Each variant here keeps the
ground truth exact: the joints evaluated are those of the skeleton the body
is posed on.

* ``"child"``: the skeleton is re-proportioned (shorter limbs relative to
  the trunk, a head of about 1/5.5 of the height) and scaled to 1.2 m; the
  clip's joint rotations are kept and its root travel scaled with the legs
  (:func:`reproportion_motion`). The body's primitives are the adult's, laid
  on the new bones.
* ``"heavy"``: thicker limbs, a wider and deeper torso and a belly.
* ``"dress"``: a skirt, a thick sheet hanging from the hips whose hem follows
  the knees, so the legs merge above the knees.
* ``"loose_top"``: a loose shirt, a thick web from each upper arm to the
  torso's flank that fills the armpit.
* ``"long_hair"``: a volume from the back of the head down to the shoulder
  blades, merging the head with the upper back.

The clothes are rounded triangles (a triangle thickened by a radius), whose
exact distance is :func:`triangle_sdf`.
"""

import numpy as np

__all__ = ["BODIES", "CHILD_HEIGHT", "CHILD_HEAD_FRACTION", "CHILD_LEG_SCALE", "CHILD_ARM_SCALE",
           "HEAVY", "body_motion", "reproportion_motion", "thicken_radii", "garment_triangles", "hair_cone",
           "triangle_sdf", "triangle_boxes"]

#: Body variants, ``"adult"`` being the project's CG body.
BODIES = ("adult", "child", "heavy", "dress", "loose_top", "long_hair")

#: Standing height of the child, metres (a 6-7 year old).
CHILD_HEIGHT = 1.2
#: Head height (chin to head top) over standing height of the child (an adult's is about 1/7.5).
CHILD_HEAD_FRACTION = 1.0 / 5.5
#: Leg and arm bone lengths of the child relative to its trunk, against the adult's.
CHILD_LEG_SCALE, CHILD_ARM_SCALE = 0.86, 0.88

#: Radius multipliers of the heavy build (limbs, neck, shoulders; torso widths and depths), and
#: the belly's forward shift as a fraction of the abdomen's depth.
HEAVY = {"limb": 1.3, "neck": 1.35, "chest_width": 1.2, "chest_depth": 1.3, "abdomen_width": 1.35,
         "abdomen_depth": 1.75, "pelvis_width": 1.2, "pelvis_depth": 1.35, "belly_forward": 0.3}

# Clothes and hair, in fractions of the body's own radii and lengths.
_SKIRT_THICKNESS = 1.0     # x knee radius: the sheet's half thickness
_SKIRT_FLARE = 0.8         # x knee radius: hem corners outside the knees, sideways
_SKIRT_HIP_OUT = 0.6       # x thigh-top radius: waist corners outside the hips, sideways
_TOP_THICKNESS = 0.75      # x elbow radius: the web's half thickness
_TOP_ARM_REACH = 0.7       # share of the upper arm, from the shoulder, the web holds
_TOP_FLANK = 0.6           # x chest half width: the flank point's distance from the midline
_HAIR_BACK = 0.5           # x head depth: the hair's top sits this far behind the head centre
_HAIR_TOP_RADIUS = 0.85    # x head width
_HAIR_DROP = 0.55          # x shoulders-to-chest distance: the hair's end below the shoulders
_HAIR_END_BACK = 0.7       # x chest depth: the hair's end behind the spine
_HAIR_END_RADIUS = 0.55    # x chest depth

_TINY = 1e-12


def body_motion(motion, body):
    """The motion as the body variant `body` performs it.

    Parameters
    ----------
    motion : reebkin.mocap.Motion
    body : str
        One of :data:`BODIES`.

    Returns
    -------
    reebkin.mocap.Motion
        `motion` itself but for ``"child"``, whose skeleton is re-proportioned
        by :func:`reproportion_motion` with the ``CHILD_*`` constants.

    Raises
    ------
    ValueError
        For a body not in :data:`BODIES`.
    """
    if body not in BODIES:
        raise ValueError(f"body {body!r}: choose one of {', '.join(BODIES)}")
    if body != "child":
        return motion
    return reproportion_motion(motion, height=CHILD_HEIGHT, head_fraction=CHILD_HEAD_FRACTION,
                               leg_scale=CHILD_LEG_SCALE, arm_scale=CHILD_ARM_SCALE)


def reproportion_motion(motion, *, height, head_fraction, leg_scale, arm_scale):
    """The motion on a skeleton with other proportions and height.

    Parameters
    ----------
    motion : reebkin.mocap.Motion
        A humanoid (see :func:`reebkin.mocap.groundtruth.body_parts`).
    height : float
        Standing height of the new skeleton
        (:func:`reebkin.mocap.groundtruth.standing_height`), metres.
    head_fraction : float
        Head height over standing height. The head is the CG body's head
        ellipsoid, whose height is a fixed share of the neck-to-head-top
        distance (:mod:`reebkin.synth.body`).
    leg_scale, arm_scale : float
        Length of every bone from the knee (elbow) down, relative to the
        trunk's, against the clip's skeleton.

    Returns
    -------
    reebkin.mocap.Motion
        Same joints, names and local rotations, new bone offsets; the root's
        world position scaled by the ratio of the new leg length to the old,
        so that the feet stay on the floor and the strides keep their share
        of the leg.

    Examples
    --------
    >>> from reebkin.mocap import load_deepmimic, standing_height
    >>> m = reproportion_motion(load_deepmimic("walk"), height=1.2, head_fraction=0.18,
    ...                         leg_scale=0.9, arm_scale=0.9)
    >>> round(standing_height(m.skeleton), 6)
    1.2
    """
    from ..mocap import Motion, Skeleton, forward_kinematics, local_rotations
    from ..mocap.groundtruth import body_parts, standing_height
    from .body import HEAD_HALF_HEIGHT

    if not (height > 0 and 0 < head_fraction < 0.5 and leg_scale > 0 and arm_scale > 0):
        raise ValueError("reproportion_motion: height, leg_scale and arm_scale must be positive and "
                         "head_fraction in (0, 0.5)")
    sk = motion.skeleton
    parts = body_parts(sk)
    factor = np.ones(sk.n_joints)
    for side in "lr":
        factor[_subtree(sk, parts[f"{side}_knee"])] = leg_scale
        factor[_subtree(sk, parts[f"{side}_elbow"])] = arm_scale
    head = _subtree(sk, parts["neck"])[1:]
    limbs = Skeleton(sk.names, sk.parents, sk.offsets * factor[:, None])
    # The head chain is upright in the rest pose: its factor adds its vertical extent to the
    # height and its length to the head, so the head's share is met in closed form.
    top = _rest(limbs)[parts["head_top"]] - _rest(limbs)[parts["neck"]]
    head_length, head_rise = float(np.linalg.norm(top)), float(top[1])
    rest_of_body = standing_height(limbs) - head_rise
    head_height = 2.0 * HEAD_HALF_HEIGHT * head_length
    denominator = head_height / head_fraction - head_rise
    if denominator <= 0:
        raise ValueError(f"reproportion_motion: head_fraction {head_fraction} cannot be met by this skeleton")
    factor[head] *= rest_of_body / denominator
    shaped = Skeleton(sk.names, sk.parents, sk.offsets * factor[:, None])
    scale = height / standing_height(shaped)
    offsets = sk.offsets * (factor * scale)[:, None]

    def leg(s):
        return float(sum(np.linalg.norm(s.offsets[j]) for j in _chain(s, parts["l_ankle"], parts["l_hip"])))

    new = Skeleton(sk.names, sk.parents, offsets)
    travel = leg(new) / leg(sk)
    offsets[0] = sk.offsets[0] * travel
    new = Skeleton(sk.names, sk.parents, offsets)
    positions, rotations = forward_kinematics(new, motion.positions[:, 0] * travel,
                                              local_rotations(sk, motion.rotations))
    return Motion(new, positions, rotations, motion.fps)


def _rest(skeleton):
    from ..mocap import rest_positions

    return rest_positions(skeleton)


def _subtree(skeleton, j):
    """Joint `j` and all its descendants, (k,) int64 increasing (topological order)."""
    inside = np.zeros(skeleton.n_joints, dtype=bool)
    inside[j] = True
    for k in range(j + 1, skeleton.n_joints):
        inside[k] = inside[skeleton.parents[k]]
    return np.flatnonzero(inside)


def _chain(skeleton, j, stop):
    """Joints from `j` up to (excluding) its ancestor `stop`."""
    out = []
    while j != stop and j >= 0:
        out.append(j)
        j = int(skeleton.parents[j])
    return out


def garment_triangles(body, p, radii):
    """Rounded triangles of the clothes of `body` posed at the role positions `p`.

    Parameters
    ----------
    body : str
        One of :data:`BODIES`; only ``"dress"`` and ``"loose_top"`` have any.
    p : dict of str to (3,) float64
        World position of every role of :data:`reebkin.synth.body.BODY_ROLES`.
    radii : dict
        The body's rest radii (``BodyModel._radii``).

    Returns
    -------
    triangles : (t, 10) float64
        ``a (3), b (3), c (3), r``.
    names : list of str, length t
        Body part of each (``"skirt"`` or ``"chest"``).
    """
    tris, names = [], []
    if body == "dress":
        lateral = p["l_hip"] - p["r_hip"]
        lateral = lateral / max(float(np.linalg.norm(lateral)), _TINY)
        knees = p["l_knee"] - p["r_knee"]
        knees = knees / max(float(np.linalg.norm(knees)), _TINY)
        out_hip = _SKIRT_HIP_OUT * 0.5 * (radii["l"]["hip"] + radii["r"]["hip"])
        r_knee = 0.5 * (radii["l"]["knee"] + radii["r"]["knee"])
        waist_l, waist_r = p["l_hip"] + out_hip * lateral, p["r_hip"] - out_hip * lateral
        hem_l, hem_r = p["l_knee"] + _SKIRT_FLARE * r_knee * knees, p["r_knee"] - _SKIRT_FLARE * r_knee * knees
        r = _SKIRT_THICKNESS * r_knee
        tris += [np.concatenate([waist_l, waist_r, hem_r, [r]]), np.concatenate([waist_l, hem_r, hem_l, [r]])]
        names += ["skirt", "skirt"]
    elif body == "loose_top":
        shoulders = 0.5 * (p["l_shoulder"] + p["r_shoulder"])
        lat = p["l_shoulder"] - p["r_shoulder"]
        lat = lat / max(float(np.linalg.norm(lat)), _TINY)
        up = shoulders - p["chest"]
        up = up - (up @ lat) * lat
        up = up / max(float(np.linalg.norm(up)), _TINY)
        chest_w = radii["torso"]["chest"][0]
        for side, sign in (("l", 1.0), ("r", -1.0)):
            shoulder, elbow = p[f"{side}_shoulder"], p[f"{side}_elbow"]
            upper = float(np.linalg.norm(elbow - shoulder))
            arm = shoulder + _TOP_ARM_REACH * (elbow - shoulder)
            flank = shoulders + sign * _TOP_FLANK * chest_w * lat - _TOP_ARM_REACH * upper * up
            r = _TOP_THICKNESS * radii[side]["elbow"]
            tris.append(np.concatenate([shoulder, arm, flank, [r]]))
            names.append("chest")
    return (np.array(tris, dtype=np.float64).reshape(-1, 10), names)


def hair_cone(p, head_axes, chest_axes, radii):
    """The long hair: a round cone from behind the head to between the shoulder blades.

    Parameters
    ----------
    p : dict of str to (3,) float64
    head_axes, chest_axes : (3, 3) float64
        Rows (lateral, up, forward) of the head and the chest.
    radii : dict

    Returns
    -------
    (8,) float64
        ``a (3), b (3), r_a, r_b`` as the body's tapered capsules.
    """
    t = radii["torso"]
    head_w, head_h, head_d = t["head"]
    head_centre = p["head_top"] - head_h * head_axes[1]
    top = head_centre - _HAIR_BACK * head_d * head_axes[2]
    shoulders = 0.5 * (p["l_shoulder"] + p["r_shoulder"])
    upper_spine = float(np.linalg.norm(shoulders - p["chest"]))
    chest_d = t["chest"][2]
    end = shoulders - _HAIR_DROP * upper_spine * chest_axes[1] - _HAIR_END_BACK * chest_d * chest_axes[2]
    return np.concatenate([top, end, [_HAIR_TOP_RADIUS * head_w, _HAIR_END_RADIUS * chest_d]])

def thicken_radii(radii):
    """Make a body's rest radii (``BodyModel._radii``) those of the heavy build, in place.

    Limbs, neck and shoulders are thicker, the torso wider and deeper, and the
    abdomen is moved forward into a belly (:data:`HEAVY`).
    """
    for side in "lr":
        for joint in ("hip", "knee", "ankle", "shoulder", "elbow", "wrist"):
            radii[side][joint] *= HEAVY["limb"]
    t = radii["torso"]
    w, h, d = t["chest"]
    t["chest"] = (HEAVY["chest_width"] * w, h, HEAVY["chest_depth"] * d)
    w, h, d = t["abdomen"]
    t["abdomen"] = (HEAVY["abdomen_width"] * w, h, HEAVY["abdomen_depth"] * d)
    t["belly_forward"] = HEAVY["belly_forward"] * d * HEAVY["abdomen_depth"]
    w, h, d = t["pelvis"]
    t["pelvis"] = (HEAVY["pelvis_width"] * w, h, HEAVY["pelvis_depth"] * d)
    t["neck"] *= HEAVY["neck"]
    t["yoke"] = (HEAVY["neck"] * t["yoke"][0], HEAVY["limb"] * t["yoke"][1])


def triangle_boxes(triangles):
    """Boxes ``(t, 2, 3)`` (lowest, highest corner) around rounded triangles ``(t, 10)``."""
    if len(triangles) == 0:
        return np.zeros((0, 2, 3))
    v = triangles[:, :9].reshape(-1, 3, 3)
    r = triangles[:, 9:10]
    return np.stack([v.min(axis=1) - r, v.max(axis=1) + r], axis=1)


def triangle_sdf(triangle, px, py, pz):
    """Exact signed distance to a rounded triangle: the distance to the triangle minus its radius.

    Parameters
    ----------
    triangle : (10,) float64
        ``a (3), b (3), c (3), r``.
    px, py, pz : array_like
        Point coordinates, broadcast together.

    Returns
    -------
    ndarray
        Negative inside.

    References
    ----------
    .. [1] I. Quilez, "distance functions" (triangle, unsigned),
       https://iquilezles.org/articles/distfunctions/

    Examples
    --------
    >>> tri = np.array([0., 0, 0, 1, 0, 0, 0, 1, 0, 0.1])
    >>> [round(float(triangle_sdf(tri, x, y, z)), 6) for x, y, z in ((0.2, 0.2, 0.5), (2, 0, 0), (0.2, 0.2, 0))]
    [0.4, 0.9, -0.1]
    """
    a, b, c, r = triangle[0:3], triangle[3:6], triangle[6:9], float(triangle[9])
    d = [px - a[0], py - a[1], pz - a[2]]
    ba, cb, ac = b - a, c - b, a - c
    nor = np.cross(ba, ac)
    pa, pb, pc = d, [d[i] - ba[i] for i in range(3)], [d[i] + ac[i] for i in range(3)]

    def dot(v, w):
        return v[0] * w[0] + v[1] * w[1] + v[2] * w[2]

    def edge(e, q):
        t = np.clip(dot(e, q) / max(float(e @ e), _TINY), 0.0, 1.0)
        return sum((e[i] * t - q[i]) ** 2 for i in range(3))

    outside = (np.sign(dot(np.cross(ba, nor), pa)) + np.sign(dot(np.cross(cb, nor), pb))
               + np.sign(dot(np.cross(ac, nor), pc))) < 2.0
    to_edges = np.minimum(np.minimum(edge(ba, pa), edge(cb, pb)), edge(ac, pc))
    to_plane = dot(nor, pa) ** 2 / max(float(nor @ nor), _TINY)
    return np.sqrt(np.where(outside, to_edges, to_plane)) - r
