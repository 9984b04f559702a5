"""Tests of reebkin.kin.integrate and the cluster / integrate stages (Sec 2.5)."""

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.atomic import save_npz
from reebkin.cli import main
from reebkin.errors import ReebkinError
from reebkin.kin.carry import snap_to_graph
from reebkin.kin.cluster import ClusterParams, piecewise_structure
from reebkin.kin.integrate import (IntegrateParams, choose_branches, export_bvh, fk_deviation,
                                   integrate_structures)

sys.path.insert(0, str(Path(__file__).parent))
from _walker import walker  # noqa: E402

# Joints carried off their own interval follow other nodes: a few mm of slack.
CARRY_TOL = 5e-3
EXACT = 1e-9
BVH_TOL = 1e-3
# The paper's integration (Sec 2.5), and method 'chains' with every option of the default run off.
PAPER = IntegrateParams(method="paper")
BARE_CHAINS = IntegrateParams(method="chains", chain_smooth=0, chain_wrist="none",
                              chain_refine=False, chain_symmetric=False, chain_arm_split=False,
                              chain_missing_arm="model", chain_spine_joints=1,
                              chain_end_weight=2.0, chain_pose_fit="none")


def _split(frames, positions, edges, spans, *, params=None, permute=()):
    fits, structures = [], []
    for k, (a, b) in enumerate(spans):
        p = positions[a:b]
        e = edges
        if k in permute:
            perm = np.random.default_rng(k).permutation(p.shape[1])
            inv = np.argsort(perm)
            p = p[:, perm]
            e = np.sort(inv[edges], axis=1)
        fits.append((frames[a:b], p, e))
        structures.append(piecewise_structure(frames[a:b], p, e, params=params))
    return fits, structures


@pytest.mark.parametrize("joints", ["boundary", "rotation_centre"])
def test_two_overlapping_intervals_give_one_consistent_structure(joints):
    frames, positions, edges, _ = walker(n_frames=30)
    fits, structures = _split(frames, positions, edges, [(0, 18), (12, 30)],
                              params=ClusterParams(joints=joints), permute=(1,))
    assert set(structures[0].joint_names) == set(structures[1].joint_names)
    k = integrate_structures(structures, fits, frames,
                             params=dataclasses.replace(PAPER, constant_lengths=False))
    assert set(k.names) == set(structures[0].joint_names)
    assert k.positions.shape == (30, len(k.names), 3)
    for s, (f, _, _) in zip(structures, fits):
        rows = np.searchsorted(frames, f)
        for j, name in enumerate(k.names):
            mine = s.joint_positions[:, s.joint_names.index(name)]
            assert np.abs(k.positions[rows, j] - mine).max() < CARRY_TOL, name
        for j, name in enumerate(k.names):
            p = k.parents[j]
            sp = s.joint_parents[s.joint_names.index(name)]
            assert (p < 0 and sp < 0) or k.names[p] == s.joint_names[sp]


def test_constant_lengths_make_links_rigid_and_bvh_exact():
    frames, positions, edges, _ = walker(n_frames=30)
    fits, structures = _split(frames, positions, edges, [(0, 18), (12, 30)],
                              params=ClusterParams(joints="rotation_centre"))
    k = integrate_structures(structures, fits, frames, params=PAPER)
    lengths = k.link_lengths()[:, 1:]
    assert np.max(lengths.std(axis=0)) < EXACT
    assert fk_deviation(k) < EXACT


def test_bvh_round_trip_within_a_millimetre(tmp_path):
    pytest.importorskip("reebkin.mocap.bvh")
    from reebkin.mocap.bvh import read_bvh

    frames, positions, edges, _ = walker(n_frames=24)
    fits, structures = _split(frames, positions, edges, [(0, 14), (10, 24)])
    k = integrate_structures(structures, fits, frames, params=PAPER)
    fk_dev, trip = export_bvh(tmp_path / "s.bvh", k, fps=30.0, order="ZXY", unit_scale=0.01)
    assert fk_dev < BVH_TOL and trip < BVH_TOL
    back = read_bvh(tmp_path / "s.bvh", unit_scale=0.01)
    cols = [back.skeleton.names.index(n) for n in k.names]
    assert np.abs(back.positions[:, cols] - k.positions).max() < BVH_TOL


def test_choose_branches_prefers_detail_then_steadier_links():
    frames, positions, edges, _ = walker(n_frames=20)
    _, (a,) = _split(frames, positions, edges, [(0, 20)])
    rigid_arm = positions.copy()
    fits, (b,) = _split(frames, rigid_arm, edges, [(0, 20)],
                        params=ClusterParams(threshold=0.5))
    n_a = sum(x == "left_arm" for x in a.joint_branches)
    n_b = sum(x == "left_arm" for x in b.joint_branches)
    assert n_a > n_b
    assert choose_branches([b, a])["left_arm"] == 1
    assert choose_branches([a, a])["left_arm"] == 0


