"""Tests of reebkin.kin.chains: compact constant-length chains on each frame's own graph."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.errors import ReebkinError
from reebkin.kin.chains import chain_structure
from reebkin.kin.framegraph import label_ends
from reebkin.kin.integrate import KinematicStructure, fk_deviation

sys.path.insert(0, str(Path(__file__).parent))

from _limbs import FIVE, sliding_nodes, star_graph  # noqa: E402


def _walker(n_frames=15, *, hip=(0.0, 0.9, 0.1), thigh=0.42, shin=0.4, foot=0.12):
    """Per-frame Reeb-like graphs of a stick walker with swinging legs and sliding nodes."""
    rng = np.random.default_rng(2)
    graphs, targets, truth = [], [], []
    for f in range(n_frames):
        phase = 2 * np.pi * f / n_frames
        low, high = np.array([0.0, 0.8, 0.0]), np.array([0.0, 1.4, 0.0])
        ends, tgt, tr = {}, [], {}
        for b in FIVE:
            if b == "head":
                pts = np.array([[0.0, 1.5, 0], [0.0, 1.65, 0]])
            elif b.endswith("arm"):
                z = 0.2 if b == "left_arm" else -0.2
                sw = 0.3 * np.sin(phase) * (1 if b == "left_arm" else -1)
                top = np.array([0.0, 1.38, z])
                bend = top + 0.3 * np.array([np.sin(sw), -np.cos(sw), 0])
                tip = bend + 0.3 * np.array([np.sin(sw + 0.4), -np.cos(sw + 0.4), 0])
                pts = sliding_nodes(np.array([top, bend, tip]), 0.05, rng.uniform(0.05, 0.1))
            else:
                sign = 1 if b == "left_leg" else -1
                h = np.array(hip) * [1, 1, sign]
                sw = 0.45 * np.sin(phase) * sign
                knee_bend = 0.3 + 0.3 * (1 + np.cos(phase))
                knee = h + thigh * np.array([np.sin(sw), -np.cos(sw), 0])
                ankle = knee + shin * np.array([np.sin(sw - knee_bend), -np.cos(sw - knee_bend), 0])
                toe = ankle + foot * np.array([1.0, 0, 0])
                pts = sliding_nodes(np.array([h, knee, ankle, toe]), 0.05,
                                     rng.uniform(0.12, 0.17))
                tr[b] = (h, knee, ankle)
            ends[b] = list(pts)
            tgt.append(pts[-1])
        nodes, edges, _ = star_graph(low, high, ends)
        graphs.append((nodes, edges))
        targets.append(tgt)
        truth.append(tr)
    facing = np.tile([1.0, 0.0, 0.0], (n_frames, 1))
    return graphs, np.array(targets), facing, truth


def _leg_errors(cs, truth):
    """Per leg the (F,) hip and knee errors of a structure against the walker's truth."""
    out = []
    for b in ("left_leg", "right_leg"):
        side = b.split("_")[0]
        out.append(tuple(np.linalg.norm(cs.positions[:, cs.names.index(f"{side}_{j}")]
                                        - np.array([t[b][k] for t in truth]), axis=1)
                         for k, j in enumerate(("hip", "knee"))))
    return out


def test_chain_structure_recovers_hips_knees_constant_lengths():
    graphs, targets, facing, truth = _walker()
    cs = chain_structure(graphs, targets, facing)
    assert len(cs.names) <= 24 and len(set(cs.names)) == len(cs.names)
    assert np.all(cs.parents[1:] < np.arange(1, len(cs.names)))
    for hip, knee in _leg_errors(cs, truth):
        assert np.max(hip) < 0.02 and np.median(knee) < 0.03
    lengths = np.linalg.norm(cs.positions[:, 1:] - cs.positions[:, cs.parents[1:]], axis=2)
    np.testing.assert_allclose(lengths, np.broadcast_to(cs.lengths[1:], lengths.shape), atol=1e-9)
    leaves = set(range(len(cs.names))) - set(cs.parents.tolist())
    assert len(leaves) == 5


