"""Tests of reebkin.kin.shapefit: the structure fitted into each frame's volume."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.errors import ReebkinError
from reebkin.kin.leastsquares import compress_residuals
from reebkin.kin.shapefit import (TRACK_EVALUATIONS, TRACK_FRAMES, ShapeFitWeights, VolumeField,
                                  _Articulation, _fit_pose, fit_frame, fit_volumes,
                                  link_radii)

sys.path.insert(0, str(Path(__file__).parent))
from _cameras import look_at  # noqa: E402

VOXEL = 0.01


def _capsule(a, b, radius, shape=(70, 30, 30)):
    """Occupancy of a capsule from `a` to `b` (metres, grid origin 0), and the grid's origin."""
    grid = np.stack(np.meshgrid(*[np.arange(n) * VOXEL for n in shape], indexing="ij"), axis=-1)
    d = b - a
    t = np.clip(((grid - a) @ d) / (d @ d), 0.0, 1.0)
    gap = grid - (a + t[..., None] * d)
    return np.linalg.norm(gap, axis=-1) <= radius, np.zeros(3)


A, B = np.array([0.1, 0.15, 0.15]), np.array([0.6, 0.15, 0.15])
PARENTS = np.array([-1, 0, 1])
LENGTHS = np.array([0.0, 0.25, 0.25])


def _field():
    occ, origin = _capsule(A, B, 0.05)
    return VolumeField(occ, origin, VOXEL)


def test_two_link_arm_started_bent_and_outside_comes_inside():
    field = _field()
    start = np.array([[0.12, 0.15, 0.15], [0.3, 0.15, 0.33], [0.45, 0.15, 0.45]])
    radii = np.array([0.0, 0.04, 0.04])
    out = fit_frame(start, PARENTS, LENGTHS, field, radii, weights=ShapeFitWeights(prior=0.0))
    t = np.linspace(0, 1, 11)[:, None]
    before = np.vstack([start[0] + t * (start[1] - start[0]), start[1] + t * (start[2] - start[1])])
    assert np.max(field(before)[0]) > 0.2
    bones = np.vstack([out[0] + t * (out[1] - out[0]), out[1] + t * (out[2] - out[1])])
    assert np.all(field(bones)[0] < 0.0)
    np.testing.assert_allclose(np.linalg.norm(np.diff(out, axis=0), axis=1), LENGTHS[1:],
                               rtol=0, atol=1e-12)


def test_limb_without_targets_is_still_placed_inside_the_volume():
    # An L-shaped body: a trunk along x and an arm up z; the arm's joints start outside.
    occ_t, _ = _capsule(A, B, 0.05, shape=(70, 30, 60))
    occ_a, _ = _capsule(np.array([0.35, 0.15, 0.15]), np.array([0.35, 0.15, 0.5]), 0.04,
                        shape=(70, 30, 60))
    field = VolumeField(occ_t | occ_a, np.zeros(3), VOXEL)
    parents = np.array([-1, 0, 1, 1, 3, 4])
    lengths = np.array([0.0, 0.25, 0.25, 0.0, 0.17, 0.17])
    # Joints: trunk 0-1-2 (along x), arm root 3 at the trunk's middle, elbow 4, hand 5.
    start = np.array([[0.1, 0.15, 0.15], [0.35, 0.15, 0.15], [0.6, 0.15, 0.15],
                      [0.35, 0.15, 0.15], [0.45, 0.15, 0.29], [0.55, 0.15, 0.43]])
    radii = np.array([0.0, 0.04, 0.04, 0.0, 0.03, 0.03])
    out = fit_frame(start, parents, lengths, field, radii)
    t = np.linspace(0, 1, 11)[:, None]
    arm = np.vstack([out[3] + t * (out[4] - out[3]), out[4] + t * (out[5] - out[4])])
    assert np.all(field(arm)[0] < 0.0)
    # The hand lies in the arm's capsule (radius 4 cm about x = 0.35, y = 0.15), above the trunk.
    assert np.hypot(out[5, 0] - 0.35, out[5, 1] - 0.15) < 0.04 and out[5, 2] > 0.3


