"""A camera whose silhouette disagrees with the others is dropped for the frame (hull.consistency)."""

import dataclasses
import logging

import cv2
import numpy as np
import pytest

from _sphere_studio import SPHERE_CENTRE
from reebkin.errors import ReebkinError
from reebkin.hull import (INCONSISTENT_SHARE, HullCarver, HullParams, load_dropped, load_hull, most_inconsistent,
                          removed_shares, save_hull)

BOUNDS = tuple(SPHERE_CENTRE - 0.4) + tuple(SPHERE_CENTRE + 0.4)
PARAMS = HullParams(voxel_mm=20.0, bounds=BOUNDS)
BAD = "c03"


def _shifted(mask):
    # By more than the disc's diameter (72 px): the moved disc sees none of the sphere.
    return np.roll(mask, 100, axis=1)


def _half(mask):
    out = mask.copy()
    rows = np.flatnonzero(mask.any(axis=1))
    out[: (rows[0] + rows[-1]) // 2] = 0
    return out


def _slid(mask):
    """Moved by 40 px, half its diameter: it still overlaps the sphere's image."""
    return np.roll(mask, 40, axis=1)


def _empty(mask):
    return np.zeros_like(mask)


def _notch(mask, radius=8):
    """A limb-sized bite (8 px, about 7 cm at 2.5 m) out of the disc's edge: real, consistent-ish noise."""
    out = mask.copy()
    rows, cols = np.nonzero(mask)
    cv2.circle(out, (int(cols.max()), int(rows.mean())), radius, 0, -1)
    return out


def _others_hull(cams, masks, skip):
    """The hull of the cameras not in `skip`, on the same grid, without any check."""
    keep = [c for c in cams if c.id not in skip]
    params = dataclasses.replace(PARAMS, inconsistent_camera="keep")
    return HullCarver(keep, params=params).carve({c.id: masks[c.id] for c in keep})


def _same(a, b):
    return (a.occupancy.shape == b.occupancy.shape and np.array_equal(a.occupancy, b.occupancy)
            and np.allclose(a.origin, b.origin))


@pytest.fixture(scope="module")
def carver(sphere_studio):
    return HullCarver(sphere_studio[0], params=PARAMS)


@pytest.mark.parametrize("method", ["octree", "dense"])
def test_clean_masks_drop_nothing(sphere_studio, carver, method):
    cams, masks = sphere_studio
    hull = carver.carve(masks, frame=0, method=method)
    assert hull.dropped == () and hull.dropped_share == ()
    assert _same(hull, _others_hull(cams, masks, ()))


def test_clean_distorted_masks_drop_nothing(distorted_studio):
    cams, masks = distorted_studio
    assert HullCarver(cams, params=PARAMS).carve(masks).dropped == ()


@pytest.mark.parametrize("wrong", [_shifted, _half, _empty], ids=["shifted", "half", "empty"])
@pytest.mark.parametrize("method", ["octree", "dense"])
def test_wrong_mask_is_dropped_and_hull_is_the_others(sphere_studio, carver, wrong, method, caplog):
    cams, masks = sphere_studio
    bad = dict(masks, **{BAD: wrong(masks[BAD])})
    with caplog.at_level(logging.WARNING, logger="reebkin.hull.carve"):
        hull = carver.carve(bad, frame=12, method=method)
    assert hull.dropped == (BAD,)
    assert hull.dropped_share[0] > INCONSISTENT_SHARE
    # Exactly the strict hull of the other seven, not a tolerant one.
    assert _same(hull, _others_hull(cams, masks, {BAD}))
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "frame 12" in warnings[0] and f"'{BAD}'" in warnings[0]


def test_octree_and_dense_shares_agree(sphere_studio, carver):
    cams, masks = sphere_studio
    bad = dict(masks, **{BAD: _half(masks[BAD])})
    a, b = carver.carve(bad, method="octree"), carver.carve(bad, method="dense")
    assert a.dropped == b.dropped and a.dropped_share == b.dropped_share


def test_two_wrong_masks_are_both_dropped(sphere_studio, carver):
    # Each is caught alone (two masks that each empty the hull hide each other from a
    # leave-one-out test: see test_two_emptying_masks_blame_no_one).
    cams, masks = sphere_studio
    bad = dict(masks, c03=_half(masks["c03"]), c06=_slid(masks["c06"]))
    hull = carver.carve(bad, frame=5)
    assert sorted(hull.dropped) == ["c03", "c06"]
    assert _same(hull, _others_hull(cams, masks, {"c03", "c06"}))


def test_limb_sized_notch_is_kept(sphere_studio, carver):
    cams, masks = sphere_studio
    notched = dict(masks, **{BAD: _notch(masks[BAD])})
    hull = carver.carve(notched, frame=2)
    assert hull.dropped == ()
    # The notch is real evidence: the hull is the strict one of all eight, smaller than without it.
    assert _same(hull, _others_hull(cams, notched, ()))
    assert hull.occupancy.sum() < carver.carve(masks).occupancy.sum()


def test_keep_policy_carves_with_the_wrong_mask(sphere_studio):
    cams, masks = sphere_studio
    bad = dict(masks, **{BAD: _half(masks[BAD])})
    keep = HullCarver(cams, params=dataclasses.replace(PARAMS, inconsistent_camera="keep"))
    hull = keep.carve(bad)
    assert hull.dropped == ()
    assert _same(hull, _others_hull(cams, bad, ()))


def test_empty_hull_error_names_the_camera(sphere_studio):
    cams, masks = sphere_studio
    bad = dict(masks, **{BAD: _shifted(masks[BAD])})
    keep = HullCarver(cams, params=dataclasses.replace(PARAMS, inconsistent_camera="keep"))
    with pytest.raises(ReebkinError) as err:
        keep.carve(bad, frame=9)
    message = str(err.value)
    assert "frame 9: the visual hull is empty" in message and f"camera '{BAD}' alone empties" in message
    assert "\n" not in message


@pytest.mark.parametrize("min_cameras, n_bad", [(8, 1), (7, 2)])
def test_too_few_cameras_left_is_a_one_line_error(sphere_studio, min_cameras, n_bad):
    cams, masks = sphere_studio
    bad = dict(masks, c03=_half(masks["c03"]))
    if n_bad == 2:
        bad["c06"] = _slid(masks["c06"])
    carver = HullCarver(cams, params=dataclasses.replace(PARAMS, min_cameras=min_cameras))
    with pytest.raises(ReebkinError, match=rf"^frame 4: camera 'c0[36]' silhouette disagrees .* leaves "
                                           rf"{min_cameras - 1} camera\(s\), fewer than {min_cameras}") as err:
        carver.carve(bad, frame=4)
    assert "\n" not in str(err.value) and "hull.min_cameras" in str(err.value)


def test_two_emptying_masks_blame_no_one(sphere_studio, carver):
    cams, masks = sphere_studio
    bad = dict(masks, c03=_shifted(masks["c03"]), c06=_empty(masks["c06"]))
    with pytest.raises(ReebkinError, match="frame 1: the visual hull is empty.*no single camera is to blame"):
        carver.carve(bad, frame=1)


def test_deterministic_and_inputs_unchanged(sphere_studio, carver):
    cams, masks = sphere_studio
    bad = dict(masks, **{BAD: _half(masks[BAD])})
    before = {k: v.copy() for k, v in bad.items()}
    a, b = carver.carve(bad), carver.carve(bad)
    assert a.dropped == b.dropped and a.dropped_share == b.dropped_share
    np.testing.assert_array_equal(a.occupancy, b.occupancy)
    for key in bad:
        np.testing.assert_array_equal(bad[key], before[key])


def test_dropped_cameras_round_trip(tmp_path, sphere_studio, carver):
    cams, masks = sphere_studio
    hull = carver.carve(dict(masks, **{BAD: _empty(masks[BAD])}))
    save_hull(tmp_path / "h.npz", hull)
    back = load_hull(tmp_path / "h.npz")
    assert back.dropped == (BAD,) and back.dropped_share == hull.dropped_share
    assert load_dropped(tmp_path / "h.npz") == ((BAD,), hull.dropped_share)
    clean = carver.carve(masks)
    save_hull(tmp_path / "c.npz", clean)
    assert load_dropped(tmp_path / "c.npz") == ((), ())
    # A hull file written before drops were recorded.
    np.savez(tmp_path / "old.npz", occupancy=clean.occupancy, origin=clean.origin, voxel_size=0.02)
    assert load_dropped(tmp_path / "old.npz") == ((), ()) and load_hull(tmp_path / "old.npz").dropped == ()
    with pytest.raises(ReebkinError, match="not found"):
        load_dropped(tmp_path / "none.npz")


def test_bad_policy_is_a_config_error():
    with pytest.raises(ReebkinError, match="hull.inconsistent_camera.*drop"):
        HullParams(inconsistent_camera="ignore")


@pytest.mark.parametrize("kept, removed, expected", [
    (0, [], []),                             # no camera
    (50, [0], [0.0]),                        # single camera, nothing removed
    (0, [0, 0], [0.0, 0.0]),                 # both hulls empty
    (0, [7, 0], [1.0, 0.0]),                 # one camera empties the others' hull
    (300, [100, 300], [0.25, 0.5]),
])
def test_removed_shares(kept, removed, expected):
    np.testing.assert_allclose(removed_shares(kept, np.array(removed, np.int64)), expected)


@pytest.mark.parametrize("kept, removed, expected", [
    (0, [], -1),                             # no camera
    (100, [0, 0, 100], -1),                  # exactly the threshold over the median is kept
    (100, [0, 0, 101], 2),
    (0, [5, 0, 0], 0),                       # one camera empties the hull
    (0, [5, 5, 0, 0, 0], 0),                 # ties: the first
    (100, [100, 100, 100], -1),              # all cameras loose alike (few cameras, uniform noise)
    (300, [100, 300], -1),                   # a pair: the median is their mean
])
def test_most_inconsistent(kept, removed, expected):
    assert most_inconsistent(kept, np.array(removed, np.int64), threshold=0.5)[0] == expected


def test_cli_hull_records_the_dropped_camera(tmp_path, sphere_studio, caplog):
    import json

    from reebkin.camera import save_calibration
    from reebkin.cli import main

    cams, masks = sphere_studio
    save_calibration(tmp_path / "ds" / "calibration.json", cams)
    # A dataset directory of the legacy layout: its masks come from --silhouettes.
    (tmp_path / "ds" / "dataset.json").write_text(json.dumps(
        {"fps": 25, "frames": [0, 1], "cameras": [c.id for c in cams]}))
    for frame in (0, 1):
        for cam in cams:
            path = tmp_path / "sil" / cam.id / f"{frame:06d}.png"
            path.parent.mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(path), _shifted(masks[cam.id]) if (frame, cam.id) == (1, BAD) else masks[cam.id])
    out = str(tmp_path / "hull" / "{frame}.hull.npz")
    with caplog.at_level(logging.WARNING):
        assert main(["hull", "--dataset", str(tmp_path / "ds"), "--silhouettes",
                     str(tmp_path / "sil" / "{camera}" / "{frame}.png"), "--frames", "0-1",
                     "--params", json.dumps({"voxel_mm": 20.0, "bounds": list(BOUNDS)}), "--output", out]) == 0
    assert load_dropped(out.format(frame="000000")) == ((), ())
    assert load_dropped(out.format(frame="000001"))[0] == (BAD,)
    assert any("frame 1" in r.getMessage() and BAD in r.getMessage() for r in caplog.records
               if r.levelno == logging.WARNING)
