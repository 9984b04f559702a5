import numpy as np
import pytest

from reebkin.mocap import load_deepmimic, rest_positions
from reebkin.mocap.groundtruth import body_parts
from reebkin.synth.body import BODY_PARTS, BodyModel, body_surface, mesh_edges_closed, stick_figure

VOXEL = 0.015   # coarser than the default so the test stays fast; topology must hold all the same


@pytest.fixture(scope="module")
def walk():
    motion = load_deepmimic("walk")
    roles = body_parts(motion.skeleton)
    rest = rest_positions(motion.skeleton)
    return motion, rest, roles, BodyModel(rest, roles, voxel_size=VOXEL, blend=0.015, girth=1.0)


def _n_components(faces, n):
    import scipy.sparse
    import scipy.sparse.csgraph

    e = faces[:, [0, 1, 1, 2]].reshape(-1, 2)
    g = scipy.sparse.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    return scipy.sparse.csgraph.connected_components(g, directed=False)[0]


def _signed_volume(v, f):
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def test_every_walk_frame_is_closed_and_single_component(walk):
    motion, _, _, model = walk
    for f in range(0, motion.n_frames, 3):
        s = model.pose(motion.positions[f])
        assert mesh_edges_closed(s.faces), f"frame {f} has open edges"
        assert _n_components(s.faces, len(s.vertices)) == 1, f"frame {f} has several components"
        assert np.all(np.bincount(s.faces.ravel(), minlength=len(s.vertices)) > 0)


def test_surface_is_outward_oriented(walk):
    _, rest, _, model = walk
    s = model.pose(rest)
    assert _signed_volume(s.vertices, s.faces) > 0.03          # a human is ~0.06 m^3
    assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
    # Normals agree with the face orientation.
    a, b, c = (s.vertices[s.faces[:, i]] for i in range(3))
    fn = np.cross(b - a, c - a)
    vn = s.normals[s.faces].mean(axis=1)
    assert np.mean(np.einsum("ij,ij->i", fn, vn) > 0) > 0.99


def test_rest_height_matches_skeleton(walk):
    _, rest, roles, model = walk
    skeleton_height = rest[roles["head_top"], 1] - min(rest[roles["l_toe"], 1], rest[roles["r_toe"], 1])
    assert model.rest_height() == pytest.approx(skeleton_height, rel=0.03)


def test_proportions_are_human(walk):
    _, rest, roles, model = walk
    v = model.pose(rest).vertices
    shoulder_y = rest[roles["l_shoulder"], 1]
    # Just below the shoulders (arms hang at the sides): wider across than deep.
    band = v[np.abs(v[:, 1] - (shoulder_y - 0.05)) < 0.01]
    lateral = np.ptp(band[:, 2])
    depth = np.ptp(band[:, 0])
    assert lateral > 1.5 * depth
    assert 0.3 < lateral < 0.6
    # The head is an ellipsoid a bit narrower than deep, not a stick.
    top = v[v[:, 1] > rest[roles["head_top"], 1] - 0.12]
    assert 0.1 < np.ptp(top[:, 2]) < 0.2
    # A thigh is thicker than a forearm.
    model_r = model._radii["l"]
    assert model_r["hip"] > 1.8 * model_r["wrist"]


def test_part_labels_cover_the_body(walk):
    _, rest, roles, model = walk
    s = model.pose(rest)
    names = {BODY_PARTS[i] for i in np.unique(s.part)}
    assert {"head", "chest", "thigh", "foot", "hand", "forearm"} <= names
    feet = s.vertices[s.part == BODY_PARTS.index("foot")]
    assert feet[:, 1].mean() < 0.1 * (s.vertices[:, 1].max() - s.vertices[:, 1].min()) + s.vertices[:, 1].min()


@pytest.mark.parametrize("stride", [0.0, 0.35])
def test_stick_figure_is_closed(stride):
    rest, roles = stick_figure()
    pose, _ = stick_figure(stride=stride, arm_swing=stride)
    s = body_surface(rest, roles, pose, voxel_size=0.02, blend=0.015, girth=1.0)
    assert mesh_edges_closed(s.faces)
    assert _n_components(s.faces, len(s.vertices)) == 1


def test_pose_is_deterministic_and_leaves_input_alone():
    rest, roles = stick_figure()
    pose, _ = stick_figure(stride=0.3)
    before = pose.copy()
    model = BodyModel(rest, roles, voxel_size=0.025, blend=0.015, girth=1.0)
    a, b = model.pose(pose), model.pose(pose)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)
    np.testing.assert_array_equal(pose, before)


def test_translation_moves_the_surface():
    rest, roles = stick_figure()
    model = BodyModel(rest, roles, voxel_size=0.025, blend=0.015, girth=1.0)
    a = model.pose(rest)
    b = model.pose(rest + [1.0, 0.0, -2.0])
    assert b.vertices[:, 0].mean() - a.vertices[:, 0].mean() == pytest.approx(1.0, abs=0.01)
    assert b.vertices[:, 2].mean() - a.vertices[:, 2].mean() == pytest.approx(-2.0, abs=0.01)


