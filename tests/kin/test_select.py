"""Tests of reebkin.kin.select: Sec 2.3 conditions, fitting intervals, intervals.tsv."""

import dataclasses

import numpy as np
import pytest

from reebkin.errors import ReebkinError
from reebkin.kin.select import (FEET_WEIGHT, Intervals, SelectParams, centrality,
                                choose_intervals, feet_apart, load_intervals, qualify,
                                save_intervals, strict_failure)
from reebkin.reeb.graph import ReebLevel


def level(n, edges, height=None):
    """A level with `n` nodes on a line and the given edges; by default each node lower than the last."""
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    y = -np.arange(n, dtype=float) if height is None else np.asarray(height, dtype=float)
    return ReebLevel(interval=np.arange(n, dtype=np.int64), mu_range=np.zeros((n, 2)),
                     centroid=np.c_[np.arange(n), y, np.zeros(n)].astype(float),
                     area=np.full(n, 1.0 / max(n, 1)), mu_length=np.full(n, 1.0 / max(n, 1)),
                     parent=np.full(n, -1, np.int64), edges=e, attributes={})


def chains(hub_edges, n_hub, arms, length=3):
    """Hub graph plus chains of `length` degree-2 nodes ending at end-points, hooked to hub nodes.

    The chains' nodes are numbered in the order of `arms`, so the last chains end lowest.
    """
    edges = [tuple(e) for e in hub_edges]
    n = n_hub
    for hub in arms:
        prev = hub
        for _ in range(length):
            edges.append((prev, n))
            prev = n
            n += 1
    return level(n, sorted(tuple(sorted(e)) for e in edges))


# Five chains from one centre (a star), from (4,3) and (3,3,3) junction pairs, and failures.
STAR = chains([], 1, [0, 0, 0, 0, 0])
FOUR_THREE = chains([(0, 1), (1, 2), (2, 3)], 4, [0, 0, 0, 3, 3])     # hub chain 0-1-2-3
THREE_3 = chains([(0, 1), (1, 2)], 3, [0, 0, 1, 2, 2])
PATH = chains([], 1, [0])
LOOP = level(STAR.n_nodes, np.r_[STAR.edges, [[3, 6]]])               # two arms' tips touching
TWO_PIECES = level(STAR.n_nodes + 2, np.r_[STAR.edges, [[16, 17]]])


@pytest.mark.parametrize("lv, degrees", [(STAR, (5,)), (FOUR_THREE, (4, 3)), (THREE_3, (3, 3, 3))])
def test_human_like_graphs_qualify(lv, degrees):
    q = qualify(lv)
    assert q.qualifies and q.reason == "ok" and q.score == 0.0
    assert q.n_end == 5 and q.branch_degrees == degrees and q.n_loops == 0


@pytest.mark.parametrize("lv", [FOUR_THREE, THREE_3])
def test_feet_joined_with_another_end_point_score_but_qualify(lv):
    # The lowest two end-points made the second and third chains' (on the head's and arms'
    # hubs): a hand below a foot, or merged legs whose fifth end is a second tip of a hand.
    ends = np.flatnonzero(np.bincount(lv.edges.ravel(), minlength=lv.n_nodes) == 1)
    y = np.zeros(lv.n_nodes)
    y[ends[1:3]] = -1.0
    q = qualify(level(lv.n_nodes, lv.edges, height=y))
    assert q.qualifies and q.reason == "ok" and not q.feet_apart and q.score == FEET_WEIGHT
    assert feet_apart(lv) and qualify(lv).feet_apart


