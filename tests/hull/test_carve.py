import dataclasses
import json
import logging

import cv2
import numpy as np
import pytest

from _sphere_studio import SPHERE_CENTRE, SPHERE_RADIUS, look_at, sphere_cameras, sphere_mask
from reebkin.camera import save_calibration
from reebkin.cli import main
from reebkin.errors import ReebkinError
from reebkin.hull import HullCarver, HullParams, VisualHull, carve, common_view_bounds, load_hull, save_hull
from reebkin.params import dataclass_schema, from_mapping

LO = SPHERE_CENTRE - 0.4
BOUNDS = tuple(LO) + tuple(SPHERE_CENTRE + 0.4)
PARAMS = HullParams(voxel_mm=10.0, bounds=BOUNDS)
SPHERE_VOLUME = 4.0 / 3.0 * np.pi * SPHERE_RADIUS ** 3
# The visual hull of a sphere is the intersection of 8 viewing cones, a strict
# superset of the sphere: measured +2.8% with these 8 views at 1 cm voxels;
# voxel centres on a 1 cm grid add about +-1%.
VOLUME_LOW, VOLUME_HIGH = 0.99, 1.06
# One pixel at 2.5 m with f = 300 is 8 mm: centres deeper than this inside the
# sphere must be kept whatever the pixel rounding.
CONTAIN_MARGIN = 0.015


def _voxel_set(hull):
    """World voxel indices relative to BOUNDS, to compare hulls with different crops."""
    offset = np.round((hull.origin - LO) / hull.voxel_size - 0.5).astype(int)
    return set(map(tuple, np.argwhere(hull.occupancy) + offset))


def _iou(a, b):
    sa, sb = _voxel_set(a), _voxel_set(b)
    return len(sa & sb) / len(sa | sb)


def _inner_centres_kept(hull, margin=CONTAIN_MARGIN):
    idx = np.stack(np.meshgrid(*[np.arange(n) for n in hull.occupancy.shape], indexing="ij"), -1)
    centres = hull.origin + hull.voxel_size * idx
    inner = np.linalg.norm(centres - SPHERE_CENTRE, axis=-1) < SPHERE_RADIUS - margin
    return bool(hull.occupancy[inner].all()) and inner.any()


@pytest.fixture(scope="module")
def sphere_hull(sphere_studio):
    cams, masks = sphere_studio
    return HullCarver(cams, params=PARAMS).carve(masks, frame=0)


def test_sphere_volume_and_containment(sphere_hull):
    assert VOLUME_LOW < sphere_hull.volume / SPHERE_VOLUME < VOLUME_HIGH
    assert _inner_centres_kept(sphere_hull)
    assert sphere_hull.occupancy.dtype == bool and sphere_hull.origin.dtype == np.float64
    # Cropped with one empty voxel on every side.
    occ = sphere_hull.occupancy
    assert not (occ[0].any() or occ[-1].any() or occ[:, 0].any() or occ[:, -1].any()
                or occ[:, :, 0].any() or occ[:, :, -1].any())


def test_hull_is_centred_on_sphere(sphere_hull):
    idx = np.argwhere(sphere_hull.occupancy)
    centroid = sphere_hull.origin + sphere_hull.voxel_size * idx.mean(axis=0)
    np.testing.assert_allclose(centroid, SPHERE_CENTRE, atol=0.01)


@pytest.mark.parametrize("levels", [0, 1, 2, 3, 4])
@pytest.mark.parametrize("k", [0, 1])
def test_octree_equals_dense(sphere_studio, levels, k):
    cams, masks = sphere_studio
    carver = HullCarver(cams, params=dataclasses.replace(PARAMS, coarse_levels=levels, max_rejections=k,
                                                         voxel_mm=17.0))
    octree = carver.carve(masks, method="octree")
    dense = carver.carve(masks, method="dense")
    np.testing.assert_array_equal(octree.occupancy, dense.occupancy)
    np.testing.assert_array_equal(octree.origin, dense.origin)


def test_octree_equals_dense_with_distortion(distorted_studio):
    cams, masks = distorted_studio
    carver = HullCarver(cams, params=PARAMS)
    np.testing.assert_array_equal(carver.carve(masks).occupancy, carver.carve(masks, method="dense").occupancy)