@pytest.mark.parametrize("placement,window", [("compass", 0), ("ik", 0), ("compass", 5)])
def test_chain_structure_bvh_exact_and_deterministic(placement, window):
    graphs, targets, facing, _ = _walker()
    before = [g[0].copy() for g in graphs]
    a = chain_structure(graphs, targets, facing, placement=placement, smooth_window=window)
    b = chain_structure(graphs, targets, facing, placement=placement, smooth_window=window)
    np.testing.assert_array_equal(a.positions, b.positions)
    for g, old in zip(graphs, before):
        np.testing.assert_array_equal(g[0], old)
    ks = KinematicStructure(names=a.names, parents=a.parents, branches=a.branches,
                            source=np.zeros(len(a.names), dtype=np.int64),
                            frames=np.arange(len(graphs)), positions=a.positions, chosen={})
    assert fk_deviation(ks) < 1e-6


def test_chain_structure_interpolates_bad_frames_and_rejects_all_bad():
    graphs, targets, facing, _ = _walker()
    nodes, edges = graphs[3]
    leg = np.flatnonzero(edges[:, 0] == 0)[-1]                 # pelvis to right leg's first node
    graphs[3] = (nodes, np.delete(edges, leg, axis=0))          # the leg cut off: no path to it
    cs = chain_structure(graphs, targets, facing)
    assert not cs.valid[3] and cs.valid.sum() == len(graphs) - 1
    assert np.all(np.isfinite(cs.positions))
    bad = [(n, e[:1]) for n, e in graphs]
    with pytest.raises(ReebkinError):
        chain_structure(bad, targets, facing)


def test_chain_structure_takes_missing_branch_from_model():
    """An arm touching the torso (loop, no end node) is read off the deformed model."""
    graphs, targets, facing, _ = _walker()
    ref = chain_structure(graphs, targets, facing)
    arm = ref.names.index("left_elbow")
    touched = []
    for nodes, edges in graphs:
        deg = np.bincount(edges.ravel(), minlength=len(nodes))
        ends = np.flatnonzero(deg == 1)
        hand = ends[1]                                          # left_arm's end node
        touched.append((nodes, np.vstack([edges, [[hand, 0]]])))  # hand glued to the pelvis
    with pytest.raises(ReebkinError):                          # no frame shows that arm
        chain_structure(touched, targets, facing)
    helped = chain_structure(touched, targets, facing, fallback=graphs)
    assert not np.any(helped.valid)
    np.testing.assert_allclose(helped.positions[:, arm], ref.positions[:, arm], atol=1e-9)


def test_chain_structure_facing_from_geometry_matches_given():
    graphs, targets, facing, truth = _walker()
    cs = chain_structure(graphs, targets, None)
    for b in ("left_leg", "right_leg"):
        hip = np.array([t[b][0] for t in truth])
        got = cs.positions[:, cs.names.index(f"{b.split('_')[0]}_hip")]
        # The thighs' swing tilts the spread-based facing, so the hips come out looser than
        # with the true facing (< 0.02 m above).
        assert np.max(np.linalg.norm(got - hip, axis=1)) < 0.1


def test_chain_structure_rejects_bad_options():
    graphs, targets, facing, _ = _walker(5)
    with pytest.raises(ValueError):
        chain_structure(graphs, targets, facing, placement="spline")
    with pytest.raises(ValueError):
        chain_structure(graphs, targets, facing, n_links={"left_arm": 4})
    with pytest.raises(ValueError):
        chain_structure(graphs, targets[:2], facing)


def _graph(spine, ends, areas=None):
    """A tree: a spine path (pelvis node first, neck node last), legs from its first node, the
    rest from its last; `areas` per branch (one per tip point) or None."""
    nodes, edges, area = [spine[0]], [], [1.0]
    for p in spine[1:]:
        nodes.append(p)
        edges.append((len(nodes) - 2, len(nodes) - 1))
        area.append(1.0)
    for b, tips in ends.items():
        prev = 0 if b.endswith("leg") else len(spine) - 1
        for k, p in enumerate(tips):
            nodes.append(p)
            edges.append((prev, len(nodes) - 1))
            area.append(1.0 if areas is None or b not in areas else areas[b][k])
            prev = len(nodes) - 1
    return np.array(nodes), np.array(edges, dtype=np.int64), np.array(area)


