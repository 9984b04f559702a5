"""A studio's per-frame inputs read into the internal frame: masks, volumes, meshes, voxelisation."""

import cv2
import numpy as np
import pytest
import yaml

from reebkin.errors import ReebkinError
from reebkin.studio import Axes, load_studio, read_mask, read_mesh, read_volume, voxelise_mesh

AXES = Axes(up="z", unit=0.01)


def _studio(tmp_path, **inputs):
    doc = {"fps": 25, "frames": [7, 9], "cameras": ["a"], "up": AXES.up, "unit": AXES.unit, **inputs}
    if "silhouettes" in inputs:
        doc["calibration"] = {"format": "pmatrix", "path": "{camera}.txt"}
    (tmp_path / "dataset.yaml").write_text(yaml.safe_dump(doc))
    return load_studio(tmp_path)


def test_masks_are_zero_or_255(tmp_path):
    s = _studio(tmp_path, silhouettes="m/{frame}.png")
    (tmp_path / "m").mkdir()
    colour = np.zeros((4, 5, 3), np.uint8)
    colour[1, 2] = (0, 0, 1)
    cv2.imwrite(str(tmp_path / "m" / "7.png"), colour)
    mask = read_mask(s, "a", 7)
    assert mask.dtype == np.uint8 and mask.shape == (4, 5) and mask.sum() == 255 and mask[1, 2] == 255
    assert read_mask(s, "a", 9) is None


def _sphere(shape=(12, 10, 14), centre=(5.0, 4.0, 7.0), radius=3.5):
    idx = np.indices(shape).reshape(3, -1).T
    return (np.linalg.norm(idx - centre, axis=1) <= radius).reshape(shape)


@pytest.mark.parametrize("suffix", [".npz", ".mat"])
def test_volume_in_studio_units_comes_in_as_metres_y_up(tmp_path, suffix):
    s = _studio(tmp_path, volumes="v/{frame:03d}" + suffix)
    (tmp_path / "v").mkdir()
    occ, origin, voxel = _sphere(), np.array([10.0, -20.0, 0.0]), 2.0          # centimetres, Z up
    arrays = {"occupancy": occ.astype(np.uint8), "origin": origin, "voxel_size": voxel}
    if suffix == ".mat":
        from scipy.io import savemat
        savemat(str(tmp_path / "v" / f"009{suffix}"), arrays)
    else:
        np.savez(tmp_path / "v" / f"009{suffix}", **arrays)
    got, got_origin, got_voxel = read_volume(s, 9)
    assert got_voxel == pytest.approx(0.02) and got.sum() == occ.sum()
    want = AXES.to_internal(origin + voxel * np.argwhere(occ))
    have = got_origin + got_voxel * np.argwhere(got)
    order = lambda a: a[np.lexsort(np.round(a, 9).T)]  # noqa: E731
    np.testing.assert_allclose(order(have), order(want), atol=1e-12)
    # The studio's z (up) is the internal y.
    assert have[:, 1].min() == pytest.approx(0.01 * (origin[2] + voxel * np.argwhere(occ)[:, 2].min()))


def test_volume_mistakes(tmp_path):
    s = _studio(tmp_path, volumes="v/{frame}.npz")
    with pytest.raises(ReebkinError, match="frame 7 volume not found"):
        read_volume(s, 7)
    (tmp_path / "v").mkdir()
    np.savez(tmp_path / "v" / "7.npz", occupancy=np.ones((2, 2, 2)))
    with pytest.raises(ReebkinError, match=r"lacks \['origin', 'voxel_size'\]"):
        read_volume(s, 7)
    np.savez(tmp_path / "v" / "7.npz", occupancy=np.ones((2, 2)), origin=np.zeros(3), voxel_size=1.0)
    with pytest.raises(ReebkinError, match="needs a 3-D occupancy"):
        read_volume(s, 7)


@pytest.mark.parametrize("suffix", [".ply", ".obj"])
def test_mesh_in_studio_units_comes_in_as_metres_y_up(tmp_path, suffix):
    import open3d as o3d

    s = _studio(tmp_path, meshes="{frame:04d}" + suffix)
    sphere = o3d.geometry.TriangleMesh.create_sphere(radius=30.0, resolution=8)      # centimetres
    sphere.translate((0.0, 0.0, 100.0))
    assert o3d.io.write_triangle_mesh(str(tmp_path / f"0007{suffix}"), sphere)
    vertices, faces = read_mesh(s, 7)
    assert faces.dtype == np.int64 and len(faces) == len(sphere.triangles)
    assert len(vertices) == len(sphere.vertices)                     # OBJ's per-face copies merged
    np.testing.assert_allclose(vertices.mean(axis=0), [0.0, 1.0, 0.0], atol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(vertices - [0, 1, 0], axis=1), 0.3, atol=1e-4)


def test_voxelised_sphere_has_the_sphere_volume():
    import open3d as o3d

    sphere = o3d.geometry.TriangleMesh.create_sphere(radius=0.3, resolution=40)
    occ, origin = voxelise_mesh(np.asarray(sphere.vertices), np.asarray(sphere.triangles), 0.02)
    volume = occ.sum() * 0.02 ** 3
    assert volume == pytest.approx(4 / 3 * np.pi * 0.3 ** 3, rel=0.05)
    assert not occ[0].any() and not occ[-1].any() and not occ[:, :, 0].any()      # padded
    centre = origin + 0.02 * np.argwhere(occ).mean(axis=0)
    np.testing.assert_allclose(centre, 0.0, atol=0.011)
