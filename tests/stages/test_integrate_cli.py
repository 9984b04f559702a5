"""Tests of reebkin.stages.integrate: each frame's hull and silhouettes for the volume fit."""

import numpy as np
import pytest

from reebkin.errors import ReebkinError


def _tiny_studio(root):
    """Two cameras, two frames of masks, and hulls (the second frame drops camera 'b')."""
    import json

    import cv2

    from reebkin.atomic import save_npz
    from reebkin.camera import Camera, save_calibration

    cams = [Camera(c, 8, 6, np.array([[5.0, 0, 4], [0, 5.0, 3], [0, 0, 1]]), np.zeros(5),
                   np.eye(3), np.array([0.0, 0, 2])) for c in ("a", "b")]
    save_calibration(root / "calibration.json", cams)
    (root / "dataset.json").write_text(json.dumps({"name": "t", "fps": 10, "frames": [0, 1],
                                                   "cameras": ["a", "b"]}))
    occ = np.zeros((3, 3, 3), bool)
    occ[1, 1, 1] = True
    for f in (0, 1):
        for c in ("a", "b"):
            (root / "sil" / c).mkdir(parents=True, exist_ok=True)
            mask = np.zeros((6, 8), np.uint8)
            mask[2:4, 3:5] = 255
            cv2.imwrite(str(root / "sil" / c / f"{f:06d}.png"), mask)
        dropped = np.array(["b"] if f == 1 else [], dtype=str)
        save_npz(root / f"{f:06d}.hull.npz", occupancy=occ, origin=np.zeros(3),
                 voxel_size=np.float64(0.1), dropped=dropped,
                 dropped_share=np.full(len(dropped), 0.5))


def test_hulls_carry_the_masks_the_hull_used_and_leave_out_dropped_cameras(tmp_path):
    from reebkin.kin.shapefit import FrameShape
    from reebkin.stages.integrate import _Hulls
    from reebkin.studio import load_studio

    _tiny_studio(tmp_path)
    hulls = _Hulls(str(tmp_path / "{frame}.hull.npz"), [0, 1], studio=load_studio(tmp_path),
                   silhouettes=str(tmp_path / "sil" / "{camera}" / "{frame}.png"))
    assert len(hulls) == 2
    first, second = hulls[0], hulls[1]
    assert isinstance(first, FrameShape) and [c.id for c in first.cameras] == ["a", "b"]
    assert all(m is not None and m.shape == (6, 8) for m in first.masks)
    assert second.masks[0] is not None and second.masks[1] is None
    assert first.occupancy.sum() == 1 and first.voxel_size == pytest.approx(0.1)


def test_hulls_read_a_frames_masks_only_when_they_are_used(tmp_path):
    # The link thicknesses read every frame's hull first: the masks wait for the fit.
    from reebkin.stages.integrate import _Hulls
    from reebkin.studio import load_studio

    _tiny_studio(tmp_path)
    hulls = _Hulls(str(tmp_path / "{frame}.hull.npz"), [0, 1], studio=load_studio(tmp_path),
                   silhouettes=str(tmp_path / "sil" / "{camera}" / "{frame}.png"))
    shape = hulls[0]
    (tmp_path / "sil" / "a" / "000000.png").unlink()
    assert len(shape.masks) == 2 and shape.occupancy.sum() == 1
    # Read after the file went: an absent mask is None (read at once, it would be an array).
    assert shape.masks[0] is None and shape.masks[1].shape == (6, 8)


def test_hulls_without_silhouettes_give_the_hull_alone(tmp_path):
    from reebkin.stages.integrate import _Hulls

    _tiny_studio(tmp_path)
    shape = _Hulls(str(tmp_path / "{frame}.hull.npz"), [0])[0]
    assert shape.cameras == () and shape.masks == ()
    with pytest.raises(ReebkinError, match="--hulls"):
        _Hulls(None, [0])
