import numpy as np
import pytest

from reebkin.mocap import anatomical_joints, load_deepmimic, local_rotations, rest_positions, standing_height
from reebkin.mocap.groundtruth import body_parts
from reebkin.synth.body import BodyModel, mesh_edges_closed
from reebkin.synth.builds import (BODIES, CHILD_HEAD_FRACTION, CHILD_HEIGHT, body_motion, reproportion_motion,
                                  triangle_sdf)

VOXEL = 0.015   # coarse, so the tests stay fast


@pytest.fixture(scope="module")
def walk():
    return load_deepmimic("walk")


@pytest.fixture(scope="module")
def models(walk):
    """Body variant -> (its motion, rest positions, roles, model)."""
    out = {}
    for body in BODIES:
        motion = body_motion(walk, body)
        rest = rest_positions(motion.skeleton)
        roles = body_parts(motion.skeleton)
        out[body] = motion, rest, roles, BodyModel(rest, roles, voxel_size=VOXEL, blend=0.015, girth=1.0,
                                                   build=body)
    return out


def _volume(surface):
    v, f = surface.vertices, surface.faces
    return float(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6.0)


def _n_components(faces, n):
    import scipy.sparse
    import scipy.sparse.csgraph

    e = faces[:, [0, 1, 1, 2]].reshape(-1, 2)
    g = scipy.sparse.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    return scipy.sparse.csgraph.connected_components(g, directed=False)[0]


def _at(rest, roles, name):
    return rest[roles[name]]


# -- child -----------------------------------------------------------------------------------

def test_child_height_and_head(models):
    _, rest, roles, model = models["child"]
    height = model.rest_height()
    assert 1.1 <= height <= 1.3
    head = 2.0 * model._radii["torso"]["head"][1]       # chin to head top of the head ellipsoid
    assert head / height == pytest.approx(CHILD_HEAD_FRACTION, rel=0.05)
    adult = models["adult"][3]
    assert 2.0 * adult._radii["torso"]["head"][1] / adult.rest_height() < 0.9 * CHILD_HEAD_FRACTION


def test_child_limbs_are_shorter_relative_to_the_trunk(models):
    def shares(body):
        _, rest, roles, _ = models[body]
        trunk = np.linalg.norm(_at(rest, roles, "neck") - _at(rest, roles, "pelvis"))
        leg = (np.linalg.norm(_at(rest, roles, "l_knee") - _at(rest, roles, "l_hip"))
               + np.linalg.norm(_at(rest, roles, "l_ankle") - _at(rest, roles, "l_knee")))
        arm = (np.linalg.norm(_at(rest, roles, "l_elbow") - _at(rest, roles, "l_shoulder"))
               + np.linalg.norm(_at(rest, roles, "l_wrist") - _at(rest, roles, "l_elbow")))
        return leg / trunk, arm / trunk
    (leg_c, arm_c), (leg_a, arm_a) = shares("child"), shares("adult")
    assert leg_c == pytest.approx(0.86 * leg_a, rel=1e-9)
    assert arm_c == pytest.approx(0.88 * arm_a, rel=1e-9)


def test_child_keeps_the_motion(walk, models):
    child = models["child"][0]
    assert child.skeleton.names == walk.skeleton.names and child.n_frames == walk.n_frames
    np.testing.assert_allclose(local_rotations(child.skeleton, child.rotations),
                               local_rotations(walk.skeleton, walk.rotations), atol=1e-12)
    # Every bone points the same way in every frame; only its length changed.
    par = walk.skeleton.parents[1:]
    bones = [m.positions[:, 1:] - m.positions[:, par] for m in (walk, child)]
    lengths = [np.linalg.norm(b, axis=-1, keepdims=True) for b in bones]
    moving = lengths[0][..., 0] > 1e-6
    np.testing.assert_allclose((bones[1] / np.maximum(lengths[1], 1e-12))[moving],
                               (bones[0] / np.maximum(lengths[0], 1e-12))[moving], atol=1e-9)