def test_link_lengths_and_rigid_pairs_exact():
    field = _field()
    parents = np.array([-1, 0, 0, 1])
    start = np.array([[0.3, 0.15, 0.15], [0.4, 0.15, 0.2], [0.3, 0.25, 0.15], [0.55, 0.15, 0.3]])
    lengths = np.array([0.0, 0.12, 0.1, 0.2])
    pair = float(np.linalg.norm(start[1] - start[2]))
    out = fit_frame(start, parents, lengths, field, np.full(4, 0.03), rigid_pairs=[(1, 2, pair)])
    for j in (1, 2, 3):
        assert abs(np.linalg.norm(out[j] - out[parents[j]]) - lengths[j]) < 1e-12
    assert abs(np.linalg.norm(out[1] - out[2]) - pair) < 1e-9


def test_fit_is_deterministic_and_leaves_its_input():
    field = _field()
    start = np.array([[0.12, 0.15, 0.15], [0.3, 0.15, 0.3], [0.45, 0.15, 0.4]])
    keep = start.copy()
    one = fit_frame(start, PARENTS, LENGTHS, field, np.array([0.0, 0.04, 0.04]))
    two = fit_frame(start, PARENTS, LENGTHS, field, np.array([0.0, 0.04, 0.04]))
    np.testing.assert_array_equal(one, two)
    np.testing.assert_array_equal(start, keep)


def test_articulation_jacobian_matches_finite_differences():
    parents = np.array([-1, 0, 1, 1, 3])
    start = np.array([[0, 0, 0], [0.2, 0.1, 0], [0.3, 0.3, 0.1], [0.1, 0.2, 0.3], [0.0, 0.4, 0.2]])
    lengths = np.r_[0.0, np.linalg.norm(start[1:] - start[parents[1:]], axis=1)]
    art = _Articulation(start, parents, lengths, [])
    rng = np.random.default_rng(0)
    params = 0.4 * rng.standard_normal(art.size)
    x, glob = art.joints(params)
    jac = art.jacobian(params, x, glob)
    num = np.zeros_like(jac)
    for k in range(art.size):
        e = np.zeros(art.size)
        e[k] = 1e-6
        num[:, k] = (art.joints(params + e)[0] - art.joints(params - e)[0]).ravel() / 2e-6
    np.testing.assert_allclose(jac, num, atol=1e-6)


def test_link_radii_of_a_capsule():
    occ, origin = _capsule(A, B, 0.05)
    x = np.array([[[0.15, 0.15, 0.15], [0.35, 0.15, 0.15], [0.55, 0.15, 0.15]]])
    radii = link_radii(x, PARENTS, [(occ, origin, VOXEL)])
    assert radii[0] == 0.0
    np.testing.assert_allclose(radii[1:], 0.05, atol=0.011)


def test_fit_volumes_single_frame_and_lengths():
    occ, origin = _capsule(A, B, 0.05)
    start = np.array([[[0.12, 0.15, 0.15], [0.3, 0.15, 0.3], [0.45, 0.15, 0.4]]])
    out, radii = fit_volumes(start, PARENTS, LENGTHS, [(occ, origin, VOXEL)])
    assert out.shape == (1, 3, 3) and radii.shape == (3,)
    np.testing.assert_allclose(np.linalg.norm(np.diff(out[0], axis=0), axis=1), LENGTHS[1:],
                               atol=1e-12)


@pytest.mark.parametrize("occupancy", [np.zeros((5, 5, 5), bool), np.zeros((5, 5), bool)])
def test_empty_or_flat_hull_is_a_one_line_error(occupancy):
    with pytest.raises(ReebkinError, match="no occupied voxel") as err:
        VolumeField(occupancy, np.zeros(3), VOXEL)
    assert "\n" not in str(err.value)


