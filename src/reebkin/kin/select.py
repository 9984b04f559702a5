"""Selection of initial models and fitting intervals (paper Sec 2.3, Sec 2.1 step 5).

A Reeb graph is a good initial model when, after collapsing chains of
degree-2 nodes, it has five end-points, no loop, and either two branch points
of degrees four and three or three branch points of degree three. Among the
frames that qualify, those whose two lowest end-points (the feet of the
labelling, :func:`reebkin.kin.branchlabels.label_branches`) hang from one
branch point of their own are preferred. The fitting
intervals cover every frame, neighbouring intervals overlap, and each
interval holds its initial-model frame.
"""

import dataclasses
import logging

import numpy as np
from ..errors import ReebkinError
from ..params import param
from ..reeb.graph import collapse_chains, topology

__all__ = ["SelectParams", "Qualification", "Intervals", "qualify", "feet_apart",
           "choose_intervals", "centrality", "strict_failure", "save_intervals", "load_intervals"]

log = logging.getLogger(__name__)

#: Number of end-points of a human-like initial model, condition (i).
N_END = 5
#: Branch-point degree patterns of condition (ii), sorted descending.
BRANCH_PATTERNS = ((4, 3), (3, 3, 3))
#: The tree limit of (4, 3) when both junctions merge into one node.
STAR_PATTERN = (5,)
#: Score weight of one independent cycle (a loop is worse than a stray end-point).
LOOP_WEIGHT = 2.0
#: Score weight of each connected component beyond the first.
COMPONENT_WEIGHT = 2.0
#: Score weight of a graph whose two lowest end-points do not hang from one branch point of
#: their own (merged legs whose fifth end-point is elsewhere): as much as a stray end-point, so
#: a window takes a frame whose feet are apart when it has one.
FEET_WEIGHT = 1.0
#: Least ratio of the shorter foot branch's path length to the longer one's, from their branch
#: point: the legs are one length, bent or not (a bend moves the Reeb nodes little along a
#: limb); a hand's branch beside a merged leg column from the shoulders is about half of it.
LEG_RATIO = 0.6
#: Penalty (in units of the interval half-width) of a model frame far from its window centre.
SPREAD_WEIGHT = 0.5

# Condition names used in Qualification.reason and in the strict error.
_CONDITIONS = ("end_points", "branch_points", "loops", "components", "empty")


@dataclasses.dataclass(frozen=True)
class SelectParams:
    """Initial-model selection and fitting intervals (Sec 2.3)."""

    level: int = param(4, "Reeb graph level tested and fitted (levels[level], 2**level mu intervals); "
                          "negative counts from the finest level.")
    interval_size: int = param(24, "Nominal number of frames in one fitting interval.", minimum=2)
    overlap: int = param(4, "Frames shared by neighbouring fitting intervals.", minimum=1)
    accept_star: bool = param(True, "Also accept a single branch point of degree five (the two "
                                    "junctions of (4,3) merged at this resolution).")
    centrality_radius: int = param(2, "Frames on each side compared by SIM to rank candidate "
                                      "model frames; 0 ranks by closeness to the window centre only.",
                                   minimum=0)
    strict: bool = param(False, "Fail when no frame qualifies instead of taking the frame closest "
                                "to the conditions.")


@dataclasses.dataclass(frozen=True, eq=False)
class Qualification:
    """Whether one Reeb graph level is an acceptable initial model (Sec 2.3).

    Attributes
    ----------
    qualifies : bool
    n_end : int
    branch_degrees : tuple of int
    n_loops : int
    reason : str
        ``"ok"``, or the failed conditions joined by ``";"``, each as
        ``name:observed!=wanted`` (names: end_points, branch_points, loops,
        components, empty).
    score : float
        Distance to the conditions; when they hold, 0 with the feet apart and
        ``FEET_WEIGHT`` without.
    feet_apart : bool
        The two lowest end-points hang from one branch point that holds no
        other end-point (or from the single junction of a five-way star).
    """

    qualifies: bool
    n_end: int
    branch_degrees: tuple
    n_loops: int
    reason: str
    score: float
    feet_apart: bool = True

    @property
    def failed(self):
        """Names of the failed conditions, tuple of str."""
        if self.qualifies:
            return ()
        return tuple(part.split(":")[0] for part in self.reason.split(";"))


