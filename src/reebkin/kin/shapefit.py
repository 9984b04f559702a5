"""A per-frame fit of a constant-length structure to the frame's own volume.

The chains structure (:mod:`reebkin.kin.chains`) gives the topology and the
link lengths (the paper's Steps 4-7) and per frame joints read off the
frame's Reeb graph. Where the graph loses a branch (an arm touching the
torso, legs merged by loose clothes) those joints are interpolated in time
and need not lie inside the body. Here every frame's joints are moved, in the
structure's articulated coordinates (a root translation and a rotation per
link or rigid group: lengths and the pelvis and thorax shapes exact), so that

* every bone lies inside the frame's visual hull, at least a share of its
  own thickness deep (the hull's signed distance field);
* every part of the hull is explained by some bone: a voxel farther from
  every bone than that bone's thickness pulls the nearest one towards it
  (the data-to-model term of voxel body trackers);
* the joints stay, weakly, near the chains solution, which carries the
  continuity in time (smoothed over the frames). No term ties a frame to the
  previous frame's fit: such a term made the joints lag behind fast limbs
  (walk Edist 21.4 mm without it, 27.5 mm with it). Nor is a branch's end
  joint drawn to the end node of the frame's own Reeb graph: the chains
  solution already reaches it, and such a term raised the mean Edist of the
  development datasets at every weight tried, 0.04-0.6 (0.3 -> 0 took the
  walk from 22.7 to 20.8 mm).

The fit has several minima, and where it starts decides which it reaches.
With ``starts='track'`` (:func:`fit_volumes`, the default) each frame is fitted twice,
from its own chains joints and from the previous frame's fit moved with the
chains root, and keeps the fit of the lower cost. The continuity
lies in where the fit starts, not in its cost, so a limb that moves fast is
not held back: the frame's own start wins there.

The thickness of each link is learnt from the data: the median depth of its
bone inside the hulls over the frames whose own graph shows its branch.
"""

import dataclasses
import functools
import logging

import numpy as np
from scipy.ndimage import distance_transform_edt, map_coordinates
from scipy.spatial.transform import Rotation

from .articulation import impose_lengths
from .articulation import motion as _motion, start_offsets as _start_offsets, tree as _tree
from .leastsquares import compress_residuals, soft_l1, soft_l1_jacobian
from .parallel import map_frames
from .shapeweights import FIT_STARTS, ShapeFitWeights
from .silhouettefield import SilhouetteField
from .volumefield import VolumeField
from .tracks import median_pair_distances

__all__ = ["ShapeFitWeights", "FrameShape", "VolumeField", "link_radii", "fit_frame",
           "fit_volumes"]

log = logging.getLogger(__name__)