def _bender(n_frames=16, bend=1.2, *, hand=None, arms_out=False):
    """A stick body bending its thorax forward (up to `bend` rad about the chest) while its
    arms and legs swing; returns graphs, targets, facing and the true joints per frame.

    The pelvis stands still (pelvis node 0.8 m up, chest 0.3 m above, neck node 0.3 m above
    the chest along the thorax); shoulders 0.28 m up the thorax, 0.18 m to each side; hips
    0.08 m below the pelvis node, 0.1 m to each side. With `hand` (m) the arms end `hand`
    past a wrist whose level-set area is the least before the hand widens. With `arms_out` the
    arms are held out sideways (``"forward"``: forwards), within 0.15 rad of level, swinging
    about the vertical, their first node at the shoulder.
    """
    rng = np.random.default_rng(5)
    graphs, targets, truth = [], [], []
    low, mid = np.array([0.0, 0.8, 0.0]), np.array([0.0, 1.1, 0.0])
    for f in range(n_frames):
        phase = 2 * np.pi * f / n_frames
        th = bend * 0.5 * (1 - np.cos(phase))
        rot = np.array([[np.cos(th), np.sin(th), 0.0], [-np.sin(th), np.cos(th), 0.0],
                        [0.0, 0.0, 1.0]])        # thorax up (0, 1, 0) -> (sin th, cos th, 0)
        up = rot @ [0.0, 1.0, 0.0]
        high = mid + 0.3 * up
        spine = [low, 0.5 * (low + mid), mid, mid + 0.15 * up, high]
        ends, areas, tr = {}, {}, {}
        for b in FIVE:
            sign = 1.0 if b.startswith("left") else -1.0
            if b == "head":
                pts = np.array([high + 0.1 * up, high + 0.25 * up])
            elif b.endswith("arm"):
                sh = mid + rot @ [0.0, 0.28, -0.18 * sign]
                sw = 0.6 * np.sin(2 * phase + (0 if sign > 0 else 1.0))
                elbow = sh + 0.3 * (rot @ [np.sin(sw), -np.cos(sw), 0.0])
                wrist = elbow + 0.26 * (rot @ [np.sin(sw + 0.7), -np.cos(sw + 0.7), 0.0])
                offset = rng.uniform(0.05, 0.1)
                if arms_out:
                    el, az = 0.15 * np.sin(3 * phase + sign), 0.5 * np.sin(phase + sign)
                    out = [np.sin(az) * np.cos(el), np.sin(el), -sign * np.cos(az) * np.cos(el)]
                    if arms_out == "forward":
                        out = [np.cos(az) * np.cos(el), np.sin(el), -sign * np.sin(az) * np.cos(el)]
                    elbow = sh + 0.3 * (rot @ out)
                    wrist = elbow + 0.26 * (rot @ (np.array(out) + [0.3, 0.0, 0.0])) / np.linalg.norm(
                        np.array(out) + [0.3, 0.0, 0.0])
                    offset = 0.0
                pts = sliding_nodes(np.array([sh, elbow, wrist]), 0.05, offset)
                tr[b] = (sh, elbow, wrist)
                if hand is not None:
                    d = (wrist - elbow) / 0.26
                    pts = np.vstack([pts, wrist + 0.5 * hand * d, wrist + hand * d])
                    areas[b] = np.r_[np.full(len(pts) - 3, 6.0), 3.0, 5.0, 2.0]
            else:
                hip = low + [0.0, -0.08, -0.1 * sign]
                sw = 0.5 * np.sin(phase + (0 if sign > 0 else np.pi))
                knee = hip + 0.42 * np.array([np.sin(sw), -np.cos(sw), 0])
                ankle = knee + 0.4 * np.array([np.sin(sw - 0.5), -np.cos(sw - 0.5), 0])
                pts = sliding_nodes(np.array([hip, knee, ankle]), 0.05, rng.uniform(0.1, 0.15))
                tr[b] = (hip, knee, ankle)
            ends[b] = list(pts)
        graphs.append(_graph(spine, ends, areas if hand is not None else None))
        targets.append([ends[b][-1] for b in FIVE])
        truth.append(tr)
    facing = np.tile([1.0, 0.0, 0.0], (n_frames, 1))
    return graphs, np.array(targets), facing, truth