def test_fit_volumes_rejects_mismatched_inputs():
    occ, origin = _capsule(A, B, 0.05)
    start = np.zeros((2, 3, 3))
    with pytest.raises(ValueError, match="volume"):
        fit_volumes(start, PARENTS, LENGTHS, [(occ, origin, VOXEL)])
    with pytest.raises(ValueError, match="positions"):
        fit_volumes(np.zeros((1, 2, 3)), PARENTS, LENGTHS, [(occ, origin, VOXEL)])


def _look_at(eye, centre, size=120, focal=150.0, cid="c"):
    return look_at(eye, centre, size=size, focal=focal, cid=cid)


def _silhouettes(occupancy, cameras):
    """Masks of an occupancy grid (origin 0, VOXEL) seen by `cameras`: its voxels projected."""
    import cv2

    from reebkin.camera import project

    pts = np.argwhere(occupancy) * VOXEL
    masks = []
    for cam in cameras:
        uv, _ = project(cam, pts)
        mask = np.zeros((cam.height, cam.width), np.uint8)
        px = np.rint(uv).astype(int)
        ok = (px[:, 0] >= 0) & (px[:, 0] < cam.width) & (px[:, 1] >= 0) & (px[:, 1] < cam.height)
        mask[px[ok, 1], px[ok, 0]] = 255
        masks.append(cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8)))
    return masks


CENTRE = np.array([0.35, 0.15, 0.15])
EYES = [CENTRE + [0, 0, 2.0], CENTRE + [0, 2.0, 0.3], CENTRE + [1.2, 0.6, 1.4]]


def _bones(x, pairs=((0, 1), (1, 2))):
    t = np.linspace(0, 1, 11)[:, None]
    return np.vstack([x[a] + t * (x[b] - x[a]) for a, b in pairs])


def test_silhouettes_alone_bring_a_bent_arm_back_inside_every_view():
    from reebkin.kin.silhouettefield import SilhouetteField

    occ, origin = _capsule(A, B, 0.05)
    cams = [_look_at(e, CENTRE, cid=f"c{k}") for k, e in enumerate(EYES)]
    views = SilhouetteField(cams, _silhouettes(occ, cams))
    start = np.array([[0.12, 0.15, 0.15], [0.3, 0.15, 0.33], [0.45, 0.15, 0.45]])
    assert np.max(views(_bones(start))[0]) > 0.1
    # The hull term off: the cameras alone must say where the arm belongs.
    out = fit_frame(start, PARENTS, LENGTHS, VolumeField(occ, origin, VOXEL),
                    np.array([0.0, 0.04, 0.04]), silhouettes=views,
                    weights=ShapeFitWeights(inside=0.0))
    # Within the plausibility criterion's 20 mm of every silhouette (a few pixels here).
    assert np.max(views(_bones(out))[0]) < 0.02
    np.testing.assert_allclose(np.linalg.norm(np.diff(out, axis=0), axis=1), LENGTHS[1:],
                               atol=1e-12)


@pytest.mark.parametrize("on_axis", [False, True])
def test_a_pose_consistent_with_the_data_is_left_where_it_is(on_axis):
    # Do no harm: bones inside the hull (deep enough) and every silhouette, and, with the
    # coverage term, every voxel within a bone's thickness of it: nothing moves.
    from reebkin.kin.silhouettefield import SilhouetteField

    occ, origin = _capsule(A, B, 0.05)
    cams = [_look_at(e, CENTRE, cid=f"c{k}") for k, e in enumerate(EYES)]
    views = SilhouetteField(cams, _silhouettes(occ, cams))
    if on_axis:
        start, radii, weights = np.array([A, 0.5 * (A + B), B]), np.array([0.0, 0.05, 0.05]), None
    else:
        # Off the axis, thin bones leave voxels unexplained: only inside and silhouettes apply.
        start = np.array([[0.12, 0.16, 0.15], [0.37, 0.14, 0.16], [0.62, 0.15, 0.14]])
        start[2] = start[1] + 0.25 * (start[2] - start[1]) / np.linalg.norm(start[2] - start[1])
        radii, weights = np.array([0.0, 0.02, 0.02]), ShapeFitWeights(coverage=0.0)
    out = fit_frame(start, PARENTS, LENGTHS, VolumeField(occ, origin, VOXEL), radii,
                    silhouettes=views, weights=weights)
    np.testing.assert_allclose(out, start, atol=2e-3)