@dataclasses.dataclass(frozen=True, eq=False)
class Intervals:
    """Fitting intervals and their initial-model frames.

    Attributes
    ----------
    model_frame : ndarray of int64, shape (K,)
    start, stop : ndarray of int64, shape (K,)
        First and last frame of each interval, both inclusive.
    model_qualifies : ndarray of bool, shape (K,)
        False when the model is the fallback closest to the conditions.
    """

    model_frame: np.ndarray
    start: np.ndarray
    stop: np.ndarray
    model_qualifies: np.ndarray


def _branch_distance(observed, patterns):
    """Smallest summed degree difference to an allowed pattern, missing junctions as degree 2."""
    best = np.inf
    for pat in patterns:
        size = max(len(pat), len(observed))
        a = np.array(sorted(observed, reverse=True) + [2] * (size - len(observed)))
        b = np.array(list(pat) + [2] * (size - len(pat)))
        best = min(best, float(np.abs(a - b).sum()))
    return best


def _fmt(degrees):
    return "(" + ",".join(str(d) for d in degrees) + ")"


def qualify(level, *, params=None):
    """Test the initial-model conditions of Sec 2.3 on one Reeb graph level.

    Parameters
    ----------
    level : ReebLevel
    params : SelectParams, optional
        Only ``accept_star`` is used here.

    Returns
    -------
    Qualification

    Notes
    -----
    Conditions (i) five end-points and (ii) branch points (4, 3) or (3, 3, 3)
    of Sec 2.3, plus "no loop" and a single connected component. Collapsing
    chains of degree-2 nodes changes none of these counts
    (:func:`reebkin.reeb.graph.topology`), so they are read off the level
    directly. The score
    sums ``|n_end - 5|``, the smallest degree difference to an allowed branch
    pattern, ``LOOP_WEIGHT`` per loop, ``COMPONENT_WEIGHT`` per extra
    component; it ranks frames when none qualifies. A qualifying frame whose
    feet are not apart (:func:`feet_apart`) scores ``FEET_WEIGHT``, which
    ranks the qualifying frames of a window (:func:`choose_intervals`).

    Examples
    --------
    >>> from reebkin.reeb.graph import _toy_level
    >>> qualify(_toy_level(6, [[0, i] for i in range(1, 6)])).reason
    'ok'
    >>> q = qualify(_toy_level(3, [[0, 1], [1, 2]]))
    >>> q.qualifies, q.reason, q.score
    (False, 'end_points:2!=5;branch_points:()!=(4,3)|(3,3,3)|(5)', 6.0)
    """
    params = SelectParams() if params is None else params
    topo = topology(level)
    patterns = BRANCH_PATTERNS + ((STAR_PATTERN,) if params.accept_star else ())
    if topo.n_nodes == 0:
        return Qualification(False, 0, (), 0, "empty:0!=nodes", float(N_END + 3 + LOOP_WEIGHT),
                             False)
    failed = []
    if topo.n_end != N_END:
        failed.append(f"end_points:{topo.n_end}!={N_END}")
    if topo.branch_degrees not in patterns:
        wanted = "|".join(_fmt(p) for p in patterns)
        failed.append(f"branch_points:{_fmt(topo.branch_degrees)}!={wanted}")
    if topo.n_loops:
        failed.append(f"loops:{topo.n_loops}!=0")
    if topo.n_components != 1:
        failed.append(f"components:{topo.n_components}!=1")
    apart = feet_apart(level)
    score = (abs(topo.n_end - N_END) + _branch_distance(list(topo.branch_degrees), patterns)
             + LOOP_WEIGHT * topo.n_loops + COMPONENT_WEIGHT * (topo.n_components - 1)
             + (FEET_WEIGHT if not failed and not apart else 0.0))
    return Qualification(not failed, topo.n_end, topo.branch_degrees, topo.n_loops,
                         ";".join(failed) if failed else "ok", float(score), apart)