def test_one_bad_camera_tolerated_with_k1(sphere_studio):
    cams, masks = sphere_studio
    holed = dict(masks)
    holed["c03"] = cv2.circle(masks["c03"].copy(), (cams[3].width // 2, cams[3].height // 2), 15, 0, -1)
    strict = HullCarver(cams, params=PARAMS).carve(holed)
    assert not _inner_centres_kept(strict)      # the hole bores a tunnel through the sphere
    robust = HullCarver(cams, params=dataclasses.replace(PARAMS, max_rejections=1)).carve(holed)
    assert _inner_centres_kept(robust)
    assert VOLUME_LOW < robust.volume / SPHERE_VOLUME < 1.25


def test_distortion_honoured(distorted_studio):
    cams, masks = distorted_studio
    plain = sphere_cameras(distance=1.6)
    reference = HullCarver(plain, params=PARAMS).carve({c.id: sphere_mask(c) for c in plain})
    honoured = HullCarver(cams, params=PARAMS).carve(masks)
    ignored = HullCarver(plain, params=PARAMS).carve(masks)
    assert _iou(honoured, reference) > 0.97
    assert abs(honoured.volume / reference.volume - 1) < 0.01
    # Sanity of the test itself: ignoring the distortion visibly shrinks the hull.
    assert ignored.volume / reference.volume < 0.98


def test_common_view_contains_sphere():
    cams = sphere_cameras()
    b = common_view_bounds(cams)
    assert np.all(b[:3] <= SPHERE_CENTRE - SPHERE_RADIUS) and np.all(b[3:] >= SPHERE_CENTRE + SPHERE_RADIUS)
    carver = HullCarver(cams, params=HullParams(voxel_mm=30.0))
    assert carver.bounds[1] >= 0.0 - 1e-9          # searched from the floor up
    hull = carver.carve({c.id: sphere_mask(c) for c in cams})
    assert VOLUME_LOW < hull.volume / SPHERE_VOLUME < 1.2


def test_deterministic_and_inputs_unchanged(sphere_studio):
    cams, masks = sphere_studio
    before = {k: v.copy() for k, v in masks.items()}
    a = carve(cams, masks, params=PARAMS)
    b = carve(cams, masks, params=PARAMS)
    np.testing.assert_array_equal(a.occupancy, b.occupancy)
    for key in masks:
        np.testing.assert_array_equal(masks[key], before[key])


def test_bool_masks_accepted(sphere_studio, sphere_hull):
    cams, masks = sphere_studio
    hull = carve(cams, {k: v > 0 for k, v in masks.items()}, params=PARAMS)
    np.testing.assert_array_equal(hull.occupancy, sphere_hull.occupancy)


def test_save_load_round_trip(tmp_path, sphere_hull):
    save_hull(tmp_path / "h.npz", sphere_hull)
    back = load_hull(tmp_path / "h.npz")
    np.testing.assert_array_equal(back.occupancy, sphere_hull.occupancy)
    np.testing.assert_array_equal(back.origin, sphere_hull.origin)
    assert back.voxel_size == sphere_hull.voxel_size
    with np.load(tmp_path / "h.npz") as data:
        assert data["occupancy"].dtype == bool and data["origin"].shape == (3,)
        assert data["voxel_size"].shape == () and data["voxel_size"].dtype == np.float64


# ---- bad inputs -------------------------------------------------------------

@pytest.mark.parametrize("problem", ["missing", "empty"])
def test_missing_or_empty_silhouette_error(sphere_studio, problem):
    cams, masks = sphere_studio
    bad = dict(masks)
    if problem == "missing":
        del bad["c05"]
    else:
        bad["c05"] = np.zeros_like(masks["c05"])
    with pytest.raises(ReebkinError, match=rf"frame 7: camera 'c05' silhouette is {problem}"):
        carve(cams, bad, params=PARAMS, frame=7)


def test_skip_camera_policy(sphere_studio, caplog):
    cams, masks = sphere_studio
    bad = dict(masks)
    bad["c05"] = None
    params = dataclasses.replace(PARAMS, missing_silhouette="skip_camera")
    with caplog.at_level(logging.WARNING):
        hull = carve(cams, bad, params=params, frame=3)
    assert "c05" in caplog.text
    assert _inner_centres_kept(hull)
    assert hull.volume / SPHERE_VOLUME > VOLUME_LOW


def test_wrong_mask_size(sphere_studio):
    cams, masks = sphere_studio
    bad = dict(masks, c02=np.zeros((10, 10), np.uint8))
    with pytest.raises(ReebkinError, match="frame 1: camera 'c02'"):
        carve(cams, bad, params=PARAMS, frame=1)


def test_camera_that_does_not_see_volume(sphere_studio):
    cams, _ = sphere_studio
    away = look_at("cx", SPHERE_CENTRE + [3.0, 0, 0], SPHERE_CENTRE + [6.0, 0, 0])
    with pytest.raises(ReebkinError, match="camera 'cx' does not see"):
        HullCarver(list(cams) + [away], params=PARAMS)


def test_empty_hull(sphere_studio):
    cams, masks = sphere_studio
    bad = {k: np.roll(v, 100 * (i % 2), axis=1) for i, (k, v) in enumerate(masks.items())}
    with pytest.raises(ReebkinError, match="frame 4: the visual hull is empty.*max_rejections"):
        carve(cams, bad, params=PARAMS, frame=4)


def test_too_many_rejections(sphere_studio):
    cams, masks = sphere_studio
    with pytest.raises(ReebkinError, match="max_rejections 8"):
        carve(cams, masks, params=dataclasses.replace(PARAMS, max_rejections=8))


def test_unknown_method(sphere_studio):
    cams, masks = sphere_studio
    with pytest.raises(ValueError, match="octree"):
        carve(cams, masks, params=PARAMS, method="voxels")


@pytest.mark.parametrize("bounds", [(0, 0, 0, 1, 1), (0, 0, 0, 1, -1, 1), (0, 0, 0, 1, float("nan"), 1)])
def test_bad_bounds(bounds):
    with pytest.raises(ReebkinError, match="hull.bounds"):
        HullParams(bounds=bounds)


def test_params_from_config_and_schema():
    p = from_mapping(HullParams, {"bounds": [0, 0, 0, 1, 1, 1], "max_rejections": 1}, where="config key 'hull'")
    assert p.bounds == (0.0, 0.0, 0.0, 1.0, 1.0, 1.0) and p.voxel_mm == 17.0
    schema = dataclass_schema(HullParams)
    assert schema["properties"]["bounds"]["type"] == ["array", "null"]
    with pytest.raises(ReebkinError, match="unknown key"):
        from_mapping(HullParams, {"voxel": 3}, where="config key 'hull'")


def test_load_hull_errors(tmp_path):
    with pytest.raises(ReebkinError, match="not found"):
        load_hull(tmp_path / "none.npz")
    np.savez(tmp_path / "bad.npz", occupancy=np.zeros((2, 2, 2), bool))
    with pytest.raises(ReebkinError, match="not a hull file"):
        load_hull(tmp_path / "bad.npz")


# ---- the CLI stage ------------------------------------------------------------

def _studio_dir(tmp_path, sphere_studio, *, drop=None):
    cams, masks = sphere_studio
    save_calibration(tmp_path / "ds" / "calibration.json", cams)
    (tmp_path / "ds" / "dataset.json").write_text(json.dumps(
        {"fps": 30, "frames": [0, 1], "cameras": [c.id for c in cams]}))
    for frame in (0, 1):
        for cam in cams:
            if (frame, cam.id) == drop:
                continue
            path = tmp_path / "sil" / cam.id / f"{frame:06d}.png"
            path.parent.mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(path), masks[cam.id])
    return tmp_path / "ds", str(tmp_path / "sil" / "{camera}" / "{frame}.png")


def test_cli_hull(tmp_path, sphere_studio, sphere_hull):
    ds, pattern = _studio_dir(tmp_path, sphere_studio)
    out = str(tmp_path / "hull" / "{frame}.hull.npz")
    params = json.dumps({"voxel_mm": 10.0, "bounds": list(BOUNDS)})
    assert main(["hull", "--dataset", str(ds), "--silhouettes", pattern, "--frames", "0-1",
                 "--params", params, "--output", out]) == 0
    for frame in (0, 1):
        hull = load_hull(out.format(frame=f"{frame:06d}"))
        np.testing.assert_array_equal(hull.occupancy, sphere_hull.occupancy)


def test_cli_hull_missing_file(tmp_path, sphere_studio, capsys):
    ds, pattern = _studio_dir(tmp_path, sphere_studio, drop=(1, "c04"))
    out = str(tmp_path / "hull" / "{frame}.hull.npz")
    params = json.dumps({"voxel_mm": 20.0, "bounds": list(BOUNDS)})
    assert main(["hull", "--dataset", str(ds), "--silhouettes", pattern, "--frames", "0-1",
                 "--params", params, "--output", out]) == 2
    err = capsys.readouterr().err
    assert "frame 1" in err and "'c04'" in err and "\n" not in err.strip()



@pytest.mark.parametrize("chosen, other", [("dense", "_carve_octree"), ("octree", "_carve_dense")])
def test_carver_follows_its_params_method(sphere_studio, monkeypatch, chosen, other):
    cams, masks = sphere_studio
    carver = HullCarver(cams, params=dataclasses.replace(PARAMS, voxel_mm=17.0, method=chosen))
    expected = carver.carve(masks, method=chosen).occupancy

    def refuse(*args, **kwargs):
        raise AssertionError(f"{other} ran although params.method is {chosen!r}")

    monkeypatch.setattr(HullCarver, other, refuse)
    np.testing.assert_array_equal(carver.carve(masks).occupancy, expected)