def test_fit_volumes_reads_silhouettes_of_a_frame_shape():
    from reebkin.kin.shapefit import FrameShape

    occ, origin = _capsule(A, B, 0.05)
    cams = tuple(_look_at(e, CENTRE, cid=f"c{k}") for k, e in enumerate(EYES))
    shape = FrameShape(occupancy=occ, origin=origin, voxel_size=VOXEL, cameras=cams,
                       masks=tuple(_silhouettes(occ, cams)))
    start = np.array([[[0.12, 0.15, 0.15], [0.3, 0.15, 0.33], [0.45, 0.15, 0.45]]])
    both, _ = fit_volumes(start, PARENTS, LENGTHS, [shape], radii=np.array([0.0, 0.04, 0.04]))
    field = VolumeField(occ, origin, VOXEL)
    assert np.max(field(_bones(start[0]))[0]) > 0.1
    # Back inside the hull to its resolution (a voxel) and within 20 mm of every silhouette.
    assert np.max(field(_bones(both[0]))[0]) < VOXEL
    from reebkin.kin.silhouettefield import SilhouetteField

    assert np.max(SilhouetteField(cams, shape.masks)(_bones(both[0]))[0]) < 0.02


@pytest.mark.parametrize("r", [0.0, 1e-9, -0.004, 0.03, -0.2, 1.5])
def test_soft_l1_residual_squares_to_the_loss_and_its_jacobian_matches(r):
    from reebkin.kin.leastsquares import soft_l1 as _soft_l1
    from reebkin.kin.leastsquares import soft_l1_jacobian as _soft_l1_jacobian
    f = 0.03
    out = _soft_l1(np.array([r]), f)[0]
    assert out * out == pytest.approx(2 * f * f * (np.sqrt(1 + (r / f) ** 2) - 1), abs=1e-15)
    assert np.sign(out) == np.sign(r)
    h = 1e-7
    numeric = (_soft_l1(np.array([r + h]), f)[0] - _soft_l1(np.array([r - h]), f)[0]) / (2 * h)
    gain = _soft_l1_jacobian(np.array([r]), np.ones((1, 1)), f)[0, 0]
    assert gain == pytest.approx(numeric, rel=1e-4, abs=1e-6)


def test_fit_volumes_in_parallel_equals_one_process():
    # The frames are independent: forked workers give the single process's answer exactly.
    occ, origin = _capsule(A, B, 0.05)
    start = np.array([[[0.12, 0.15, 0.15], [0.37, 0.15, 0.15], [0.55, 0.15, 0.27]]] * 3)
    start[1, 2, 1] += 0.02
    args = (start, PARENTS, LENGTHS, [(occ, origin, VOXEL)] * 3)
    one, r1 = fit_volumes(*args, radii=np.array([0.0, 0.02, 0.02]))
    two, r2 = fit_volumes(*args, radii=np.array([0.0, 0.02, 0.02]), workers=2)
    np.testing.assert_array_equal(one, two)
    # The end joint, which started 0.07 m above the capsule, is pulled to within a voxel of it.
    assert np.all(VolumeField(occ, origin, VOXEL)(two[:, 2])[0] < VOXEL)