def test_frames_outside_intervals_are_interpolated_and_reported():
    frames, positions, edges, _ = walker(n_frames=30)
    fits, structures = _split(frames, positions, edges, [(0, 12), (15, 30)])
    k = integrate_structures(structures, fits, frames, params=PAPER)
    assert np.all(np.isfinite(k.positions))
    assert any("interpolated" in n for n in k.notes)


@pytest.mark.parametrize("case", ["empty", "count", "frames", "order"])
def test_bad_inputs_raise_one_line(case):
    frames, positions, edges, _ = walker(n_frames=20)
    fits, structures = _split(frames, positions, edges, [(0, 12), (8, 20)])
    args = {"empty": ([], [], frames), "count": (structures, fits[:1], frames),
            "frames": (structures, fits[::-1][:1] + fits[1:], frames),
            "order": (structures[::-1], fits[::-1], frames)}[case]
    with pytest.raises(ReebkinError) as info:
        integrate_structures(*args, params=PAPER)
    assert "\n" not in str(info.value)


def test_deterministic_and_inputs_unchanged():
    frames, positions, edges, _ = walker(n_frames=20)
    fits, structures = _split(frames, positions, edges, [(0, 12), (8, 20)])
    before = [f[1].copy() for f in fits]
    joints_before = [s.joint_positions.copy() for s in structures]
    a = integrate_structures(structures, fits, frames, params=PAPER)
    b = integrate_structures(structures, fits, frames, params=PAPER)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.names == b.names
    for f, p in zip(fits, before):
        np.testing.assert_array_equal(f[1], p)
    for s, p in zip(structures, joints_before):
        np.testing.assert_array_equal(s.joint_positions, p)