# Below this length (m) a vector has no direction.
_TINY = 1e-9
#: Samples per bone at which the inside term is evaluated (evenly, the child joint included).
BONE_SAMPLES = 5
#: Hull voxels each frame's coverage term samples (a fixed stride over the occupied ones): at
#: 17 mm voxels every 5th to 8th voxel of CMU's, the walk's and child_rope's hulls (one sample
#: per 21-34 cm^3), every 3rd of the child body's. CMU 131_01's Edist with 400, 1500 and 4000
#: samples (coverage weight 3): 33.60, 33.10 and 32.78 mm.
COVERAGE_SAMPLES = 1500
#: Share of a link's learnt thickness its bone must lie inside the hull.
DEPTH_SHARE = 0.5
#: Distance (m, at the sample's depth) outside a camera's silhouette a bone sample may lie
#: before that camera pulls it: a quarter of the plausibility criterion's 20 mm, which the
#: masks' own noise (a pixel or two at the subject) stays within.
SILHOUETTE_MARGIN_M = 0.005
#: Fewest frames showing a branch from which its links' thickness is learnt; with fewer,
#: every frame counts.
MIN_RADIUS_FRAMES = 3
#: Soft-L1 scale (m) of the robust loss: a residual beyond a few centimetres (a ghost
#: volume of the hull, an end node on the wrong tip) weighs by its size, not its square.
LOSS_SCALE_M = 0.03
#: Function evaluations of a frame's fit from one start (each with its Jacobian); the fit
#: starts near its answer.
MAX_EVALUATIONS = 30
#: Function evaluations of each of a tracked frame's two starts (``starts='track'``); a run's
#: first frame, which has one start, gets twice as many. Mean Edist of the development
#: datasets (session 13's fit, before :func:`compress_residuals` and :data:`PARAMETER_DAMPING`): two
#: starts of 12 1.578 %, of 8 1.623, one start of 30 1.626 (of 12: 1.654); with both, two
#: starts of 12 1.575 %, and with :data:`PARAMETER_SCALE` as well 1.569 % (as shipped).
TRACK_EVALUATIONS = 12
#: Frames of a run fitted in order, each but the first also started from the previous one's
#: fit. Runs are fitted in parallel and the first frame of each has its own start only.
#: Mean Edist of the development datasets with runs of 8 frames 1.596 % (a run's first frame
#: at 12 evaluations), with runs of 20 1.578 % (as shipped).
TRACK_FRAMES = 20
#: Weight of the parameters themselves (per metre and radian): a weak pull to the start. Not
#: tuned: a turn of 1 rad costs 5e-9, against a frame's fitted cost of 5e-5 to 2e-3 on the walk.
#: Measured with it against without (one run each, the parameters then scaled by the
#: Jacobian): the development mean Edist 1.575 against 1.576 %, the walk's tracked fit 176
#: against 200 ms a frame.
PARAMETER_DAMPING = 1e-4
#: Scale of the fit's parameters (m for the root's shift, rad for the rotations): the solver's
#: trust region starts at this size. Scaled by the Jacobian's columns instead, it started at up
#: to 78 rad of a glued arm's rotations, a far first jump whose acceptance the rounding of the
#: data decided (the studio round trip's frames 1-2 picked another minimum, 325 mm at a wrist).
#: 0.05 and 0.1 tried on the development datasets (README, "Generalisation ... (session 14)");
#: 0.05 straightens a glued forearm without the coverage term too (the coverage test: 73 mm).
PARAMETER_SCALE = 0.1
#: Relative change of the cost and of the parameters at which a frame's fit stops: joints in
#: metres move by far less than a millimetre past it (walk Edist equal to 0.001 mm).
FIT_TOLERANCE = 1e-4


@dataclasses.dataclass(frozen=True, eq=False)
class FrameShape:
    """One frame's own shape data: its visual hull and the silhouettes it was carved from.

    Attributes
    ----------
    occupancy : (nx, ny, nz) bool
        Indexed [x, y, z].
    origin : (3,) float64
        Centre of voxel (0, 0, 0), metres.
    voxel_size : float
    cameras : tuple of reebkin.camera.Camera
        Empty: no silhouettes (a volumes or meshes studio).
    masks : sequence of (H, W) array or None
        One per camera (None: the camera is left out this frame, e.g. dropped
        as inconsistent by the hull stage).
    """

    occupancy: np.ndarray
    origin: np.ndarray
    voxel_size: float
    cameras: tuple = ()
    masks: tuple = ()


def _as_shape(item):
    """A :class:`FrameShape` from one itself or an (occupancy, origin, voxel_size) triple."""
    if isinstance(item, FrameShape):
        return item
    occupancy, origin, voxel_size = item
    return FrameShape(occupancy=occupancy, origin=origin, voxel_size=voxel_size)


def _bone_points(x, parents, links, t):
    """(L, S, 3) samples along each link at shares `t` from its parent."""
    a, b = x[parents[links]], x[links]
    return a[:, None] + t[None, :, None] * (b - a)[:, None]


def _bone_depths(task, f):
    """(L,) median depth of each link's bone inside frame `f`'s hull, clipped at 0."""
    positions, parents, links, volumes = task
    shape = _as_shape(volumes[f])
    voxel_size = float(shape.voxel_size)
    inside = distance_transform_edt(np.pad(np.asarray(shape.occupancy, dtype=bool), 1)) - 0.5
    t = (np.arange(BONE_SAMPLES) + 0.5) / BONE_SAMPLES
    pts = _bone_points(positions[f], parents, links, t).reshape(-1, 3)
    coords = ((pts - np.asarray(shape.origin, dtype=np.float64)) / voxel_size + 1.0).T
    d = voxel_size * map_coordinates(inside, coords, order=1, mode="constant", cval=0.0)
    return np.median(np.maximum(d.reshape(len(links), -1), 0.0), axis=1)