def _glued_arm(turns_deg):
    """An arm glued along a trunk: hull, tree, radii, the hand's true place, and one start per turn.

    The forearm of each start is turned `turn` degrees into the trunk from the arm's own volume.
    """
    shape = (75, 40, 30)
    trunk, _ = _capsule(A, B, 0.05, shape=shape)
    arm, _ = _capsule(np.array([0.6, 0.24, 0.15]), np.array([0.26, 0.24, 0.15]), 0.035,
                      shape=shape)
    parents = np.array([-1, 0, 1, 2, 3, 4])
    lengths = np.array([0.0, 0.25, 0.25, 0.09, 0.17, 0.17])
    radii = np.array([0.0, 0.05, 0.05, 0.035, 0.035, 0.035])
    elbow = np.array([0.43, 0.24, 0.15])
    starts = []
    for turn in np.radians(turns_deg):
        starts.append([A, 0.5 * (A + B), B, [0.6, 0.24, 0.15], elbow,
                       elbow + 0.17 * np.array([-np.cos(turn), -np.sin(turn), 0.0])])
    return trunk | arm, parents, lengths, radii, np.array([0.26, 0.24, 0.15]), np.array(starts)


@pytest.mark.parametrize("turn_deg", [25, 35])
def test_coverage_straightens_a_forearm_turned_into_the_torso(turn_deg):
    # An arm glued along a trunk: a forearm turned into the trunk is inside the hull, so only
    # the coverage term (the arm's own voxels left unexplained) says where it belongs.
    occ, parents, lengths, radii, hand, starts = _glued_arm([turn_deg])
    field, start = VolumeField(occ, np.zeros(3), VOXEL), starts[0]
    # Inside the hull to its resolution (the crease where the arm meets the trunk aside).
    assert np.all(field(_bones(start[3:]))[0] < VOXEL)
    kept = fit_frame(start, parents, lengths, field, radii,
                     weights=ShapeFitWeights(coverage=0.0))
    covered = fit_frame(start, parents, lengths, field, radii)
    assert np.linalg.norm(kept[5] - hand) > 0.08
    assert np.linalg.norm(covered[5] - hand) < 0.025
    # The trunk, whose voxels are explained, stays where it was.
    np.testing.assert_allclose(covered[:3], start[:3], atol=0.01)


def test_tracked_start_keeps_the_forearm_the_previous_frame_placed():
    # Frame 0's forearm starts 35 degrees off and the fit straightens it; frame 1's starts 90
    # degrees off, too far for the fit from there. Started from frame 0's fit it stays straight.
    occ, parents, lengths, radii, hand, starts = _glued_arm([35, 90])
    clip = [(occ, np.zeros(3), VOXEL)] * 2
    own, _ = fit_volumes(starts, parents, lengths, clip, radii=radii, starts="prior")
    tracked, _ = fit_volumes(starts, parents, lengths, clip, radii=radii, starts="track")
    assert np.linalg.norm(own[0, 5] - hand) < 0.025
    assert np.linalg.norm(own[1, 5] - hand) > 0.15
    np.testing.assert_array_equal(tracked[0], own[0])
    assert np.linalg.norm(tracked[1, 5] - hand) < 0.04


def test_tracked_fit_keeps_the_lower_cost_of_its_two_starts():
    occ, parents, lengths, radii, _, starts = _glued_arm([35, 90, 60])
    field = VolumeField(occ, np.zeros(3), VOXEL)
    tracked, _ = fit_volumes(starts, parents, lengths, [(occ, np.zeros(3), VOXEL)] * 3,
                             radii=radii, starts="track")
    prev = tracked[0]
    for f in (1, 2):
        fits = [_fit_pose(starts[f], parents, lengths, field, radii, rigid_pairs=(),
                          weights=None, coverage=None, silhouettes=None, init=init,
                          evaluations=TRACK_EVALUATIONS)
                for init in (None, prev + (starts[f, 0] - starts[f - 1, 0]))]
        best = min(fits, key=lambda fit: fit[1])[0]
        np.testing.assert_allclose(tracked[f], best, atol=1e-12)
        prev = tracked[f]