@pytest.mark.parametrize("body", ["adult", "child"])
def test_groundtruth_joints_are_inside_the_body(models, body):
    # The evaluated joints are those of the skeleton the body is posed on: all inside its surface
    # (the DeepMimic head top is the top of the head, on the surface).
    motion, _, _, model = models[body]
    keep, _, names = anatomical_joints(motion.skeleton)
    inner = np.array([j for j, n in zip(keep, names) if n != "head"])
    top = keep[list(names).index("head")]
    for f in range(0, motion.n_frames, 4):
        assert model.distance(motion.positions[f], motion.positions[f][inner]).max() < -0.01
        assert model.distance(motion.positions[f], motion.positions[f][[top]])[0] < 1e-6


def test_reproportion_hits_the_height_and_keeps_the_feet_down(walk):
    m = reproportion_motion(walk, height=1.3, head_fraction=0.17, leg_scale=0.8, arm_scale=0.9)
    assert standing_height(m.skeleton) == pytest.approx(1.3, rel=1e-9)
    # The root travel is scaled with the legs, so the lowest toe stays as near the floor as the clip's.
    roles = body_parts(walk.skeleton)
    toes = [roles["l_toe"], roles["r_toe"]]
    ratio = m.positions[:, toes, 1].min() / walk.positions[:, toes, 1].min()
    leg = lambda mo: sum(np.linalg.norm(mo.skeleton.offsets[roles[j]]) for j in ("l_knee", "l_ankle"))  # noqa: E731
    assert ratio == pytest.approx(leg(m) / leg(walk), rel=0.25)


@pytest.mark.parametrize("kwargs", [
    {"height": 0.0, "head_fraction": 0.18, "leg_scale": 1.0, "arm_scale": 1.0},
    {"height": 1.2, "head_fraction": 0.6, "leg_scale": 1.0, "arm_scale": 1.0},
    {"height": 1.2, "head_fraction": 0.18, "leg_scale": -1.0, "arm_scale": 1.0},
])
def test_reproportion_rejects_bad_arguments(walk, kwargs):
    with pytest.raises(ValueError):
        reproportion_motion(walk, **kwargs)


def test_unknown_body_raises(walk):
    with pytest.raises(ValueError, match="adult"):
        body_motion(walk, "giant")
    rest = rest_positions(walk.skeleton)
    with pytest.raises(ValueError, match="loose_top"):
        BodyModel(rest, body_parts(walk.skeleton), voxel_size=0.02, blend=0.01, girth=1.0, build="giant")


# -- builds, clothes, hair -------------------------------------------------------------------

def test_heavy_is_bigger_by_a_known_factor(models):
    adult = _volume(models["adult"][3].pose(models["adult"][1]))
    heavy = _volume(models["heavy"][3].pose(models["heavy"][1]))
    # Limbs x1.3 in radius (x1.69 in volume), torso x1.5-2.4 in cross-section: between the two.
    assert 1.4 < heavy / adult < 2.1


def test_heavy_has_a_belly(models):
    _, rest, roles, heavy = models["heavy"]
    adult = models["adult"][3]
    waist = 0.5 * (_at(rest, roles, "pelvis") + _at(rest, roles, "chest"))
    forward = np.array([1.0, 0.0, 0.0])          # the DeepMimic rest pose faces +x
    probe = [waist + 0.17 * forward]
    assert heavy.distance(rest, probe)[0] < 0 < adult.distance(rest, probe)[0]


def test_dress_joins_the_legs_down_to_the_knees(models):
    _, rest, roles, dress = models["dress"]
    adult = models["adult"][3]
    mid_thigh = 0.25 * (_at(rest, roles, "l_hip") + _at(rest, roles, "l_knee")
                        + _at(rest, roles, "r_hip") + _at(rest, roles, "r_knee"))
    mid_shank = 0.25 * (_at(rest, roles, "l_knee") + _at(rest, roles, "l_ankle")
                        + _at(rest, roles, "r_knee") + _at(rest, roles, "r_ankle"))
    assert dress.distance(rest, [mid_thigh])[0] < 0 < adult.distance(rest, [mid_thigh])[0]
    assert dress.distance(rest, [mid_shank])[0] > 0