def _joint_error(cs, truth, name, b, k):
    true = np.array([t[b][k] for t in truth])
    return np.linalg.norm(cs.positions[:, cs.names.index(name)] - true, axis=1)


def test_split_trunk_recovers_shoulders_of_bending_thorax():
    graphs, targets, facing, truth = _bender()
    split = chain_structure(graphs, targets, facing, trunk="split")
    rigid = chain_structure(graphs, targets, facing, trunk="rigid")
    for side in ("left", "right"):
        b = f"{side}_arm"
        err = _joint_error(split, truth, f"{side}_shoulder", b, 0)
        assert np.max(err) < 0.02
        # One rigid frame from the pelvis to the neck cannot hold a bending thorax's shoulders.
        assert np.max(_joint_error(rigid, truth, f"{side}_shoulder", b, 0)) > 2 * np.max(err)
        assert np.max(_joint_error(split, truth, f"{side}_hip", f"{side}_leg", 0)) < 0.02
    chest = split.positions[:, split.names.index("chest")]
    np.testing.assert_allclose(chest, np.tile([0.0, 1.1, 0.0], (len(graphs), 1)), atol=1e-9)
    lengths = np.linalg.norm(split.positions[:, 1:] - split.positions[:, split.parents[1:]],
                             axis=2)
    np.testing.assert_allclose(lengths, np.broadcast_to(split.lengths[1:], lengths.shape),
                               atol=1e-9)


@pytest.mark.parametrize("wrist", ["area", "fraction"])
def test_chain_structure_hand_link(wrist):
    graphs, targets, facing, truth = _bender(bend=0.3, hand=0.08)
    before = [g[2].copy() for g in graphs]
    cs = chain_structure(graphs, targets, facing, trunk="split", wrist=wrist)
    assert all(np.array_equal(g[2], a) for g, a in zip(graphs, before))
    assert len(cs.names) == 20 and len(set(cs.names)) == 20
    for side in ("left", "right"):
        w = cs.names.index(f"{side}_wrist")
        assert cs.names[w + 1] == f"{side}_arm_end" and cs.parents[w + 1] == w
        err = _joint_error(cs, truth, f"{side}_wrist", f"{side}_arm", 2)
        if wrist == "area":
            assert cs.lengths[w + 1] == pytest.approx(0.08, abs=1e-6)
            assert np.median(err) < 0.02
        else:
            assert 0.05 < cs.lengths[w + 1] < 0.12
    lengths = np.linalg.norm(cs.positions[:, 1:] - cs.positions[:, cs.parents[1:]], axis=2)
    np.testing.assert_allclose(lengths, np.broadcast_to(cs.lengths[1:], lengths.shape),
                               atol=1e-9)


def test_chain_structure_rejects_bad_trunk_and_wrist():
    graphs, targets, facing, _ = _bender(n_frames=6)
    with pytest.raises(ValueError, match="trunk"):
        chain_structure(graphs, targets, facing, trunk="bent")
    with pytest.raises(ValueError, match="wrist"):
        chain_structure(graphs, targets, facing, wrist="palm")
    with pytest.raises(ValueError, match="areas"):
        chain_structure([g[:2] for g in graphs], targets, facing, wrist="area")
    with pytest.raises(ValueError, match="third"):
        chain_structure(graphs, targets, facing, wrist="fraction",
                        n_links={"left_arm": 3, "right_arm": 2, "left_leg": 3, "right_leg": 3})