def test_feet_of_unlike_lengths_are_not_apart():
    # A three-way junction holding two end-points alone (the head and an arm hang from the one
    # above it), one end twice as far along its branch as the other: a merged leg column and
    # a hand hanging from the shoulders, not two legs.
    x = np.array([0.0, 0.0, 0.0, 0.4, 0.2, 0.2, 0.0])
    y = np.array([0.6, 1.0, 1.4, 0.9, 0.5, 0.3, -0.3])
    edges = [[0, 1], [1, 2], [1, 3], [0, 4], [4, 5], [0, 6]]
    lv = level(7, edges, height=y)
    assert not feet_apart(dataclasses.replace(lv, centroid=np.c_[x, y, np.zeros(7)]))
    y[4:6] = [0.3, -0.1]      # the second branch as long as the first: two legs
    assert feet_apart(dataclasses.replace(lv, centroid=np.c_[x, y, np.zeros(7)]))


@pytest.mark.parametrize("lv, apart", [(STAR, True), (PATH, False), (level(0, []), False),
                                       (level(1, []), False)])
def test_feet_apart_edge_cases(lv, apart):
    assert feet_apart(lv) is apart


def test_feet_weight_picks_the_frame_whose_feet_are_apart():
    joined = qualify(level(FOUR_THREE.n_nodes, FOUR_THREE.edges, height=np.zeros(FOUR_THREE.n_nodes)))
    quals = [joined, qualify(FOUR_THREE), joined]
    iv = choose_intervals(np.arange(3), [q.qualifies for q in quals], [q.score for q in quals],
                          params=SelectParams(interval_size=3, overlap=1))
    assert iv.model_frame.tolist() == [1]


def test_star_needs_accept_star():
    q = qualify(STAR, params=SelectParams(accept_star=False))
    assert not q.qualifies and q.failed == ("branch_points",)
    assert qualify(FOUR_THREE, params=SelectParams(accept_star=False)).qualifies


@pytest.mark.parametrize("lv, failed", [
    (PATH, ("end_points", "branch_points")),
    (LOOP, ("end_points", "loops")),
    (TWO_PIECES, ("end_points", "components")),
    (level(0, []), ("empty",)),
    (level(1, []), ("end_points", "branch_points")),
])
def test_non_qualifying_reasons(lv, failed):
    q = qualify(lv)
    assert not q.qualifies and q.failed == failed and q.score > 0


def test_loop_counted_and_scored():
    q = qualify(LOOP)
    assert q.n_loops == 1 and "loops:1!=0" in q.reason
    assert q.score > qualify(STAR).score


def test_score_orders_by_distance():
    six_arms = chains([], 1, [0] * 6)      # one extra limb
    assert 0 < qualify(six_arms).score < qualify(PATH).score


def check_cover(frames, iv):
    frames = np.asarray(frames)
    covered = np.zeros(len(frames), bool)
    for m, a, b in zip(iv.model_frame, iv.start, iv.stop):
        assert a <= m <= b
        covered |= (frames >= a) & (frames <= b)
    assert covered.all()
    for k in range(len(iv.start) - 1):
        assert iv.start[k + 1] <= iv.stop[k], "neighbouring intervals must overlap"
        assert iv.start[k] < iv.start[k + 1] and iv.stop[k] < iv.stop[k + 1]


@pytest.mark.parametrize("n", [1, 2, 5, 23, 24, 25, 80, 81])
def test_intervals_cover_and_overlap_all_qualify(n):
    frames = np.arange(100, 100 + n)
    iv = choose_intervals(frames, np.ones(n, bool), np.zeros(n))
    check_cover(frames, iv)
    assert iv.model_qualifies.all()
    p = SelectParams()
    if n >= 2 * p.interval_size:
        assert len(iv.model_frame) >= n // p.interval_size
        # Overlap of exactly `overlap` frames, models spread near window centres.
        assert all(iv.stop[k] - iv.start[k + 1] + 1 == p.overlap for k in range(len(iv.start) - 1))


def test_only_one_frame_qualifies():
    n = 60
    q = np.zeros(n, bool)
    q[41] = True
    iv = choose_intervals(np.arange(n), q, np.where(q, 0.0, 3.0))
    assert iv.model_frame.tolist() == [41] and iv.model_qualifies.tolist() == [True]
    assert (iv.start[0], iv.stop[0]) == (0, n - 1)