def test_dress_hem_follows_the_knees(models):
    motion, _, roles, dress = models["dress"]
    for f in (0, 10, 20):
        p = motion.positions[f]
        between = 0.5 * (p[roles["l_knee"]] + p[roles["r_knee"]]) + [0, 0.05, 0]
        assert dress.distance(p, [between])[0] < 0


def _armpit(rest, roles, adult):
    """Midpoint of the adult's gap between torso and upper arm, a third down the upper arm."""
    shoulder, elbow, chest = (_at(rest, roles, n) for n in ("l_shoulder", "l_elbow", "chest"))
    level = shoulder + 0.35 * (elbow - shoulder)
    lateral = shoulder - _at(rest, roles, "r_shoulder")
    lateral /= np.linalg.norm(lateral)
    start = np.array([chest[0], level[1], chest[2]])
    ts = np.linspace(0.0, float((level - start) @ lateral), 200)
    outside = adult.distance(rest, start + ts[:, None] * lateral) > 0
    assert outside.any(), "the adult body has no armpit gap to fill"
    return start + ts[outside].mean() * lateral


def test_loose_top_fills_the_armpit(models):
    _, rest, roles, top = models["loose_top"]
    adult = models["adult"][3]
    armpit = _armpit(rest, roles, adult)
    assert top.distance(rest, [armpit])[0] < 0 < adult.distance(rest, [armpit])[0]


def test_long_hair_fills_behind_the_neck(models):
    _, rest, roles, hair = models["long_hair"]
    adult = models["adult"][3]
    behind = _at(rest, roles, "neck") + np.array([-0.11, -0.03, 0.0])   # the rest pose faces +x
    assert hair.distance(rest, [behind])[0] < 0 < adult.distance(rest, [behind])[0]


@pytest.mark.parametrize("body", BODIES)
def test_every_body_is_one_closed_surface(models, body):
    motion, _, _, model = models[body]
    for f in (0, 13, 26):
        s = model.pose(motion.positions[f])
        assert mesh_edges_closed(s.faces) and _n_components(s.faces, len(s.vertices)) == 1


@pytest.mark.parametrize("body", ["heavy", "dress", "loose_top", "long_hair"])
def test_variants_keep_the_height_and_the_skeleton(models, body):
    assert models[body][3].rest_height() == pytest.approx(models["adult"][3].rest_height(), abs=2 * VOXEL)
    np.testing.assert_array_equal(models[body][0].positions, models["adult"][0].positions)


# -- the rounded triangle --------------------------------------------------------------------

TRI = np.array([0.0, 0, 0, 1, 0, 0, 0, 1, 0, 0.1])


@pytest.mark.parametrize("point, expected", [
    ((0.2, 0.2, 0.0), -0.1),              # on the face
    ((0.2, 0.2, -0.5), 0.4),              # above the face
    ((0.5, -0.3, 0.0), 0.2),              # beyond edge ab
    ((2.0, 0.0, 0.0), 0.9),               # beyond vertex b
    ((1.0, 1.0, 0.0), np.sqrt(0.5) - 0.1),  # beyond edge bc
])
def test_triangle_sdf_known_distances(point, expected):
    assert float(triangle_sdf(TRI, *point)) == pytest.approx(expected, abs=1e-12)


def test_degenerate_triangle_is_a_capsule():
    segment = np.array([0.0, 0, 0, 1, 0, 0, 2, 0, 0, 0.1])   # collinear: a capsule of radius 0.1
    assert float(triangle_sdf(segment, 1.0, 0.5, 0.0)) == pytest.approx(0.4)
    assert float(triangle_sdf(segment, 3.0, 0.0, 0.0)) == pytest.approx(0.9)


def test_triangle_sdf_broadcasts():
    d = triangle_sdf(TRI, np.zeros((2, 1, 1)), np.zeros((1, 3, 1)), np.linspace(0, 1, 4)[None, None, :])
    assert d.shape == (2, 3, 4)
    np.testing.assert_allclose(d[0, 0], np.linspace(0, 1, 4) - 0.1)


def test_child_height_constant_is_a_child():
    assert 1.1 <= CHILD_HEIGHT <= 1.3