def test_refine_carries_shoulders_with_a_bending_thorax():
    """One rigid trunk frame misplaces a bending thorax's shoulders; the articulated fit onto
    each frame's polylines recovers them and the elbows, keeping every link's length."""
    graphs, targets, facing, truth = _bender()
    rigid = chain_structure(graphs, targets, facing, trunk="rigid")
    fitted = chain_structure(graphs, targets, facing, trunk="rigid", refine=True)
    for side in ("left", "right"):
        b = f"{side}_arm"
        for name, k in (("shoulder", 0), ("elbow", 1)):
            before = np.max(_joint_error(rigid, truth, f"{side}_{name}", b, k))
            after = np.max(_joint_error(fitted, truth, f"{side}_{name}", b, k))
            assert after < 0.025 and after < 0.5 * before
    lengths = np.linalg.norm(fitted.positions[:, 1:] - fitted.positions[:, fitted.parents[1:]],
                             axis=2)
    np.testing.assert_allclose(lengths, np.broadcast_to(fitted.lengths[1:], lengths.shape),
                               atol=1e-9)
    again = chain_structure(graphs, targets, facing, trunk="rigid", refine=True)
    np.testing.assert_array_equal(again.positions, fitted.positions)
    # The frames are fitted independently: two workers give one process's answer exactly.
    forked = chain_structure(graphs, targets, facing, trunk="rigid", refine=True, workers=2)
    np.testing.assert_array_equal(forked.positions, fitted.positions)


def test_refine_keeps_walker_hips_and_knees():
    graphs, targets, facing, truth = _walker()
    cs = chain_structure(graphs, targets, facing, refine=True)
    for hip, knee in _leg_errors(cs, truth):
        assert np.median(hip) < 0.02 and np.median(knee) < 0.03


def test_symmetric_mirrors_hips_and_shares_lengths():
    graphs, targets, facing, truth = _walker()
    cs = chain_structure(graphs, targets, facing, symmetric=True)
    idx = {n: j for j, n in enumerate(cs.names)}
    for joint in ("hip", "knee", "ankle", "leg_end", "shoulder", "elbow", "arm_end"):
        np.testing.assert_allclose(cs.lengths[idx[f"left_{joint}"]],
                                   cs.lengths[idx[f"right_{joint}"]], rtol=1e-9)
    pelvis = cs.positions[:, idx["pelvis"]]
    for b in ("left_leg", "right_leg"):
        side = b.split("_")[0]
        hip = np.array([t[b][0] for t in truth])
        err = np.linalg.norm(cs.positions[:, idx[f"{side}_hip"]] - hip, axis=1)
        assert np.max(err) < 0.02
    # Mirrored hips: the pelvis (their midpoint) is equidistant from both.
    np.testing.assert_allclose(np.linalg.norm(cs.positions[:, idx["left_hip"]] - pelvis, axis=1),
                               np.linalg.norm(cs.positions[:, idx["right_hip"]] - pelvis, axis=1),
                               atol=1e-9)


@pytest.mark.parametrize("wrist", ["none", "area"])
def test_arm_split_keeps_human_ratio(wrist):
    from reebkin.kin.linklengths import ARM_RATIO, ARM_RATIO_RANGE

    graphs, targets, facing, _ = _bender(hand=0.08 if wrist == "area" else None)
    cs = chain_structure(graphs, targets, facing, trunk="split", wrist=wrist, arm_split=True)
    idx = {n: j for j, n in enumerate(cs.names)}
    for side in ("left", "right"):
        lower = f"{side}_wrist" if wrist == "area" else f"{side}_arm_end"
        ratio = cs.lengths[idx[f"{side}_elbow"]] / cs.lengths[idx[lower]]
        assert ARM_RATIO_RANGE[0] <= ratio <= ARM_RATIO_RANGE[1] or np.isclose(ratio, ARM_RATIO)
    # The bender's arms bend by 0.7 rad in every frame: their true ratio 0.3 / 0.26 is kept.
    plain = chain_structure(graphs, targets, facing, trunk="split", wrist=wrist)
    np.testing.assert_array_equal(cs.lengths, plain.lengths)