def test_runs_of_tracked_frames_do_not_depend_on_the_workers():
    # Longer than a run: the run's first frame has its own start only, and forked workers
    # give the single process's answer exactly.
    n = TRACK_FRAMES + 2
    occ, parents, lengths, radii, _, starts = _glued_arm(np.linspace(35, 90, n))
    clip = [(occ, np.zeros(3), VOXEL)] * n
    one, _ = fit_volumes(starts, parents, lengths, clip, radii=radii, starts="track")
    two, _ = fit_volumes(starts, parents, lengths, clip, radii=radii, starts="track", workers=2)
    np.testing.assert_array_equal(one, two)
    field = VolumeField(occ, np.zeros(3), VOXEL)
    for f in (0, TRACK_FRAMES):
        own, _ = _fit_pose(starts[f], parents, lengths, field, radii, rigid_pairs=(),
                           weights=None, coverage=None, silhouettes=None, init=None,
                           evaluations=2 * TRACK_EVALUATIONS)
        np.testing.assert_allclose(one[f], own, atol=1e-12)


def test_fit_volumes_rejects_an_unknown_start():
    occ, origin = _capsule(A, B, 0.05)
    start = np.array([[[0.12, 0.15, 0.15], [0.37, 0.15, 0.15], [0.55, 0.15, 0.15]]])
    with pytest.raises(ValueError, match="'track', 'prior'"):
        fit_volumes(start, PARENTS, LENGTHS, [(occ, origin, VOXEL)], starts="previous")


@pytest.mark.parametrize("rows", [0, 1, 5, 6, 7, 40])
def test_compressed_residuals_keep_the_least_squares_model(rows):
    rng = np.random.default_rng(rows)
    jac, res = rng.normal(size=(rows, 6)), rng.normal(size=rows)
    kept = (jac.copy(), res.copy())
    rc, jc = compress_residuals(res, jac)
    assert rc.shape == (7,) and jc.shape == (7, 6)
    np.testing.assert_allclose(jc.T @ jc, jac.T @ jac, atol=1e-12)
    np.testing.assert_allclose(jc.T @ rc, jac.T @ res, atol=1e-12)
    assert rc @ rc == pytest.approx(res @ res, abs=1e-12)
    np.testing.assert_array_equal(jac, kept[0])
    np.testing.assert_array_equal(res, kept[1])


def test_a_solve_on_compressed_residuals_takes_the_full_solve_steps():
    # A sum of two decaying exponentials sampled at 200 times: a smooth problem whose
    # trust-region path is the same whichever residuals the solver sees.
    from scipy.optimize import least_squares

    t = np.linspace(0.0, 4.0, 200)
    truth = np.array([2.0, 1.3, 0.5, 0.2])
    y = truth[0] * np.exp(-truth[1] * t) + truth[2] * np.exp(-truth[3] * t)

    def res(p):
        return p[0] * np.exp(-p[1] * t) + p[2] * np.exp(-p[3] * t) - y

    def jac(p):
        e1, e2 = np.exp(-p[1] * t), np.exp(-p[3] * t)
        return np.stack([e1, -p[0] * t * e1, e2, -p[2] * t * e2], axis=1)

    x0 = np.array([1.0, 1.0, 1.0, 0.1])
    full = least_squares(res, x0, jac=jac, method="trf", x_scale="jac")
    small = least_squares(lambda p: compress_residuals(res(p), jac(p))[0], x0,
                          jac=lambda p: compress_residuals(res(p), jac(p))[1],
                          method="trf", x_scale="jac")
    assert small.nfev == full.nfev and small.njev == full.njev
    np.testing.assert_allclose(small.x, full.x, rtol=1e-8)
    assert small.cost == pytest.approx(full.cost, abs=1e-14)
    np.testing.assert_allclose(small.x, truth, rtol=1e-5)