def test_girth_scales_volume():
    rest, roles = stick_figure()
    vols = [_signed_volume(*(lambda s: (s.vertices, s.faces))(
        body_surface(rest, roles, rest, voxel_size=0.02, blend=0.015, girth=g))) for g in (0.8, 1.2)]
    assert vols[1] > 1.2 * vols[0]


def test_missing_role_and_bad_shapes():
    rest, roles = stick_figure()
    bad = dict(roles)
    del bad["l_toe"]
    with pytest.raises(ValueError, match="l_toe"):
        BodyModel(rest, bad, voxel_size=0.02, blend=0.01, girth=1.0)
    with pytest.raises(ValueError, match="rest_positions"):
        BodyModel(rest[:, :2], roles, voxel_size=0.02, blend=0.01, girth=1.0)
    with pytest.raises(ValueError):
        BodyModel(rest, roles, voxel_size=0.0, blend=0.01, girth=1.0)
    with pytest.raises(ValueError, match="blend"):
        BodyModel(rest, roles, voxel_size=0.02, blend=-0.01, girth=1.0)
    with pytest.raises(ValueError, match="girth"):
        BodyModel(rest, roles, voxel_size=0.02, blend=0.01, girth=0.0)


@pytest.mark.parametrize("faces, closed", [
    (np.zeros((0, 3), dtype=np.int64), False),
    (np.array([[0, 1, 2]]), False),
    (np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]]), True),
    (np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3], [0, 1, 4]]), False),   # an edge in three faces
])
def test_mesh_edges_closed(faces, closed):
    assert mesh_edges_closed(faces) is closed


CMU = __import__("pathlib").Path(__file__).resolve().parents[3] / "shared" / "data" / "cmu" / "131_01.bvh"


@pytest.mark.skipif(not CMU.is_file(), reason="needs ../shared/data/cmu/131_01.bvh")
def test_cmu_bvh_body_is_closed_and_as_tall_as_its_skeleton():
    from reebkin.mocap.bvh import CMU_UNIT_SCALE, read_bvh

    motion = read_bvh(CMU, unit_scale=CMU_UNIT_SCALE)
    rest = rest_positions(motion.skeleton)
    model = BodyModel(rest, body_parts(motion.skeleton), voxel_size=VOXEL, blend=0.015, girth=1.0)
    for f in (0, 300, 600):
        s = model.pose(motion.positions[f])
        assert mesh_edges_closed(s.faces) and _n_components(s.faces, len(s.vertices)) == 1
    assert model.rest_height() == pytest.approx(np.ptp(rest[:, 1]), rel=0.04)


@pytest.mark.parametrize("flex_deg", [-30.0, 0.0, 30.0])
def test_foot_follows_a_flexed_ankle(flex_deg):
    # The toe end stays at the foot's tip however the ankle flexes: the foot is
    # rigid with the ankle-to-toe bone, not with the shank.
    rest, roles = stick_figure()
    pose = rest.copy()
    a, t = roles["l_ankle"], roles["l_toe"]
    c, s = np.cos(np.radians(flex_deg)), np.sin(np.radians(flex_deg))
    d = rest[t] - rest[a]
    pose[t] = rest[a] + np.array([c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]])
    voxel = 0.01
    surf = BodyModel(rest, roles, voxel_size=voxel, blend=0.015, girth=1.0).pose(pose)
    feet = surf.vertices[surf.part == BODY_PARTS.index("foot")]
    gap = np.linalg.norm(feet - pose[t], axis=1)
    assert gap.min() < 1.5 * voxel
    along = (feet - pose[a]) @ (pose[t] - pose[a]) / np.linalg.norm(pose[t] - pose[a])
    assert along.max() == pytest.approx(np.linalg.norm(d), abs=1.5 * voxel)


def test_adult_body_is_the_previous_code_s(walk):
    # Measured with the body code before the variants were added (commit 34d80b1): the adult
    # body must not change by a bit.
    motion, _, _, model = walk
    assert model.build == "adult"
    sdf, origin = model.field(motion.positions[10])
    assert sdf.shape == (33, 115, 51)
    np.testing.assert_array_equal(origin, [0.15, -0.045, -0.375])
    assert float(sdf.astype(np.float64).sum()) == 102395.7378947844
    assert int((sdf < 0).sum()) == 13006
    s = model.pose(motion.positions[10])
    assert (len(s.vertices), len(s.faces)) == (8804, 17604)
    assert float(s.vertices.sum()) == 10736.273122515679
    assert _signed_volume(s.vertices, s.faces) == pytest.approx(0.043196926921777457, rel=1e-12)


def test_distance_agrees_with_the_field(walk):
    motion, _, _, model = walk
    sdf, origin = model.field(motion.positions[5])
    rng = np.random.default_rng(0)
    idx = np.stack([rng.integers(0, n, 2000) for n in sdf.shape], axis=1)
    d = model.distance(motion.positions[5], origin + idx * model.voxel_size)
    # The field evaluates each primitive only in its box grown by blend + 2 voxels, so it is exact
    # wherever it is below that.
    near = sdf[tuple(idx.T)] < model.blend + 2 * model.voxel_size - 1e-3
    assert near.sum() > 100
    np.testing.assert_allclose(d[near], sdf[tuple(idx.T)][near], atol=1e-5)