def test_arm_split_outside_range_takes_anthropometric_ratio(monkeypatch):
    import reebkin.kin.linklengths as linklengths

    graphs, targets, facing, _ = _bender()
    plain = chain_structure(graphs, targets, facing, trunk="split")
    monkeypatch.setattr(linklengths, "ARM_RATIO_RANGE", (5.0, 6.0))   # no real arm is inside
    cs = chain_structure(graphs, targets, facing, trunk="split", arm_split=True)
    idx = {n: j for j, n in enumerate(cs.names)}
    for side in ("left", "right"):
        upper, fore = cs.lengths[idx[f"{side}_elbow"]], cs.lengths[idx[f"{side}_arm_end"]]
        np.testing.assert_allclose(upper / fore, linklengths.ARM_RATIO)
        np.testing.assert_allclose(upper + fore, plain.lengths[idx[f"{side}_elbow"]]
                                   + plain.lengths[idx[f"{side}_arm_end"]])
    assert any("outside" in n for n in cs.notes)


@pytest.mark.parametrize("bad", ["nope", "", "surface"])
def test_chain_structure_rejects_bad_missing_arm(bad):
    graphs, targets, facing, _ = _walker()
    with pytest.raises(ValueError, match="missing_arm"):
        chain_structure(graphs, targets, facing, missing_arm=bad)


def test_missing_arm_interpolated_between_frames_that_show_it():
    """Frames 3-5 glue the left hand to the pelvis: 'interpolate' fills them linearly in time
    from frames 2 and 6 instead of reading the deformed model."""
    graphs, targets, facing, _ = _walker()
    glued = list(graphs)
    for f in (3, 4, 5):
        nodes, edges = graphs[f]
        hand = np.flatnonzero(np.bincount(edges.ravel(), minlength=len(nodes)) == 1)[1]
        glued[f] = (nodes, np.vstack([edges, [[hand, 0]]]))
    cs = chain_structure(glued, targets, facing, fallback=graphs, missing_arm="interpolate")
    from_model = chain_structure(glued, targets, facing, fallback=graphs)
    elbow = cs.names.index("left_elbow")
    for f, w in ((3, 0.25), (4, 0.5), (5, 0.75)):
        np.testing.assert_allclose(cs.positions[f, elbow],
                                   (1 - w) * cs.positions[2, elbow] + w * cs.positions[6, elbow],
                                   atol=1e-9)
    assert not np.allclose(cs.positions[3:6, elbow], from_model.positions[3:6, elbow])



@pytest.mark.parametrize("count,shares", [(1, (0.5,)), (2, (0.25, 0.5)), (3, (0.25, 0.5, 0.75))])
def test_spine_joints_at_equal_shares_of_trunk_path(count, shares):
    """The bender's trunk path runs 0.3 m up from the pelvis node to the chest, then 0.3 m up
    its bending thorax to the neck node: each spine joint sits at its share of that path (to
    within the ~1 mm the pelvis frame's axis, fitted to resampled points, tilts)."""
    from reebkin.kin.bodyparts import SPINE_NAMES

    graphs, targets, facing, _ = _bender()
    cs = chain_structure(graphs, targets, facing, trunk="split", spine_joints=count)
    idx = {n: j for j, n in enumerate(cs.names)}
    spine = SPINE_NAMES[count]
    assert cs.names[:count + 2] == ("pelvis", *spine, "neck")
    assert len(cs.names) == 17 + count
    np.testing.assert_array_equal(cs.parents[:count + 2], np.arange(-1, count + 1))
    for side in ("left", "right"):
        assert cs.parents[idx[f"{side}_shoulder"]] == idx[spine[-1]]
    for f, (nodes, _, _) in enumerate(graphs):
        low, mid, high = nodes[0], nodes[2], nodes[4]
        up = (high - mid) / np.linalg.norm(high - mid)
        for name, share in zip(spine, shares):
            arc = 0.6 * share
            want = low + [0.0, arc, 0.0] if arc <= 0.3 else mid + (arc - 0.3) * up
            np.testing.assert_allclose(cs.positions[f, idx[name]], want, atol=2e-3)
    lengths = np.linalg.norm(cs.positions[:, 1:] - cs.positions[:, cs.parents[1:]], axis=2)
    np.testing.assert_allclose(lengths, np.broadcast_to(cs.lengths[1:], lengths.shape), atol=1e-9)