def test_windows_without_qualifying_frame_join_neighbours():
    n = 80
    q = np.zeros(n, bool)
    q[[10, 11, 70]] = True
    iv = choose_intervals(np.arange(n), q, np.where(q, 0.0, 1.0))
    check_cover(np.arange(n), iv)
    assert set(iv.model_frame.tolist()) <= {10, 11, 70} and iv.model_qualifies.all()


def test_none_qualifies_fallback_takes_closest():
    n = 50
    score = np.full(n, 5.0)
    score[[7, 30]] = 1.0
    iv = choose_intervals(np.arange(n), np.zeros(n, bool), score,
                          params=SelectParams(interval_size=20, overlap=4))
    check_cover(np.arange(n), iv)
    assert 7 in iv.model_frame and 30 in iv.model_frame
    assert not iv.model_qualifies.any()


def test_strict_error_names_the_condition_and_the_fix():
    quals = [qualify(LOOP), qualify(LOOP), qualify(PATH)]
    err = strict_failure([0, 1, 2], quals, level=4)
    assert isinstance(err, ReebkinError)
    msg = str(err)
    assert "\n" not in msg and "end_points (3 frames)" in msg and "pruning" in msg and "select.level" in msg


def test_centrality_prefers_typical_frames():
    # Frame 0 is unlike the others; frame 2 resembles both neighbours and is central.
    def sim(a, b):
        return 0.2 if 0 in (a, b) else 0.9
    frames = np.arange(4)
    c = centrality(frames, np.ones(4, bool), sim, radius=1)
    np.testing.assert_allclose(c, [0.2, 0.55, 0.9, 0.9])
    iv = choose_intervals(frames, np.ones(4, bool), np.zeros(4), centrality=c,
                          params=SelectParams(interval_size=4, overlap=1))
    assert iv.model_frame.tolist() == [2]
    # Without SIM the frame nearest the window centre wins (ties to the earlier).
    iv = choose_intervals(frames, np.ones(4, bool), np.zeros(4), params=SelectParams(interval_size=4))
    assert iv.model_frame.tolist() == [1]


def test_choose_intervals_deterministic_and_input_untouched():
    rng = np.random.default_rng(0)
    q = rng.random(70) < 0.3
    s = np.where(q, 0.0, 2.0)
    c = rng.random(70)
    q0, s0, c0 = q.copy(), s.copy(), c.copy()
    a = choose_intervals(np.arange(70), q, s, centrality=c)
    b = choose_intervals(np.arange(70), q, s, centrality=c)
    assert all(np.array_equal(getattr(a, k), getattr(b, k))
               for k in ("model_frame", "start", "stop", "model_qualifies"))
    assert np.array_equal(q, q0) and np.array_equal(s, s0) and np.array_equal(c, c0)


def test_bad_inputs():
    with pytest.raises(ReebkinError, match="no frames"):
        choose_intervals(np.zeros(0, np.int64), np.zeros(0, bool), np.zeros(0))
    with pytest.raises(ValueError, match="shape"):
        choose_intervals(np.arange(3), np.ones(2, bool), np.zeros(3))


def test_intervals_tsv_round_trip(tmp_path):
    iv = Intervals(np.array([5, 30]), np.array([0, 18]), np.array([21, 40]), np.array([True, False]))
    save_intervals(tmp_path / "intervals.tsv", iv, level=np.array([4, 4]))
    text = (tmp_path / "intervals.tsv").read_text().splitlines()
    assert text[0].split("\t")[:5] == ["interval", "model_frame", "start", "stop", "model_qualifies"]
    back, lv = load_intervals(tmp_path / "intervals.tsv")
    assert back.model_frame.tolist() == [5, 30] and back.stop.tolist() == [21, 40]
    assert back.model_qualifies.tolist() == [True, False] and lv.tolist() == [4, 4]
    with pytest.raises(ReebkinError, match="reebkin select"):
        load_intervals(tmp_path / "missing.tsv")