def feet_apart(level):
    """Whether the two lowest end-points hang from one branch point of their own.

    Parameters
    ----------
    level : ReebLevel

    Returns
    -------
    bool
        True when the two end-points lowest in height (Y) meet at one branch
        point, after collapsing chains of degree-2 nodes, their paths to it
        (through the node centroids) are alike in length (:data:`LEG_RATIO`),
        and no other end-point hangs from it, or it is the single junction of
        a five-way star; False otherwise, and with fewer than two end-points.

    Notes
    -----
    In both patterns of condition (ii) the legs leave the pelvis junction
    together, alone: (4, 3) holds the head and the arms at the four-way node
    and the feet at the three-way one. Loose clothes merge the legs into one
    branch; a graph that still shows five end-points then has a fifth
    elsewhere: a second tip of a hand, or a short leaf at the body's centre,
    where mu is least and its level sets start as a disc on one side of the
    body. The labelling, which names the two lowest end-points the feet,
    would call it a leg.

    Examples
    --------
    >>> from reebkin.reeb.graph import _toy_level
    >>> lv = _toy_level(8, [[0, 1], [1, 2], [1, 3], [1, 4], [4, 5], [4, 6], [6, 7]])
    >>> y = np.array([0.8, 0.6, 1.0, 0.7, 0.4, 0.0, 0.2, 0.0])
    >>> feet_apart(dataclasses.replace(lv, centroid=np.c_[np.zeros(8), y, np.zeros(8)]))
    True
    >>> y[3] = -0.1   # a hand below a foot: the lowest two meet at no pelvis of their own
    >>> feet_apart(dataclasses.replace(lv, centroid=np.c_[np.zeros(8), y, np.zeros(8)]))
    False
    """
    collapsed = collapse_chains(level)
    edges = np.asarray(collapsed.edges, dtype=np.int64).reshape(-1, 2)
    if len(edges) == 0:
        return False
    deg = np.bincount(edges.ravel(), minlength=level.n_nodes)
    ends = np.flatnonzero(deg == 1)
    if len(ends) < 2:
        return False
    centroid = np.asarray(level.centroid, dtype=np.float64)
    hub, reach = {}, {}
    for (a, b), path in zip(edges.tolist(), collapsed.paths):
        for e, other in ((a, b), (b, a)):
            if deg[e] == 1:
                hub[e] = other
                reach[e] = float(np.linalg.norm(np.diff(centroid[path], axis=0), axis=1).sum())
    low = [int(e) for e in ends[np.argsort(centroid[ends, 1], kind="stable")[:2]]]
    joint = hub[low[0]]
    if joint != hub[low[1]] or deg[joint] < 3:
        return False
    legs = sorted(reach[e] for e in low)
    if legs[0] < LEG_RATIO * legs[1]:
        return False
    return bool(deg[joint] == 5 or sum(hub[int(e)] == joint for e in ends) == 2)


def centrality(frames, candidates, sim, *, radius):
    """Mean SIM of each candidate frame's Reeb graph to its temporal neighbours.

    Parameters
    ----------
    frames : ndarray of int64, shape (F,)
        Frame ids in time order.
    candidates : ndarray of bool, shape (F,)
        Frames to rank; the others get 0.
    sim : callable
        ``sim(frame_a, frame_b) -> float`` in [0, 1], e.g. a
        :class:`reebkin.kin.simcache.SimilarityCache`.
    radius : int
        Neighbours compared on each side (0: every candidate gets 1).

    Returns
    -------
    ndarray of float64, shape (F,)

    Notes
    -----
    A model that resembles its neighbours fits them with little deformation
    (Sec 2.2: the partial Reeb graphs near the end-points are stable over
    neighbouring frames), so it is preferred.

    Examples
    --------
    >>> f = np.arange(4)
    >>> centrality(f, np.array([True, False, True, True]), lambda a, b: 1.0 / (1 + abs(a - b)), radius=1)
    array([0.5, 0. , 0.5, 0.5])
    """
    frames = np.asarray(frames, dtype=np.int64)
    candidates = np.asarray(candidates, dtype=bool)
    out = np.zeros(len(frames))
    for i in np.flatnonzero(candidates):
        if radius == 0:
            out[i] = 1.0
            continue
        nb = [j for j in range(max(0, i - radius), min(len(frames), i + radius + 1)) if j != i]
        out[i] = float(np.mean([sim(int(frames[i]), int(frames[j])) for j in nb])) if nb else 1.0
    return out