def test_head_is_one_link_from_the_neck_to_the_head_end():
    """The head branch (neck node, a node 0.1 m up, the head end 0.25 m up) narrows at its
    middle node: no joint goes there, the head end hangs from the neck."""
    graphs, targets, facing, _ = _bender(bend=0.3)
    graphs = [(n, e, np.r_[a[:5], 0.5, 2.0, a[7:]]) for n, e, a in graphs]
    cs = chain_structure(graphs, targets, facing, trunk="split")
    idx = {n: j for j, n in enumerate(cs.names)}
    assert "head" not in idx and cs.parents[idx["head_end"]] == idx["neck"]
    for f, (nodes, _, _) in enumerate(graphs):
        up = (nodes[4] - nodes[2]) / np.linalg.norm(nodes[4] - nodes[2])
        np.testing.assert_allclose(cs.positions[f, idx["head_end"]], nodes[4] + 0.25 * up,
                                   atol=1e-6)


def test_chain_structure_rejects_bad_spine_joints():
    graphs, targets, facing, _ = _bender(n_frames=6)
    for bad in (0, 4):
        with pytest.raises(ValueError, match="spine_joints"):
            chain_structure(graphs, targets, facing, spine_joints=bad)


def test_refine_with_a_jointed_spine_keeps_shoulders_and_lengths():
    graphs, targets, facing, truth = _bender()
    cs = chain_structure(graphs, targets, facing, refine=True, spine_joints=3)
    for side in ("left", "right"):
        err = _joint_error(cs, truth, f"{side}_shoulder", f"{side}_arm", 0)
        assert np.max(err) < 0.025
    lengths = np.linalg.norm(cs.positions[:, 1:] - cs.positions[:, cs.parents[1:]], axis=2)
    np.testing.assert_allclose(lengths, np.broadcast_to(cs.lengths[1:], lengths.shape), atol=1e-9)


@pytest.mark.parametrize("held", [True, "forward"])
def test_arms_held_out_take_their_shoulders_from_the_first_arm_node(held):
    """Arms held out give nearly level upper-arm lines whose crossing with the neck node's
    level lies anywhere along them: the shoulders still come out where the arms leave the
    trunk."""
    graphs, targets, facing, truth = _bender(bend=0.0, arms_out=held)
    cs = chain_structure(graphs, targets, facing)
    for side in ("left", "right"):
        err = _joint_error(cs, truth, f"{side}_shoulder", f"{side}_arm", 0)
        assert np.max(err) < 0.02


def test_refine_leaves_out_the_trunk_of_a_frame_without_its_arms():
    """Frames 6-9 glue both hands to the pelvis and pull the trunk path 0.12 m aside (arms
    lying on the torso shift its level sets' centroids): the fit keeps the spine where the
    frames around them put it."""
    graphs, targets, facing, _ = _bender(bend=0.0)
    glued = list(graphs)
    for f in (6, 7, 8, 9):
        nodes, edges, areas = graphs[f]
        nodes = nodes.copy()
        nodes[1:4, 2] += 0.12
        hands = [int(np.argmin(np.linalg.norm(nodes - targets[f, k], axis=1))) for k in (1, 2)]
        glued[f] = (nodes, np.vstack([edges, [[h, 0] for h in hands]]), areas)
    cs = chain_structure(glued, targets, facing, fallback=[g[:2] for g in graphs], refine=True,
                         spine_joints=3,
                         missing_arm="interpolate")
    for name, want in (("spine", [0.0, 0.95, 0.0]), ("chest", [0.0, 1.1, 0.0])):
        err = np.linalg.norm(cs.positions[6:10, cs.names.index(name)] - want, axis=1)
        # Fitted to the shifted trunk points they would sit ~0.09 m aside.
        assert np.max(err) < 0.03


