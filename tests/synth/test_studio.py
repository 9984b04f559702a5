import numpy as np
import pytest

from reebkin.camera import camera_center, load_calibration, project, save_calibration
from reebkin.errors import ReebkinError
from reebkin.synth.studio import fit_focal, look_at, make_studio, ring_positions

LO, HI = np.array([-1.8, 0.0, -0.6]), np.array([1.8, 1.9, 0.6])


@pytest.fixture(scope="module")
def cams():
    return make_studio(LO, HI, n_cameras=15, heights=(0.5, 1.5, 2.5), radius=4.5, width=640, height=480,
                       fov_deg=None, margin=0.08, k1=0.0)


def _corners():
    return np.array([[x, y, z] for x in (LO[0], HI[0]) for y in (LO[1], HI[1]) for z in (LO[2], HI[2])])


def test_volume_centre_projects_to_image_centre(cams):
    centre = 0.5 * (LO + HI)
    for c in cams:
        uv, z = project(c, centre[None])
        assert z[0] > 0
        np.testing.assert_allclose(uv[0], [(c.width - 1) / 2, (c.height - 1) / 2], atol=1e-6)


def test_whole_volume_in_every_view_with_margin(cams):
    for c in cams:
        uv, z = project(c, _corners())
        assert np.all(z > 0)
        half = np.array([c.width, c.height]) / 2
        off = np.abs(uv - (np.array([c.width, c.height]) - 1) / 2)
        assert np.all(off <= half * (1 - 0.08) + 1e-6)
        assert np.any(np.isclose(off, half * (1 - 0.08), atol=1e-6))   # the fit is tight on one corner


def test_point_behind_camera_is_not_in_the_image(cams):
    centre = 0.5 * (LO + HI)
    for c in cams:
        behind = camera_center(c) + (camera_center(c) - centre)
        uv, z = project(c, behind[None])
        assert z[0] < 0 and np.all(np.isnan(uv))


def test_ring_layout(cams):
    centres = np.array([camera_center(c) for c in cams])
    assert len(cams) == 15 and len({c.id for c in cams}) == 15
    heights, counts = np.unique(np.round(centres[:, 1], 6), return_counts=True)
    np.testing.assert_allclose(heights, [0.5, 1.5, 2.5])
    assert counts.tolist() == [5, 5, 5]
    np.testing.assert_allclose(np.hypot(centres[:, 0], centres[:, 2]), 4.5)
    az = np.round(np.degrees(np.arctan2(centres[:, 2], centres[:, 0])) % 360, 3)
    assert len(np.unique(az)) == 15          # staggered: no two cameras on one vertical


def test_rotations_are_proper(cams):
    for c in cams:
        np.testing.assert_allclose(c.R @ c.R.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(c.R) == pytest.approx(1.0)
        assert c.R[1] @ [0, 1, 0] < 0        # image y points down


def test_look_at_keeps_target_on_axis():
    R, t = look_at(np.array([3.0, 2.0, 1.0]), np.array([0.0, 1.0, 0.0]))
    x = R @ np.array([0.0, 1.0, 0.0]) + t
    assert x[0] == pytest.approx(0.0, abs=1e-12) and x[1] == pytest.approx(0.0, abs=1e-12) and x[2] > 0
    with pytest.raises(ValueError, match="vertical"):
        look_at(np.array([0.0, 3.0, 0.0]), np.zeros(3))


def test_fit_focal_known_answer():
    assert fit_focal(np.eye(3), np.array([0, 0, 4.0]), 200, 100, np.array([[1.0, 1.0, 0.0]]),
                     margin=0.0) == pytest.approx(200.0)
    with pytest.raises(ValueError, match="behind"):
        fit_focal(np.eye(3), np.zeros(3), 10, 10, np.array([[0, 0, -1.0]]), margin=0.0)


@pytest.mark.parametrize("n, per", [(1, [1]), (4, [2, 1, 1]), (15, [5, 5, 5])])
def test_ring_split(n, per):
    p = ring_positions(n, heights=(0.5, 1.5, 2.5), radius=3.0, centre=np.zeros(3))
    _, counts = np.unique(p[:, 1], return_counts=True)
    assert counts.tolist() == per


def test_radius_inside_volume_is_a_user_error():
    with pytest.raises(ReebkinError, match="ring_radius"):
        make_studio(LO, HI, n_cameras=3, heights=(1.5,), radius=1.5, width=64, height=48,
                    fov_deg=None, margin=0.1, k1=0.0)


def test_fixed_fov_too_narrow_is_a_user_error():
    with pytest.raises(ReebkinError, match="fov_deg"):
        make_studio(LO, HI, n_cameras=3, heights=(1.5,), radius=4.5, width=64, height=48,
                    fov_deg=10.0, margin=0.1, k1=0.0)


def test_distortion_and_calibration_round_trip(tmp_path):
    cams = make_studio(LO, HI, n_cameras=2, heights=(1.5,), radius=4.5, width=64, height=48,
                       fov_deg=None, margin=0.1, k1=-0.05)
    save_calibration(tmp_path / "calibration.json", cams)
    back = load_calibration(tmp_path / "calibration.json")
    assert [c.id for c in back] == ["c00", "c01"]
    for a, b in zip(cams, back):
        np.testing.assert_allclose(a.K, b.K)
        np.testing.assert_allclose(b.dist, [-0.05, 0, 0, 0, 0])
        np.testing.assert_allclose(a.R, b.R)