def choose_intervals(frames, qualifies, score, *, centrality=None, params=None):
    """Initial-model frames and fitting intervals covering `frames`.

    Parameters
    ----------
    frames : ndarray of int64, shape (F,)
        Frame ids in time order, F >= 1.
    qualifies : ndarray of bool, shape (F,)
    score : ndarray of float64, shape (F,)
        Distance to the conditions (:attr:`Qualification.score`).
    centrality : ndarray of float64, shape (F,), optional
        Higher is a better model (mean SIM to neighbours); zeros if omitted.
    params : SelectParams, optional

    Returns
    -------
    Intervals
        Sorted by model frame. Intervals cover every frame, neighbours share
        ``min(overlap, ...)`` frames, each holds its model frame.

    Raises
    ------
    ReebkinError
        No frame qualifies and ``params.strict``.

    Notes
    -----
    Sec 2.1 step 5: nominal windows of ``interval_size`` frames overlapping by
    ``overlap`` tile the sequence. In each window the model is the frame with
    the highest ``centrality - score - SPREAD_WEIGHT * offset`` (offset from
    the window centre in half-widths) among qualifying frames; a window
    without one gets no model of its own and its frames go to the
    neighbouring models. When no frame qualifies each window takes its frame
    closest to the conditions (lowest score). Interval bounds are midway
    between consecutive models, widened by half the overlap on each side.

    Examples
    --------
    >>> f = np.arange(10)
    >>> q = np.zeros(10, bool); q[[2, 7]] = True
    >>> iv = choose_intervals(f, q, np.where(q, 0.0, 1.0), params=SelectParams(interval_size=6, overlap=2))
    >>> iv.model_frame.tolist(), iv.start.tolist(), iv.stop.tolist()
    ([2, 7], [0, 4], [5, 9])
    """
    params = SelectParams() if params is None else params
    frames = np.asarray(frames, dtype=np.int64)
    qualifies = np.asarray(qualifies, dtype=bool)
    score = np.asarray(score, dtype=np.float64)
    n = len(frames)
    if n == 0:
        raise ReebkinError("select: no frames given; pass --frames with at least one frame")
    if qualifies.shape != (n,) or score.shape != (n,):
        raise ValueError(f"qualifies and score must have shape ({n},)")
    cent = np.zeros(n) if centrality is None else np.asarray(centrality, dtype=np.float64)
    size = min(params.interval_size, n)
    overlap = min(params.overlap, size - 1)
    step = size - overlap
    n_windows = 1 if n <= size else int(np.ceil((n - overlap) / step))
    starts = [0] if n_windows == 1 else np.round(np.linspace(0, n - size, n_windows)).astype(int)
    candidates = qualifies if qualifies.any() else np.ones(n, bool)
    if not qualifies.any():
        log.warning("no frame qualifies as initial model; each interval takes its frame closest to "
                    "the conditions (best score %g at frame %d)", score.min(), frames[np.argmin(score)])
    models = []
    for s in starts:
        idx = np.arange(s, s + size)
        idx = idx[candidates[idx]]
        if idx.size == 0:
            continue
        offset = np.abs(idx - (s + (size - 1) / 2)) / max(size / 2, 1)
        value = cent[idx] - score[idx] - SPREAD_WEIGHT * offset
        models.append(int(idx[np.argmax(value)]))
    models = np.unique(models)
    seg_start = np.r_[0, (models[:-1] + models[1:]) // 2 + 1]
    seg_stop = np.r_[seg_start[1:] - 1, n - 1]
    lo = np.maximum(seg_start - overlap // 2, 0)
    hi = np.minimum(seg_stop + (overlap - overlap // 2), n - 1)
    return Intervals(frames[models], frames[lo], frames[hi], qualifies[models].copy())


def strict_failure(frames, qualifications, *, level):
    """The one-line error raised when no frame qualifies in strict mode.

    Parameters
    ----------
    frames : sequence of int
    qualifications : sequence of Qualification
    level : int

    Returns
    -------
    ReebkinError

    Examples
    --------
    >>> q = Qualification(False, 3, (3,), 0, "end_points:3!=5;branch_points:(3)!=(4,3)", 4.0)
    >>> msg = str(strict_failure([0, 1], [q, q], level=4))
    >>> msg[:59]
    'select: none of 2 frames qualifies as initial model at leve'
    >>> "most often failed: end_points (2 frames)" in msg
    True
    """
    counts = {}
    for q in qualifications:
        for name in q.failed:
            counts[name] = counts.get(name, 0) + 1
    # Ties go to the condition listed first in _CONDITIONS (end-points are the most telling).
    worst = max(_CONDITIONS, key=lambda k: counts.get(k, 0))
    hint = {"end_points": "too few/many end-points: lower reeb pruning for missing limbs or raise it "
                          "for spurious ones, or change select.level",
            "branch_points": "wrong junctions: try another select.level or reeb resolution",
            "loops": "loops (touching limbs): raise reeb pruning or use a coarser select.level",
            "components": "several pieces: check the mesh components or reeb resolution",
            "empty": "empty graphs: check the mesh and reeb stages"}[worst]
    return ReebkinError(f"select: none of {len(frames)} frames qualifies as initial model at level "
                        f"{level}; most often failed: {worst} ({counts.get(worst, 0)} frames); {hint}; "
                        f"or set select.strict: false to take the closest frame")


_INTERVAL_COLUMNS = ("interval", "model_frame", "start", "stop", "model_qualifies", "level")


def save_intervals(path, intervals, *, level):
    """Write ``intervals.tsv``: interval, model_frame, start, stop (inclusive), model_qualifies, level.

    Parameters
    ----------
    path : str or Path
    intervals : Intervals
    level : ndarray of int64, shape (K,)
        Reeb graph level (non-negative index) each interval is fitted at.
    """
    from ..atomic import write_text

    level = np.broadcast_to(np.asarray(level, dtype=np.int64), intervals.model_frame.shape)
    lines = ["\t".join(_INTERVAL_COLUMNS)]
    for k in range(len(intervals.model_frame)):
        lines.append("\t".join([str(k), str(int(intervals.model_frame[k])), str(int(intervals.start[k])),
                                str(int(intervals.stop[k])),
                                "true" if intervals.model_qualifies[k] else "false", str(int(level[k]))]))
    write_text(path, "\n".join(lines) + "\n")


def load_intervals(path):
    """Read ``intervals.tsv`` written by :func:`save_intervals`.

    Returns
    -------
    intervals : Intervals
    level : ndarray of int64, shape (K,)

    Raises
    ------
    ReebkinError
        Missing file or columns.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "intervals.tsv"
    >>> iv = Intervals(np.array([3]), np.array([0]), np.array([9]), np.array([True]))
    >>> save_intervals(p, iv, level=[4])
    >>> back, level = load_intervals(p)
    >>> back.model_frame.tolist(), back.stop.tolist(), back.model_qualifies.tolist(), level.tolist()
    ([3], [9], [True], [4])
    """
    try:
        lines = [ln for ln in open(path).read().splitlines() if ln.strip()]
    except FileNotFoundError:
        raise ReebkinError(f"{path}: intervals table not found; run 'reebkin select' first") from None
    header = lines[0].split("\t") if lines else []
    missing = [c for c in _INTERVAL_COLUMNS[:5] if c not in header]
    if missing:
        raise ReebkinError(f"{path}: intervals table lacks column(s) {missing}; re-run 'reebkin select'")
    rows = [dict(zip(header, ln.split("\t"))) for ln in lines[1:]]
    order = np.argsort([int(r["interval"]) for r in rows], kind="stable")
    rows = [rows[i] for i in order]

    def col(name, conv):
        return np.array([conv(r[name]) for r in rows])

    iv = Intervals(col("model_frame", int).astype(np.int64), col("start", int).astype(np.int64),
                   col("stop", int).astype(np.int64),
                   col("model_qualifies", lambda s: s.strip().lower() == "true").astype(bool))
    level = (col("level", int) if "level" in header
             else np.full(len(rows), SelectParams().level)).astype(np.int64)
    return iv, level