def test_five_ended_frame_labelled_after_its_neighbours_when_the_model_drifts():
    """Frame 0's model end-points have drifted: its head end-point 0.05 m above the left hand,
    its left arm's 0.36 m from the head end, which alone swaps them; the next frame's labels
    keep them (the hand moves 0.22 m from frame 0 to frame 1)."""
    graphs, targets, facing, truth = _bender(bend=0.0)
    nodes, edges = graphs[0][0], graphs[0][1]
    head_end, hand = targets[0, 0].copy(), targets[0, 1].copy()
    drifted = targets.copy()
    drifted[0, 0] = hand + [0.0, 0.05, 0.0]
    drifted[0, 1] = head_end + [0.3, -0.2, 0.0]
    alone = label_ends(nodes, edges, dict(zip(FIVE, drifted[0])))
    assert np.allclose(nodes[alone["head"]], hand)          # the model alone swaps them
    cs = chain_structure(graphs, drifted, facing)
    np.testing.assert_allclose(cs.positions[0, cs.names.index("head_end")], head_end, atol=1e-9)
    assert any("labelled after their neighbours" in n and n.endswith(": 0") for n in cs.notes)
    ref = chain_structure(graphs, targets, facing)
    np.testing.assert_allclose(cs.positions, ref.positions, atol=1e-9)


def test_end_weight_pulls_the_end_joint_to_its_end_node():
    """Each frame's left hand node is moved 0.06 m off the forearm's line: a heavier end node
    draws the arm's end joint closer to it; the lengths hold whatever the weight."""
    graphs, targets, facing, _ = _bender(bend=0.0)
    moved = []
    for f, (nodes, edges, areas) in enumerate(graphs):
        nodes = nodes.copy()
        hand = int(np.argmin(np.linalg.norm(nodes - targets[f, 1], axis=1)))
        nodes[hand] += [0.0, 0.0, 0.06]
        moved.append((nodes, edges, areas))
    gap = {}
    for w in (0.0, 4.0):
        cs = chain_structure(moved, targets + [[0, 0, 0], [0, 0, 0.06], [0, 0, 0], [0, 0, 0],
                                               [0, 0, 0]], facing, refine=True, end_weight=w)
        end = cs.positions[:, cs.names.index("left_arm_end")]
        gap[w] = np.mean(np.linalg.norm(end - (targets[:, 1] + [0, 0, 0.06]), axis=1))
        lengths = np.linalg.norm(cs.positions[:, 1:] - cs.positions[:, cs.parents[1:]], axis=2)
        np.testing.assert_allclose(lengths, np.broadcast_to(cs.lengths[1:], lengths.shape),
                                   atol=1e-9)
    assert gap[4.0] < gap[0.0] - 0.005


@pytest.mark.parametrize("bad", [-1.0, float("nan")])
def test_chain_structure_rejects_bad_end_weight(bad):
    graphs, targets, facing, _ = _bender()
    with pytest.raises(ValueError, match="end_weight"):
        chain_structure(graphs, targets, facing, refine=True, end_weight=bad)


def test_arms_labelled_against_the_legs_chirality_are_swapped_back():
    graphs, targets, facing, _ = _walker()
    ref = chain_structure(graphs, targets, facing)
    assert not any("swapped" in n for n in ref.notes)
    mirrored = targets[:, [0, 2, 1, 3, 4]]                      # left arm on the right leg's side
    got = chain_structure(graphs, mirrored, facing)
    np.testing.assert_allclose(got.positions, ref.positions, atol=1e-12)
    assert any("arms' left and right swapped" in n for n in got.notes)


def test_neck_of_a_frame_with_both_arms_lost_keeps_its_place():
    """Frames 4-7 glue both hands to the pelvis node: with their stand-ins the arms' junction
    would be found at the pelvis; the neck node is put the head's usual path length below
    the head end instead, and the trunk frame's fixed places are learnt from the other frames."""
    graphs, targets, facing, _ = _walker()
    ref = chain_structure(graphs, targets, facing, missing_arm="interpolate")
    glued = list(graphs)
    for f in (4, 5, 6, 7):
        nodes, edges = graphs[f]
        hands = np.flatnonzero(np.bincount(edges.ravel(), minlength=len(nodes)) == 1)[1:3]
        glued[f] = (nodes, np.vstack([edges, [[hands[0], 0], [hands[1], 0]]]))
    cs = chain_structure(glued, targets, facing, missing_arm="interpolate")
    for name in ("neck", "left_hip", "right_hip", "chest"):
        j = ref.names.index(name)
        gap = np.linalg.norm(cs.positions[:, j] - ref.positions[:, j], axis=1)
        assert gap.max() < 0.02, (name, gap.round(3))
