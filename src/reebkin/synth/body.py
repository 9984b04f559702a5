"""The CG body of the synthetic experiment: a closed human surface posed per frame.

The paper's CG data (Sec 3.2) is "a motion capture data applied to a CG
model". Here the model is a signed distance field: the smooth union of
tapered capsules (limbs, neck, shoulders, feet, hands) and ellipsoids
(pelvis, abdomen, chest, head) placed on the joint positions of each frame.
Radii are fixed once from the rest-pose bone lengths, so the body keeps its
proportions through the motion. The field is sampled on a regular grid and
turned into a triangle mesh by marching cubes; the result is one closed,
watertight surface per frame.
"""

import dataclasses
import logging

import numpy as np

__all__ = ["BodyModel", "BodySurface", "BODY_PARTS", "BODY_ROLES", "HEAD_HALF_HEIGHT", "body_surface",
           "mesh_edges_closed", "stick_figure"]

log = logging.getLogger(__name__)

#: Skeleton roles the body needs, as given by ``reebkin.mocap.groundtruth.body_parts``.
BODY_ROLES = ("pelvis", "chest", "neck", "head_top",
              "l_shoulder", "l_elbow", "l_wrist", "l_hand_end", "l_hip", "l_knee", "l_ankle", "l_toe",
              "r_shoulder", "r_elbow", "r_wrist", "r_hand_end", "r_hip", "r_knee", "r_ankle", "r_toe")

#: Body part of each surface vertex (index into this tuple), for per-part colours.
BODY_PARTS = ("head", "neck", "chest", "abdomen", "pelvis", "upper_arm", "forearm", "hand",
              "thigh", "shank", "foot", "hair", "skirt")

# Proportions of the CG body, as fractions of rest bone lengths. They give an
# adult silhouette for both the DeepMimic humanoid and CMU skeletons.
_THIGH_TOP, _KNEE = 0.18, 0.12           # x thigh length
_ANKLE = 0.08                            # x shank length
_ARM_TOP, _ELBOW = 0.16, 0.12            # x upper-arm length
_WRIST = 0.11                            # x forearm length
_HAND_LENGTH = 0.55                      # x forearm length, when the skeleton has no hand bone
_NECK = 0.15                             # x shoulder width
#: Half height of the head ellipsoid over the neck-to-head-top distance.
HEAD_HALF_HEIGHT = 0.42
_HEAD_WIDTH, _HEAD_DEPTH = 0.66, 0.82    # x head half height
_CHEST_ARM_GAP = 1.4                     # chest half width = half shoulder width - this x arm radius
_CHEST_DEPTH, _ABDOMEN_WIDTH, _ABDOMEN_DEPTH = 0.8, 0.95, 0.78
_PELVIS_DEPTH = 0.68
_ANKLE_HEIGHT, _FOOT_LENGTH = 0.065, 0.2  # x leg length (minimum when the toe joint says less)
_HEEL_BACK = 0.3                          # x foot length behind the ankle

_FAR = 1.0          # field value where no primitive reaches (metres; any positive value works)
_PAD_VOXELS = 3     # empty voxels around the body so the surface never touches the grid border
_TINY = 1e-12