def link_radii(positions, parents, volumes, *, observed=None, workers=1):
    """Thickness (m) of each link: the median depth of its bone inside the hulls.

    Parameters
    ----------
    positions : (F, J, 3) float64
    parents : (J,) int64
    volumes : sequence of FrameShape or of (occupancy (nx, ny, nz) bool, origin (3,), voxel_size)
        One per frame.
    observed : (F, J) bool, optional
        Frames whose own data show each joint's branch; the depth is taken
        over those when a link has :data:`MIN_RADIUS_FRAMES` of them.
    workers : int
        Processes reading frames at once (:func:`reebkin.kin.parallel.map_frames`).

    Returns
    -------
    (J,) float64
        0 for the root.

    Notes
    -----
    The depth of a point is the distance transform of the occupancy
    (:func:`scipy.ndimage.distance_transform_edt`, less half a voxel),
    interpolated; a bone's depth is the median over its samples, clipped at 0.

    Examples
    --------
    >>> occ = np.zeros((20, 9, 9), bool); occ[2:18, 2:7, 2:7] = True
    >>> x = np.array([[[0.04, 0.04, 0.04], [0.14, 0.04, 0.04]]])
    >>> link_radii(x, np.array([-1, 0]), [(occ, np.zeros(3), 0.01)]).round(3).tolist()
    [0.0, 0.025]
    """
    positions = np.asarray(positions, dtype=np.float64)
    parents = np.asarray(parents, dtype=np.int64)
    links = np.flatnonzero(parents >= 0)
    task = (positions, parents, links, volumes)
    depth = np.array(map_frames(_bone_depths, task, range(len(positions)), workers=workers))
    depth = depth.reshape(len(positions), len(links))
    out = np.zeros(len(parents))
    for k, j in enumerate(links):
        use = np.ones(len(positions), dtype=bool)
        if observed is not None and np.count_nonzero(observed[:, j]) >= MIN_RADIUS_FRAMES:
            use = np.asarray(observed[:, j], dtype=bool)
        out[j] = float(np.median(depth[use, k]))
    return out