def test_cluster_and_integrate_stages_end_to_end(tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("reebkin.mocap.bvh")
    frames, positions, edges, _ = walker(n_frames=24)
    kins, fit_paths = [], []
    for k, (a, b) in enumerate([(0, 14), (10, 24)]):
        fp = tmp_path / f"{k:03d}.fit.npz"
        save_npz(fp, frames=frames[a:b], positions=positions[a:b], edges=edges,
                 model_frame=np.int64(a), init_frame=frames[a:b])
        kp = tmp_path / f"{k:03d}.kin.json"
        assert main(["cluster", "--fit", str(fp), "--params", '{"joints": "rotation_centre"}',
                     "--output", str(kp)]) == 0
        kins.append(str(kp))
        fit_paths.append(str(fp))
    out = {"structure": tmp_path / "ks.json", "joints": tmp_path / "j.parquet",
           "bvh": tmp_path / "s.bvh"}
    assert main(["integrate", "--kin", *kins, "--fits", *fit_paths, "--frames", "0-23", "--fps", "30",
                 "--params", '{"method": "paper"}', "--structure", str(out["structure"]), "--joints", str(out["joints"]),
                 "--bvh", str(out["bvh"])]) == 0
    doc = json.loads(out["structure"].read_text())
    names = [j["name"] for j in doc["joints"]]
    assert doc["joints"][0]["parent"] is None
    assert all(j["parent"] in names for j in doc["joints"][1:])
    assert {j["branch"] for j in doc["joints"]} == {"trunk", "head", "left_arm", "right_arm",
                                                    "left_leg", "right_leg"}
    assert all(link["length_mm"] > 0 for link in doc["links"])
    assert doc["bvh"]["roundtrip_deviation_mm"] < 1.0
    table = pd.read_parquet(out["joints"])
    assert list(table.columns) == ["frame", "joint", "x_mm", "y_mm", "z_mm"]
    assert len(table) == 24 * len(names)
    assert sorted(table["frame"].unique()) == list(range(24))
    assert not [p.name for p in tmp_path.iterdir() if ".tmp" in p.name]


def test_cluster_stage_reports_bad_fit(tmp_path, capsys):
    bad = tmp_path / "x.fit.npz"
    bad.write_bytes(b"not a zip")
    assert main(["cluster", "--fit", str(bad), "--output", str(tmp_path / "x.kin.json")]) == 2
    assert "x.fit.npz" in capsys.readouterr().err
    short = tmp_path / "s.fit.npz"
    save_npz(short, frames=np.arange(2), positions=np.zeros((2, 3, 3)), edges=np.array([[0, 1]]))
    assert main(["cluster", "--fit", str(short), "--output", str(tmp_path / "s.kin.json")]) == 2
    assert "s.fit.npz" in capsys.readouterr().err


def test_integrate_snap_and_human_trunk_on_the_walker():
    frames, positions, edges, _ = walker(n_frames=30)
    fits, structures = _split(frames, positions, edges, [(0, 18), (12, 30)])
    with pytest.raises(ReebkinError, match="--graphs"):
        integrate_structures(structures, fits, frames, params=IntegrateParams(method="paper", snap=True))
    graphs = [(positions[f], edges) for f in range(len(frames))]
    k = integrate_structures(structures, fits, frames, graphs=graphs, params=dataclasses.replace(
        PAPER, snap=True, constant_lengths=False, trunk="human"))
    assert k.names[:3] == ("pelvis", "spine", "thorax")
    # Every joint lies on its frame's graph.
    for f in range(len(frames)):
        np.testing.assert_allclose(snap_to_graph(k.positions[f], positions[f], edges),
                                   k.positions[f], atol=1e-9)
    with pytest.raises(ValueError, match="trunk"):
        integrate_structures(structures, fits, frames, params=IntegrateParams(method="paper", trunk="pelvis"))


def test_integrate_chains_method_on_the_walker():
    frames, positions, edges, _ = walker(n_frames=30)
    fits, structures = _split(frames, positions, edges, [(0, 18), (12, 30)])
    with pytest.raises(ReebkinError, match="--graphs"):
        integrate_structures(structures, fits, frames, params=IntegrateParams(method="chains"))
    with pytest.raises(ValueError, match="method"):
        integrate_structures(structures, fits, frames, params=IntegrateParams(method="spline"))
    graphs = [(positions[f], edges) for f in range(len(frames))]
    k = integrate_structures(structures, fits, frames, graphs=graphs,
                             params=dataclasses.replace(BARE_CHAINS, chain_smooth=5))
    assert len(k.names) <= 24 and k.names[0] == "pelvis"
    lengths = k.link_lengths()[:, 1:]
    np.testing.assert_allclose(lengths, np.broadcast_to(lengths[0], lengths.shape), atol=1e-9)
    assert fk_deviation(k) < 1e-6


@pytest.mark.parametrize("trunk,wrist", [("split", "area"),
                                         ("rigid", "fraction")])
def test_integrate_chains_split_trunk_and_hand_link(trunk, wrist):
    frames, positions, edges, _ = walker(n_frames=30)
    fits, structures = _split(frames, positions, edges, [(0, 18), (12, 30)])
    # Area shares present (flat: 'area' finds no narrowing and falls back to the share).
    graphs = [(positions[f], edges, np.full(len(positions[f]), 0.01)) for f in range(len(frames))]
    params = dataclasses.replace(BARE_CHAINS, chain_smooth=5, chain_trunk=trunk,
                                 chain_wrist=wrist)
    k = integrate_structures(structures, fits, frames, graphs=graphs, params=params)
    assert len(k.names) <= 24 and "left_wrist" in k.names and "right_wrist" in k.names
    assert k.names[k.names.index("left_wrist") + 1] == "left_arm_end"
    lengths = k.link_lengths()[:, 1:]
    np.testing.assert_allclose(lengths, np.broadcast_to(lengths[0], lengths.shape), atol=1e-9)
    assert fk_deviation(k) < 1e-6
    with pytest.raises(ValueError, match="trunk"):
        integrate_structures(structures, fits, frames, graphs=graphs,
                             params=dataclasses.replace(BARE_CHAINS, chain_trunk="bent"))


def test_integrate_chains_end_weight_reaches_the_fit():
    frames, positions, edges, _ = walker(n_frames=30)
    fits, structures = _split(frames, positions, edges, [(0, 18), (12, 30)])
    graphs = [(positions[f], edges) for f in range(len(frames))]
    base = dataclasses.replace(BARE_CHAINS, chain_smooth=5, chain_refine=True)
    light, heavy = (integrate_structures(structures, fits, frames, graphs=graphs,
                                         params=dataclasses.replace(base, chain_end_weight=w))
                    for w in (0.0, 4.0))
    assert light.names == heavy.names
    assert not np.allclose(light.positions, heavy.positions)
    with pytest.raises(ValueError, match="end_weight"):
        integrate_structures(structures, fits, frames, graphs=graphs,
                             params=dataclasses.replace(base, chain_end_weight=-1.0))


def test_integrate_chains_pose_smooth_smooths_the_volume_fit():
    # One box holding the whole walk: the volume fit runs, and smoothing its result in time is
    # exactly chain_pose_smooth's difference.
    from reebkin.kin.articulation import impose_lengths
    from reebkin.kin.tracks import smooth_tracks

    frames, positions, edges, _ = walker(n_frames=30)
    fits, structures = _split(frames, positions, edges, [(0, 18), (12, 30)])
    graphs = [(positions[f], edges) for f in range(len(frames))]
    lo = positions.reshape(-1, 3).min(axis=0) - 0.3
    box = (np.ones(np.ceil((positions.reshape(-1, 3).max(axis=0) + 0.3 - lo) / 0.05).astype(int), bool),
           lo, 0.05)
    base = dataclasses.replace(BARE_CHAINS, chain_smooth=5, chain_pose_fit="volume")
    raw, smooth = (integrate_structures(structures, fits, frames, graphs=graphs, volumes=[box] * 30,
                                        params=dataclasses.replace(base, chain_pose_smooth=on))
                   for on in (False, True))
    assert raw.names == smooth.names
    lengths = raw.link_lengths()[0]
    expected = impose_lengths(smooth_tracks(raw.positions, window=5), raw.parents, lengths)
    np.testing.assert_allclose(smooth.positions, expected, atol=1e-9)
    assert not np.allclose(raw.positions, smooth.positions, atol=1e-6)