@dataclasses.dataclass(frozen=True, eq=False)
class BodySurface:
    """One posed body surface.

    Attributes
    ----------
    vertices : (n, 3) float64
        World metres, Y up.
    faces : (m, 3) int64
        Counter-clockwise seen from outside (outward normals).
    normals : (n, 3) float64
        Unit outward vertex normals (field gradient).
    part : (n,) int64
        Index into :data:`BODY_PARTS` of the primitive nearest to each vertex.
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    part: np.ndarray


class BodyModel:
    """A CG human built once from the rest pose and posed per frame.

    Parameters
    ----------
    rest_positions : (J, 3) float64
        Joint positions of the rest pose, metres, Y up.
    roles : dict of str to int
        Joint index of every role in :data:`BODY_ROLES` (extra roles ignored).
    voxel_size : float
        Grid step of the distance field, metres.
    blend : float
        Smooth-union radius ``k`` of the polynomial smooth minimum, metres.
    girth : float
        Scale of all radii (1 = default proportions).
    build : str
        Body variant, one of :data:`reebkin.synth.builds.BODIES`: ``"heavy"``
        thickens the body, ``"dress"``, ``"loose_top"`` and ``"long_hair"`` add
        clothes or hair; ``"adult"`` and ``"child"`` are the plain body (a
        child differs by its skeleton, see
        :func:`reebkin.synth.builds.body_motion`).

    Notes
    -----
    This is the CG model of Sec 3.2; the surface it produces plays the role
    of the subject filmed by the virtual cameras, whose visual hull feeds
    steps (1)-(2) of Sec 2.1.

    References
    ----------
    .. [1] I. Quilez, "distance functions" (round cone, ellipsoid bound,
       polynomial smooth minimum), https://iquilezles.org/articles/distfunctions/
    .. [2] T. Lewiner et al., "Efficient implementation of marching cubes'
       cases with topological guarantees", J. Graphics Tools 8(2), 2003.

    Examples
    --------
    >>> rest, roles = stick_figure()
    >>> model = BodyModel(rest, roles, voxel_size=0.02, blend=0.015, girth=1.0)
    >>> surf = model.pose(rest)
    >>> bool(mesh_edges_closed(surf.faces)), surf.vertices.shape[1]
    (True, 3)
    """

    def __init__(self, rest_positions, roles, *, voxel_size, blend, girth, build="adult"):
        from .builds import BODIES

        rest = np.asarray(rest_positions, dtype=np.float64)
        missing = [r for r in BODY_ROLES if r not in roles]
        if missing:
            raise ValueError(f"BodyModel needs skeleton roles {missing}")
        if rest.ndim != 2 or rest.shape[1] != 3:
            raise ValueError(f"rest_positions must be (J, 3), got {rest.shape}")
        if voxel_size <= 0 or blend < 0 or girth <= 0:
            raise ValueError("voxel_size and girth must be positive, blend non-negative")
        if build not in BODIES:
            raise ValueError(f"build {build!r}: choose one of {', '.join(BODIES)}")
        self.build = build
        self.roles = {r: int(roles[r]) for r in BODY_ROLES}
        self.voxel_size = float(voxel_size)
        self.blend = float(blend)
        self.girth = float(girth)
        self.rest_positions = rest.copy()
        self._radii, self._foot = self._rest_geometry(rest)

    # -- rest geometry ---------------------------------------------------------------------

    def _rest_geometry(self, rest):
        p = {r: rest[i] for r, i in self.roles.items()}
        g = self.girth
        length = lambda a, b: float(np.linalg.norm(p[a] - p[b]))  # noqa: E731
        radii = {}
        shoulder_width = length("l_shoulder", "r_shoulder")
        for side in "lr":
            thigh = length(f"{side}_hip", f"{side}_knee")
            shank = length(f"{side}_knee", f"{side}_ankle")
            upper = length(f"{side}_shoulder", f"{side}_elbow")
            fore = length(f"{side}_elbow", f"{side}_wrist")
            radii[side] = {"hip": g * _THIGH_TOP * thigh, "knee": g * _KNEE * thigh,
                           "ankle": g * _ANKLE * shank, "shoulder": g * _ARM_TOP * upper,
                           "elbow": g * _ELBOW * upper, "wrist": g * _WRIST * fore,
                           "hand_length": _HAND_LENGTH * fore}
        arm = 0.5 * (radii["l"]["shoulder"] + radii["r"]["shoulder"])
        thigh_r = 0.5 * (radii["l"]["hip"] + radii["r"]["hip"])
        chest_w = max(0.5 * shoulder_width - _CHEST_ARM_GAP * arm, 0.25 * shoulder_width)
        spine = length("chest", "pelvis")
        upper_spine = float(np.linalg.norm(0.5 * (p["l_shoulder"] + p["r_shoulder"]) - p["chest"]))
        head = HEAD_HALF_HEIGHT * length("head_top", "neck")
        hip_half = 0.5 * length("l_hip", "r_hip")
        radii["torso"] = {
            "chest": (chest_w, 0.7 * upper_spine, _CHEST_DEPTH * chest_w),
            "abdomen": (_ABDOMEN_WIDTH * chest_w, 0.65 * spine, _ABDOMEN_DEPTH * _ABDOMEN_WIDTH * chest_w),
            "pelvis": (hip_half + 0.75 * thigh_r, 0.55 * spine, _PELVIS_DEPTH * (hip_half + 0.75 * thigh_r)),
            "neck": g * _NECK * shoulder_width,
            "yoke": (1.25 * g * _NECK * shoulder_width, 0.95 * arm),
            "head": (_HEAD_WIDTH * head, head, _HEAD_DEPTH * head),
        }
        if self.build == "heavy":
            from .builds import thicken_radii

            thicken_radii(radii)
        # Feet: heel and toe points in a frame that follows the shank and the toe joint.
        foot = {}
        for side in "lr":
            leg = length(f"{side}_hip", f"{side}_knee") + length(f"{side}_knee", f"{side}_ankle")
            u, f, s = _foot_frame(p[f"{side}_knee"], p[f"{side}_ankle"], p[f"{side}_toe"], _rest_forward(p))
            d = p[f"{side}_toe"] - p[f"{side}_ankle"]
            drop = max(float(d @ u), _ANKLE_HEIGHT * leg)
            reach = max(float(d @ f), _FOOT_LENGTH * leg)
            r_heel, r_toe = 0.55 * drop * g, 0.42 * drop * g
            heel = np.array([drop - r_heel, -(_HEEL_BACK * reach - r_heel), 0.0])
            toe = np.array([drop - r_toe, reach - r_toe, 0.0])
            # Shaped in the shank's frame, carried by the foot's own bones: the
            # ankle flexes, and a foot that kept the shank's frame would leave
            # the toe joint outside the body (by up to 5 cm on the CMU walk).
            bone = np.stack(_foot_bone_frame(p[f"{side}_knee"], p[f"{side}_ankle"], p[f"{side}_toe"],
                                             _rest_forward(p)))
            shank = np.stack((u, f, s))
            heel, toe = heel @ shank @ bone.T, toe @ shank @ bone.T
            foot[side] = {"heel": heel, "toe": toe, "r_heel": r_heel, "r_toe": r_toe}
        return radii, foot

    # -- posing ----------------------------------------------------------------------------

    def primitives(self, positions):
        """Primitives of the body posed at `positions`.

        Parameters
        ----------
        positions : (J, 3) float64

        Returns
        -------
        cones : (c, 8) float64
            Tapered capsules ``a (3), b (3), r_a, r_b``.
        cone_part : (c,) int64
        ellipsoids : (e, 15) float64
            ``centre (3), axes (3x3 rows, unit), semi-axes (3)``.
        ellipsoid_part : (e,) int64
        """
        x = np.asarray(positions, dtype=np.float64)
        p = {r: x[i] for r, i in self.roles.items()}
        part = BODY_PARTS.index
        cones, cone_part, ells, ell_part = [], [], [], []

        def cone(a, b, ra, rb, name):
            cones.append(np.concatenate([a, b, [ra, rb]]))
            cone_part.append(part(name))

        def ellipsoid(c, axes, semi, name):
            ells.append(np.concatenate([c, axes.ravel(), semi]))
            ell_part.append(part(name))

        shoulders = 0.5 * (p["l_shoulder"] + p["r_shoulder"])
        hips = 0.5 * (p["l_hip"] + p["r_hip"])
        t = self._radii["torso"]
        chest_axes = _frame(p["l_shoulder"] - p["r_shoulder"], shoulders - p["chest"])
        ellipsoid(p["chest"] + 0.4 * (shoulders - p["chest"]), chest_axes, t["chest"], "chest")
        belly_axes = _frame(p["l_shoulder"] - p["r_shoulder"], p["chest"] - p["pelvis"])
        belly = p["pelvis"] + 0.6 * (p["chest"] - p["pelvis"])
        if "belly_forward" in t:
            belly = belly + t["belly_forward"] * belly_axes[2]
        ellipsoid(belly, belly_axes, t["abdomen"], "abdomen")
        pelvis_axes = _frame(p["l_hip"] - p["r_hip"], p["chest"] - p["pelvis"])
        ellipsoid(hips + 0.15 * t["pelvis"][1] * pelvis_axes[1], pelvis_axes, t["pelvis"], "pelvis")
        head_axes = _frame(p["l_shoulder"] - p["r_shoulder"], p["head_top"] - p["neck"])
        head_centre = p["head_top"] - t["head"][1] * head_axes[1]
        ellipsoid(head_centre, head_axes, t["head"], "head")
        neck_base = shoulders - 0.3 * t["neck"] * chest_axes[1]
        cone(neck_base, head_centre, t["neck"], t["neck"], "neck")
        for side in "lr":  # trapezius and deltoid: the slope from the neck to each shoulder
            cone(neck_base, p[f"{side}_shoulder"], t["yoke"][0], t["yoke"][1], "chest")
        if self.build == "long_hair":
            from .builds import hair_cone

            hair = hair_cone(p, head_axes, chest_axes, self._radii)
            cone(hair[:3], hair[3:6], hair[6], hair[7], "hair")
        forward = np.cross(pelvis_axes[0], pelvis_axes[1])
        for side in "lr":
            r = self._radii[side]
            s = lambda name: p[f"{side}_{name}"]  # noqa: E731
            cone(s("hip"), s("knee"), r["hip"], r["knee"], "thigh")
            cone(s("knee"), s("ankle"), r["knee"], r["ankle"], "shank")
            cone(s("shoulder"), s("elbow"), r["shoulder"], r["elbow"], "upper_arm")
            cone(s("elbow"), s("wrist"), r["elbow"], r["wrist"], "forearm")
            hand = s("hand_end") - s("wrist")
            hand_len = float(np.linalg.norm(hand))
            if hand_len < 2 * r["wrist"]:
                hand = s("wrist") - s("elbow")
                hand_len = r["hand_length"]
            hand_dir = hand / max(float(np.linalg.norm(hand)), _TINY)
            tip_r = 0.6 * r["wrist"]
            cone(s("wrist"), s("wrist") + hand_dir * max(hand_len - tip_r, tip_r), 0.9 * r["wrist"], tip_r, "hand")
            f = self._foot[side]
            frame = np.stack(_foot_bone_frame(s("knee"), s("ankle"), s("toe"), forward))
            heel, toe = f["heel"] @ frame + s("ankle"), f["toe"] @ frame + s("ankle")
            cone(heel, toe, f["r_heel"], f["r_toe"], "foot")
            cone(s("ankle"), 0.5 * (heel + toe), r["ankle"], f["r_heel"], "foot")
        return (np.array(cones), np.array(cone_part, dtype=np.int64),
                np.array(ells), np.array(ell_part, dtype=np.int64))

    def triangles(self, positions):
        """Rounded triangles (clothes) of the body posed at `positions`.

        Parameters
        ----------
        positions : (J, 3) float64

        Returns
        -------
        triangles : (t, 10) float64
            ``a (3), b (3), c (3), r``; none (t = 0) but for the dress and
            the loose top.
        triangle_part : (t,) int64
        """
        from .builds import garment_triangles

        x = np.asarray(positions, dtype=np.float64)
        tris, names = garment_triangles(self.build, {r: x[i] for r, i in self.roles.items()}, self._radii)
        return tris, np.array([BODY_PARTS.index(n) for n in names], dtype=np.int64)

    def distance(self, positions, points):
        """Signed distance field of the posed body at arbitrary points.

        Parameters
        ----------
        positions : (J, 3) float64
        points : (n, 3) float64
            World metres.

        Returns
        -------
        (n,) float64
            Negative inside. The smooth union of every primitive, as
            :meth:`field` samples it on its grid.

        Examples
        --------
        >>> rest, roles = stick_figure()
        >>> model = BodyModel(rest, roles, voxel_size=0.02, blend=0.015, girth=1.0)
        >>> [bool(d < 0) for d in model.distance(rest, [[0, 1.1, 0], [0.5, 1.1, 0]])]
        [True, False]
        """
        from .builds import triangle_sdf

        q = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        cones, _, ells, _ = self.primitives(positions)
        tris, _ = self.triangles(positions)
        px, py, pz = (q[:, i].astype(np.float32) for i in range(3))
        d = np.full(len(q), _FAR, dtype=np.float32)
        for sdf, prims in ((_cone_sdf, cones), (_ellipsoid_sdf, ells), (triangle_sdf, tris)):
            for prim in prims:
                d = _smooth_min(d, sdf(prim, px, py, pz), self.blend)
        return d.astype(np.float64)

    def bounds(self, positions):
        """Box around every primitive of the body posed at `positions`.

        Parameters
        ----------
        positions : (J, 3) float64

        Returns
        -------
        box : (2, 3) float64
            Lowest and highest corner, metres. The surface lies inside it but
            for the smooth union's bulge (at most ``blend / 4``).

        Examples
        --------
        >>> rest, roles = stick_figure()
        >>> box = BodyModel(rest, roles, voxel_size=0.02, blend=0.0, girth=1.0).bounds(rest)
        >>> bool(box[0, 1] >= 0.0 and box[1, 1] == 1.7)
        True
        """
        from .builds import triangle_boxes

        cones, _, ells, _ = self.primitives(positions)
        boxes = np.concatenate([_cone_boxes(cones), _ellipsoid_boxes(ells),
                                triangle_boxes(self.triangles(positions)[0])])
        return np.stack([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])

    def field(self, positions):
        """Signed distance field of the posed body on its own grid.

        Parameters
        ----------
        positions : (J, 3) float64

        Returns
        -------
        sdf : (nx, ny, nz) float32
            Negative inside, metres; indexed ``[x, y, z]``.
        origin : (3,) float64
            World position of voxel ``[0, 0, 0]``.
        """
        from .builds import triangle_boxes, triangle_sdf

        cones, _, ells, _ = self.primitives(positions)
        tris, _ = self.triangles(positions)
        h = self.voxel_size
        cone_boxes, ell_boxes, tri_boxes = _cone_boxes(cones), _ellipsoid_boxes(ells), triangle_boxes(tris)
        boxes = np.concatenate([cone_boxes, ell_boxes, tri_boxes])
        lo = np.floor(boxes[:, 0].min(axis=0) / h) - _PAD_VOXELS
        hi = np.ceil(boxes[:, 1].max(axis=0) / h) + _PAD_VOXELS
        origin = lo * h
        shape = (hi - lo + 1).astype(np.int64)
        axes = [(origin[i] + h * np.arange(shape[i])).astype(np.float32) for i in range(3)]
        sdf = np.full(tuple(shape), _FAR, dtype=np.float32)
        # A primitive changes the smooth union only where it is closer than `blend`
        # to the running minimum, so it is evaluated in its own box grown by that much.
        grow = self.blend + 2 * h
        for sdf_of, prims, prim_boxes in ((_cone_sdf, cones, cone_boxes), (_ellipsoid_sdf, ells, ell_boxes),
                                          (triangle_sdf, tris, tri_boxes)):
            for prim, box in zip(prims, prim_boxes):
                i0 = np.clip(np.floor((box[0] - grow - origin) / h).astype(np.int64), 0, shape - 1)
                i1 = np.clip(np.ceil((box[1] + grow - origin) / h).astype(np.int64) + 1, 1, shape)
                sl = tuple(slice(a, b) for a, b in zip(i0, i1))
                px = axes[0][sl[0], None, None]
                py = axes[1][None, sl[1], None]
                pz = axes[2][None, None, sl[2]]
                sdf[sl] = _smooth_min(sdf[sl], sdf_of(prim, px, py, pz), self.blend)
        return sdf, origin

    def pose(self, positions):
        """The closed body surface at one frame.

        Parameters
        ----------
        positions : (J, 3) float64
            World joint positions of the frame, metres.

        Returns
        -------
        BodySurface

        Raises
        ------
        RuntimeError
            If the surface is not one closed component (a bug of the model).
        """
        from skimage.measure import marching_cubes

        sdf, origin = self.field(positions)
        # A sample exactly on the level would create coincident vertices.
        sdf[np.abs(sdf) < 1e-7] = 1e-7
        verts, faces, normals, _ = marching_cubes(sdf, 0.0, spacing=(self.voxel_size,) * 3)
        verts = verts.astype(np.float64) + origin
        faces = faces.astype(np.int64)
        normals = -normals.astype(np.float64)  # skimage's normals point down the gradient
        n_comp = _n_components(len(verts), faces)
        if n_comp != 1:
            raise RuntimeError(f"CG body surface has {n_comp} components; check the body proportions")
        if not mesh_edges_closed(faces):
            raise RuntimeError("CG body surface is not closed; make the voxel size smaller")
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), _TINY)
        return BodySurface(verts, faces, normals, self._vertex_part(positions, verts))

    def _vertex_part(self, positions, vertices):
        from .builds import triangle_sdf

        cones, cone_part, ells, ell_part = self.primitives(positions)
        tris, tri_part = self.triangles(positions)
        px, py, pz = (vertices[:, i].astype(np.float32) for i in range(3))
        d = ([_cone_sdf(c, px, py, pz) for c in cones] + [_ellipsoid_sdf(e, px, py, pz) for e in ells]
             + [triangle_sdf(t, px, py, pz) for t in tris])
        return np.concatenate([cone_part, ell_part, tri_part])[np.argmin(np.stack(d), axis=0)]

    def rest_height(self):
        """Standing height of the body in the rest pose, head top to sole, metres.

        Measured on the rest-pose surface, not the skeleton.
        """
        v = self.pose(self.rest_positions).vertices
        return float(v[:, 1].max() - v[:, 1].min())


def body_surface(rest_positions, roles, positions, *, voxel_size, blend, girth, build="adult"):
    """One-shot :meth:`BodyModel.pose`: the body surface at `positions`.

    Examples
    --------
    >>> rest, roles = stick_figure()
    >>> s = body_surface(rest, roles, rest, voxel_size=0.025, blend=0.015, girth=1.0)
    >>> bool(s.vertices[:, 1].max() > 1.5)
    True
    """
    return BodyModel(rest_positions, roles, voxel_size=voxel_size, blend=blend, girth=girth,
                     build=build).pose(positions)


def mesh_edges_closed(faces):
    """Whether every edge of a triangle mesh belongs to exactly two faces.

    Parameters
    ----------
    faces : (m, 3) int64

    Returns
    -------
    bool

    Examples
    --------
    >>> tet = np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]])
    >>> bool(mesh_edges_closed(tet)), bool(mesh_edges_closed(tet[:3]))
    (True, False)
    """
    faces = np.asarray(faces, dtype=np.int64)
    if len(faces) == 0:
        return False
    e = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    key = e[:, 0] * (int(faces.max()) + 1) + e[:, 1]  # one int per edge: 1-D unique is fast
    _, counts = np.unique(key, return_counts=True)
    return bool(np.all(counts == 2))


def stick_figure(*, height=1.7, stride=0.0, arm_swing=0.0):
    """Joint positions of a simple standing or walking human, for tests and examples.

    Parameters
    ----------
    height : float
        Approximate standing height, metres.
    stride : float
        Forward (+x) offset of the left foot (right foot goes back), metres.
    arm_swing : float
        Forward offset of the right hand (left hand goes back), metres.

    Returns
    -------
    positions : (20, 3) float64
        One joint per role of :data:`BODY_ROLES`, sole at y = 0, facing +x.
    roles : dict of str to int
    """
    s = height / 1.7
    j = {"pelvis": (0, 0.95, 0), "chest": (0, 1.22, 0), "neck": (0, 1.47, 0), "head_top": (0, 1.7, 0)}
    for side, z in (("l", -1), ("r", 1)):
        sw = -1 if side == "l" else 1
        j.update({f"{side}_shoulder": (0, 1.45, 0.18 * z), f"{side}_elbow": (0.02 * arm_swing * sw, 1.16, 0.2 * z),
                  f"{side}_wrist": (arm_swing * sw * 0.5, 0.9, 0.21 * z),
                  f"{side}_hand_end": (arm_swing * sw * 0.6, 0.73, 0.21 * z),
                  f"{side}_hip": (0, 0.93, 0.09 * z)})
        fx = stride * (1 if side == "l" else -1)
        knee = (0.5 * fx, 0.5, 0.1 * z)
        ankle = (fx, 0.08, 0.1 * z) if stride == 0 else (fx, 0.08 + 0.04 * abs(stride), 0.1 * z)
        j.update({f"{side}_knee": knee, f"{side}_ankle": ankle, f"{side}_toe": (ankle[0] + 0.15, 0.02, 0.1 * z)})
    roles = {r: i for i, r in enumerate(BODY_ROLES)}
    return np.array([j[r] for r in BODY_ROLES], dtype=np.float64) * s, roles


# -- primitives (vectorised over a broadcast block of grid points) ---------------------------

def _frame(lateral, up):
    """Orthonormal rows (lateral, up, depth) with `up` kept exactly."""
    u = up / max(float(np.linalg.norm(up)), _TINY)
    lat = lateral - (lateral @ u) * u
    n = float(np.linalg.norm(lat))
    lat = lat / n if n > _TINY else _any_perpendicular(u)
    return np.stack([lat, u, np.cross(lat, u)])


def _any_perpendicular(u):
    a = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 0, 1.0])
    v = np.cross(u, a)
    return v / np.linalg.norm(v)


def _rest_forward(p):
    lat = p["l_hip"] - p["r_hip"]
    return np.cross(lat, p["chest"] - p["pelvis"])


def _foot_frame(knee, ankle, toe, forward):
    """Rows (down along the shank, forward towards the toe, side)."""
    u = ankle - knee
    u = u / max(float(np.linalg.norm(u)), _TINY)
    f = toe - ankle
    f = f - (f @ u) * u
    if np.linalg.norm(f) < 1e-3:
        f = forward - (forward @ u) * u
    f = f / max(float(np.linalg.norm(f)), _TINY)
    return u, f, np.cross(u, f)


def _foot_bone_frame(knee, ankle, toe, forward):
    """Rows (across the foot towards the sole, along the foot to the toe, side).

    Rigid with the foot's bones: the second row is the ankle-to-toe line, the
    first the shank's direction made perpendicular to it.
    """
    f = toe - ankle
    if np.linalg.norm(f) < 1e-3:
        f = forward
    f = f / max(float(np.linalg.norm(f)), _TINY)
    u = ankle - knee
    u = u - (u @ f) * f
    if np.linalg.norm(u) < 1e-3:
        u = _any_perpendicular(f)
    u = u / max(float(np.linalg.norm(u)), _TINY)
    return u, f, np.cross(u, f)


def _cone_boxes(cones):
    if len(cones) == 0:
        return np.zeros((0, 2, 3))
    a, b, ra, rb = cones[:, :3], cones[:, 3:6], cones[:, 6:7], cones[:, 7:8]
    return np.stack([np.minimum(a - ra, b - rb), np.maximum(a + ra, b + rb)], axis=1)


def _ellipsoid_boxes(ells):
    if len(ells) == 0:
        return np.zeros((0, 2, 3))
    c, axes, semi = ells[:, :3], ells[:, 3:12].reshape(-1, 3, 3), ells[:, 12:15]
    half = np.einsum("nk,nkd->nd", semi, np.abs(axes))
    return np.stack([c - half, c + half], axis=1)


def _cone_sdf(cone, px, py, pz):
    """Exact distance to a round cone (capsule with two radii)."""
    a, b = cone[:3], cone[3:6]
    r1, r2 = float(cone[6]), float(cone[7])
    ba = b - a
    l2 = float(ba @ ba)
    rr = r1 - r2
    if l2 <= rr * rr + _TINY:  # one sphere contains the other
        c, r = (a, r1) if r1 >= r2 else (b, r2)
        return np.sqrt((px - c[0]) ** 2 + (py - c[1]) ** 2 + (pz - c[2]) ** 2) - r
    a2 = l2 - rr * rr
    il2 = 1.0 / l2
    ax, ay, az = (px - a[0]), (py - a[1]), (pz - a[2])
    y = ax * ba[0] + ay * ba[1] + az * ba[2]
    z = y - l2
    x2 = np.maximum(l2 * (l2 * (ax * ax + ay * ay + az * az) - y * y), 0.0)
    y2 = y * y * l2
    z2 = z * z * l2
    k = np.sign(rr) * rr * rr * x2
    d_end = np.sqrt(x2 + z2) * il2 - r2
    d_start = np.sqrt(x2 + y2) * il2 - r1
    d_side = (np.sqrt(x2 * a2 * il2) + y * rr) * il2 - r1
    return np.where(np.sign(z) * a2 * z2 > k, d_end, np.where(np.sign(y) * a2 * y2 < k, d_start, d_side))


def _ellipsoid_sdf(ell, px, py, pz):
    """Quilez's bound of the distance to an ellipsoid (exact on the surface)."""
    c, axes, semi = ell[:3], ell[3:12].reshape(3, 3), ell[12:15]
    dx, dy, dz = px - c[0], py - c[1], pz - c[2]
    q = [dx * axes[i, 0] + dy * axes[i, 1] + dz * axes[i, 2] for i in range(3)]
    k0 = np.sqrt(sum((q[i] / semi[i]) ** 2 for i in range(3)))
    k1 = np.sqrt(sum((q[i] / semi[i] ** 2) ** 2 for i in range(3)))
    return k0 * (k0 - 1.0) / np.maximum(k1, _TINY)


def _smooth_min(a, b, k):
    """Polynomial smooth minimum (Quilez); the plain minimum when ``k == 0``."""
    if k <= 0:
        return np.minimum(a, b)
    h = np.maximum(k - np.abs(a - b), 0.0) / k
    return (np.minimum(a, b) - h * h * (0.25 * k)).astype(np.float32)


def _n_components(n_vertices, faces):
    """Number of connected components of a mesh's vertex graph (isolated vertices count)."""
    import scipy.sparse
    import scipy.sparse.csgraph

    e = faces[:, [0, 1, 1, 2]].reshape(-1, 2)
    graph = scipy.sparse.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n_vertices, n_vertices))
    return scipy.sparse.csgraph.connected_components(graph, directed=False)[0]