def _right_jacobian(w):
    """(G, 3, 3) right Jacobians of SO(3) at rotation vectors `w` (G, 3)."""
    theta = np.linalg.norm(w, axis=1)
    k = np.zeros((len(w), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    k[:, 1, 0], k[:, 2, 0], k[:, 2, 1] = w[:, 2], -w[:, 1], w[:, 0]
    small = theta < 1e-6
    th = np.where(small, 1.0, theta)
    a = np.where(small, 0.5, (1.0 - np.cos(th)) / th ** 2)
    b = np.where(small, 1.0 / 6.0, (th - np.sin(th)) / th ** 3)
    return np.eye(3) - a[:, None, None] * k + b[:, None, None] * (k @ k)


def _coverage(q, x, per_joint, parents, links, radii):
    """The nonzero coverage residuals (h,) of hull points `q` and their Jacobian (h, P)."""
    pa, pb = x[parents[links]], x[links]
    seg = pb - pa
    rel = q[:, None] - pa[None]
    s = np.clip(np.einsum("qlc,lc->ql", rel, seg)
                / np.maximum(np.sum(seg * seg, axis=1), _TINY ** 2), 0.0, 1.0)
    gap = rel - s[..., None] * seg[None]
    dist = np.linalg.norm(gap, axis=2)
    k = np.argmin(dist - radii[links][None], axis=1)
    rows = np.arange(len(q))
    rc = dist[rows, k] - radii[links][k]
    # Most voxels are explained: their residuals and rows of the Jacobian are zero.
    hit = np.flatnonzero(rc > 0.0)
    kh = k[hit]
    u = gap[hit, kh] / np.maximum(dist[hit, kh], _TINY)[:, None]
    sk = s[hit, kh]
    dq = -((1.0 - sk)[:, None, None] * per_joint[parents[links][kh]]
           + sk[:, None, None] * per_joint[links[kh]])
    return rc[hit], np.einsum("qc,qcn->qn", u, dq)


class _Articulation:
    """Joints of a tree as a function of a root shift and one rotation vector per group.

    Group g's rotation is ``G_g = G_up(g) exp([w_g])``; a joint is its parent
    plus its starting offset turned by its group's rotation.
    """

    def __init__(self, start, parents, lengths, rigid_pairs):
        self.tree, shape_pairs, _ = _tree(parents, list(rigid_pairs))
        self.offsets = _start_offsets(start, lengths, self.tree, shape_pairs)
        self.n_roots = len(self.tree.roots)
        self.n_groups = len(self.tree.pivots)
        self.size = 3 * (self.n_roots + self.n_groups)

    def joints(self, params):
        """(J, 3) joints and (G, 3, 3) group rotations at `params`."""
        tree = self.tree
        w = params[3 * self.n_roots:].reshape(-1, 3)
        local = Rotation.from_rotvec(w).as_matrix() if len(w) else np.zeros((0, 3, 3))
        glob = local.copy()
        for g, u in enumerate(tree.up):
            if u >= 0:
                glob[g] = glob[u] @ local[g]
        world = self.offsets.copy()
        links = np.flatnonzero(tree.group_of >= 0)
        world[links] = np.einsum("jab,jb->ja", glob[tree.group_of[links]], self.offsets[links])
        world[tree.roots] = self.offsets[tree.roots] + params[:3 * self.n_roots].reshape(-1, 3)
        return tree.ancestry @ world, glob

    def jacobian(self, params, x, glob):
        """(3J, P) d joints / d params at `params` (joints `x`, group rotations `glob`)."""
        motion = _motion(x, self.tree).copy()
        w = params[3 * self.n_roots:].reshape(-1, 3)
        if len(w):
            # A change dw of w_g turns g's subtree by the world rotation G_g Jr(w_g) dw.
            conv = glob @ _right_jacobian(w)
            cols = motion[:, 3 * self.n_roots:].reshape(len(x) * 3, self.n_groups, 3)
            motion[:, 3 * self.n_roots:] = np.einsum("rga,gab->rgb", cols, conv).reshape(
                len(x) * 3, -1)
        return motion


def fit_frame(joints, parents, lengths, field, radii, *, rigid_pairs=(),
              weights=None, coverage=None, silhouettes=None, init=None):
    """One frame's joints moved into its volume and silhouettes (lengths and rigid groups kept).

    Parameters
    ----------
    joints : (J, 3) float64
        Starting joints (the chains solution), metres; also the prior.
    parents : (J,) int64
        ``parents[j] < j``; -1 for the root.
    lengths : (J,) float64
        Link length to each joint's parent (the root's unused).
    field : VolumeField
        The frame's hull.
    radii : (J,) float64
        Thickness of each link (:func:`link_radii`).
    rigid_pairs : sequence of (int, int, float)
        Sibling joint pairs whose distance is kept exactly (the pelvis's and
        the thorax's shapes; see :func:`reebkin.kin.refine.refine_frame`).
    weights : ShapeFitWeights, optional
    coverage : (k, 3) float64, optional
        Hull points the bones must explain; default ``field.samples(COVERAGE_SAMPLES)``
        (used only with a coverage weight).
    silhouettes : reebkin.kin.silhouettefield.SilhouetteField, optional
        The frame's silhouettes; without, the silhouette term is left out.
    init : (J, 3) float64, optional
        Where the fit starts (e.g. the previous frame's fit); default `joints`.
        The prior stays `joints` either way.

    Returns
    -------
    (J, 3) float64
        The fitted joints; the input is not modified.

    Notes
    -----
    The unknowns are the root's translation and a rotation vector per group
    (:class:`_Articulation`): a link's length is its offset's, exact. The
    residuals are

    * inside: per bone sample ``max(sdf(p) + DEPTH_SHARE * radius, 0)``, the depth
      tapering linearly to half a voxel at an end joint (which lies just under the surface);
    * silhouettes: per bone sample and camera ``max(d_c(p) - SILHOUETTE_MARGIN_M, 0)``,
      ``d_c`` the distance from camera c's silhouette in metres at the
      sample's depth (:class:`~reebkin.kin.silhouettefield.SilhouetteField`);
    * coverage: per hull point ``max(min_j (|q - bone_j| - radius_j), 0)``;
    * prior: ``x - joints``;
    * damping: :data:`PARAMETER_DAMPING` times the parameters (a weak pull
      to the start);

    the samples of one bone weighing together as one residual of the bone.
    The data terms vanish where the data agree with the bones, so the
    anchor (prior) keeps every joint that is already consistent with
    the frame where the chains put it, and a limb outside the body moves
    the least way into it. They are minimised by
    :func:`scipy.optimize.least_squares` (trust-region reflective) with the
    analytic Jacobian, on the residuals compressed by :func:`compress_residuals`: the
    terms' nonzero rows (a few hundred of the few thousand) reduced to P+1 by a
    QR decomposition, so that the solver's SVD at each step is of a small
    matrix while its steps are those of the full problem. The data terms go
    through a soft-L1 loss of scale :data:`LOSS_SCALE_M` (a ghost of the hull
    or a mask with a hole weighs by its size, not its square;
    :func:`soft_l1`); the anchors do not, so they hold a joint however far
    the data pull it
    (the fields' gradients and the articulation's motion).

    References
    ----------
    I. Mikic, M. Trivedi, E. Hunter, P. Cosman, "Human body model acquisition
    and tracking using voxel data", IJCV 53(3), 2003. K. M. Cheung, S. Baker,
    T. Kanade, "Shape-from-silhouette of articulated objects and its use for
    human body kinematics estimation and motion capture", CVPR 2003.
    J. Gall, C. Stoll, E. de Aguiar, C. Theobalt, B. Rosenhahn, H.-P. Seidel,
    "Motion capture using joint skeleton tracking and surface estimation",
    CVPR 2009.

    Examples
    --------
    >>> occ = np.zeros((30, 10, 10), bool); occ[3:27, 3:7, 3:7] = True
    >>> field = VolumeField(occ, np.zeros(3), 0.01)
    >>> start = np.array([[0.04, 0.045, 0.045], [0.14, 0.12, 0.045]])
    >>> out = fit_frame(start, np.array([-1, 0]), np.array([0.0, 0.125]), field,
    ...                 np.array([0.0, 0.02]))
    >>> bool(np.all(field(out)[0] < 0)), round(float(np.linalg.norm(out[1] - out[0])), 6)
    (True, 0.125)
    """
    return _fit_pose(joints, parents, lengths, field, radii, rigid_pairs=rigid_pairs,
                     weights=weights, coverage=coverage, silhouettes=silhouettes, init=init,
                     evaluations=MAX_EVALUATIONS)[0]


def _fit_pose(joints, parents, lengths, field, radii, *, rigid_pairs, weights, coverage,
              silhouettes, init, evaluations):
    """:func:`fit_frame`'s joints (J, 3) and the fit's final cost (half the sum of squares)."""
    w = weights or ShapeFitWeights()
    start = np.array(joints, dtype=np.float64)
    parents = np.asarray(parents, dtype=np.int64)
    lengths = np.asarray(lengths, dtype=np.float64)
    radii = np.asarray(radii, dtype=np.float64)
    art = _Articulation(start if init is None else np.asarray(init, dtype=np.float64), parents,
                        lengths, rigid_pairs)
    links = np.flatnonzero(parents >= 0)
    # Both ends included: a root (the pelvis) is a bone end too.
    t = np.arange(BONE_SAMPLES + 1) / BONE_SAMPLES
    # An end joint (a hand's, a foot's, the head's end) lies just under the body's surface: its
    # bone's required depth tapers to half a voxel (the hull's resolution) there.
    tip = ~np.isin(links, parents)
    taper = np.where(tip[:, None], 1.0 - t[None], 1.0).ravel()
    full = DEPTH_SHARE * np.repeat(radii[links], len(t))
    floor = np.minimum(0.5 * field.voxel_size, full)
    depth = floor + (full - floor) * taper
    ta = np.tile(1.0 - t, len(links))
    sample_a = np.repeat(parents[links], len(t))
    sample_b = np.repeat(links, len(t))
    q = np.zeros((0, 3))
    if w.coverage > 0:
        q = field.samples(COVERAGE_SAMPLES) if coverage is None else np.asarray(coverage, float)
    use_sil = silhouettes is not None and len(silhouettes) > 0 and w.silhouette > 0
    n_j = len(start)
    per_sample = 1.0 / np.sqrt(len(t))
    scale = {"inside": w.inside * per_sample, "silhouette": w.silhouette * per_sample,
             "coverage": w.coverage / np.sqrt(max(len(q), 1)),
             "prior": w.prior}
    cache = {}

    def evaluate(params):
        # The solver asks for the residuals at every trial step and for the Jacobian at the
        # accepted ones; the compressed residuals need the Jacobian at each point (one cache).
        key = params.tobytes()
        if key in cache:
            return cache[key]
        x, glob = art.joints(params)
        per_joint = art.jacobian(params, x, glob).reshape(n_j, 3, -1)
        a, b = x[sample_a], x[sample_b]
        pts = ta[:, None] * a + (1.0 - ta)[:, None] * b
        res, jac = [], []

        def moved(i):
            # d sample / d params (len(i), 3, P) of the bone samples `i`.
            return (ta[i, None, None] * per_joint[sample_a[i]]
                    + (1.0 - ta[i])[:, None, None] * per_joint[sample_b[i]])

        if w.inside > 0:
            # Inside: bone samples pulled a share of their thickness into the hull.
            r = field.distance(pts) + depth
            on = np.flatnonzero(r > 0.0)
            _, grad = field(pts[on])
            res.append(scale["inside"] * r[on])
            jac.append(scale["inside"] * np.einsum("sc,scn->sn", grad, moved(on)))
        if use_sil:
            # Silhouettes: each camera pulls a bone sample outside its silhouette back in.
            r = silhouettes.distance(pts) - SILHOUETTE_MARGIN_M
            seen = np.flatnonzero(np.any(r > 0.0, axis=1))
            _, grad = silhouettes(pts[seen])
            i, c = np.nonzero(r[seen] > 0.0)
            res.append(scale["silhouette"] * r[seen[i], c])
            jac.append(scale["silhouette"] * np.einsum("sc,scn->sn", grad[i, c],
                                                       moved(seen[i])))
        if len(q):
            r, j = _coverage(q, x, per_joint, parents, links, radii)
            res.append(scale["coverage"] * r)
            jac.append(scale["coverage"] * j)
        # The robust loss is the data terms' only: the anchors below stay quadratic, so a
        # joint the data pull far still costs its full displacement.
        data = np.concatenate(res) if res else np.zeros(0)
        jac = [soft_l1_jacobian(data, np.vstack(jac) if jac else np.zeros((0, art.size)),
                                 LOSS_SCALE_M), scale["prior"] * per_joint.reshape(-1, art.size),
               PARAMETER_DAMPING * np.eye(art.size)]
        res = [soft_l1(data, LOSS_SCALE_M), scale["prior"] * (x - start).ravel(),
               PARAMETER_DAMPING * params]
        cache.clear()
        cache[key] = compress_residuals(np.concatenate(res), np.vstack(jac)) + (x,)
        return cache[key]

    from scipy.optimize import least_squares

    fit = least_squares(lambda p: evaluate(p)[0], np.zeros(art.size),
                        jac=lambda p: evaluate(p)[1],
                        method="trf", loss="linear",
                        max_nfev=evaluations, x_scale=PARAMETER_SCALE, ftol=FIT_TOLERANCE,
                        xtol=FIT_TOLERANCE)
    return evaluate(fit.x)[2].copy(), float(fit.cost)


def _fit_run(task, r):
    """Run `r`'s frames of a :func:`fit_volumes` task in order, each hull read and dropped here."""
    positions, parents, lengths, volumes, radii, pairs, weights, runs, starts = task
    out, tracked, prev = [], 0, None
    for f in runs[r]:
        # One field at a time: a clip's fields together would hold gigabytes.
        shape = _as_shape(volumes[f])
        field = VolumeField(shape.occupancy, shape.origin, shape.voxel_size)
        views = SilhouetteField(shape.cameras, shape.masks) if shape.cameras else None
        fit = functools.partial(_fit_pose, positions[f], parents, lengths, field, radii,
                                rigid_pairs=pairs, weights=weights, coverage=None,
                                silhouettes=views)
        if starts == "prior":
            out.append(fit(init=None, evaluations=MAX_EVALUATIONS)[0])
            continue
        two = prev is not None
        x, cost = fit(init=None, evaluations=TRACK_EVALUATIONS * (1 if two else 2))
        if two:
            # The previous fit moved with the root of the chains joints: a jump or a stride
            # moves the whole body between frames, the pose much less.
            x_track, cost_track = fit(init=prev + (positions[f, 0] - positions[f - 1, 0]),
                                      evaluations=TRACK_EVALUATIONS)
            if cost_track < cost:
                x, tracked = x_track, tracked + 1
        out.append(x)
        prev = x
    return np.stack(out), tracked


def fit_volumes(positions, parents, lengths, volumes, *, observed=None,
                rigid_groups=(), weights=None, radii=None, starts=FIT_STARTS[0], workers=1):
    """Every frame's joints fitted into its hull and silhouettes.

    Parameters
    ----------
    positions : (F, J, 3) float64
        Joints of each frame (the chains solution): the start and the prior.
    parents : (J,) int64
    lengths : (J,) float64
    volumes : sequence of FrameShape or of (occupancy (nx, ny, nz) bool, origin (3,), voxel_size)
        Each frame's hull, and its silhouettes when a FrameShape has cameras
        (loaded one at a time: a lazy sequence is fine).
    observed : (F, J) bool, optional
        Frames whose own data show each joint's branch (for :func:`link_radii`).
    rigid_groups : sequence of sequence of int
        Joints whose mutual distances are kept (siblings of one parent; the
        median distances over the frames are used).
    weights : ShapeFitWeights, optional
    radii : (J,) float64, optional
        Link thicknesses; default learnt with :func:`link_radii`.
    starts : {'track', 'prior'}
        'track' (the default): every frame but the first of a run of
        :data:`TRACK_FRAMES` is fitted both from its own chains joints and
        from the previous frame's fit (moved with the root of the chains
        joints) and keeps the fit of the lower cost, each start with
        :data:`TRACK_EVALUATIONS`. 'prior': each frame's fit starts from its
        own chains joints only, and the frames are independent.
    workers : int
        Processes fitting frames ('prior') or runs of frames ('track') at once
        (the runs are fixed by the clip, so the result does not depend on it).

    Returns
    -------
    fitted : (F, J, 3) float64
    radii : (J,) float64

    Examples
    --------
    >>> occ = np.zeros((30, 10, 10), bool); occ[3:27, 3:7, 3:7] = True
    >>> start = np.array([[[0.04, 0.045, 0.045], [0.14, 0.12, 0.045]]] * 2)
    >>> out, r = fit_volumes(start, np.array([-1, 0]), np.array([0.0, 0.125]),
    ...                      [(occ, np.zeros(3), 0.01)] * 2, radii=np.array([0.0, 0.02]))
    >>> out.shape, bool(np.allclose(np.linalg.norm(out[:, 1] - out[:, 0], axis=1), 0.125))
    ((2, 2, 3), True)
    """
    positions = np.asarray(positions, dtype=np.float64)
    parents = np.asarray(parents, dtype=np.int64)
    if positions.ndim != 3 or positions.shape[2] != 3 or positions.shape[1] != len(parents):
        raise ValueError(f"positions must be (F, {len(parents)}, 3), not {positions.shape}")
    if len(volumes) != len(positions):
        raise ValueError(f"{len(volumes)} volume(s) for {len(positions)} frame(s)")
    if starts not in FIT_STARTS:
        raise ValueError(f"starts must be one of {FIT_STARTS}, not {starts!r}")
    if radii is None:
        radii = link_radii(positions, parents, volumes, observed=observed, workers=workers)
    pairs = median_pair_distances(positions, rigid_groups)
    # Frames fitted on their own go to the workers one at a time, as before runs existed: a
    # clip of one run would otherwise be fitted in this process, with the job's BLAS threads,
    # whose rounding can pick another of a frame's minima.
    step = TRACK_FRAMES if starts == "track" else 1
    runs = [np.arange(a, min(a + step, len(positions))) for a in range(0, len(positions), step)]
    task = (positions, parents, lengths, volumes, radii, pairs, weights, runs, starts)
    done = map_frames(_fit_run, task, range(len(runs)), workers=workers)
    out = np.concatenate([x for x, _ in done]) if done else np.zeros((0,) + positions.shape[1:])
    if starts == "track":
        log.info("volume fit: %d of %d frames kept the start from the previous frame's fit",
                 sum(n for _, n in done), len(positions))
    return impose_lengths(out, parents, lengths), radii
