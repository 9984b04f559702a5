"""Tests of reebkin.stages.integrate: reading each frame's surface mesh for the surface arms."""

import numpy as np
import pytest

from reebkin.errors import ReebkinError
from reebkin.mesh import write_ply
from reebkin.stages.integrate import _surfaces


def test_surfaces_read_each_frame_from_the_pattern(tmp_path):
    tet = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], dtype=np.int64)
    for f in (3, 4):
        write_ply(tmp_path / f"{f:06d}.mesh.ply", tet + f, faces)
    got = _surfaces(str(tmp_path / "{frame}.mesh.ply"), [3, 4])
    assert len(got) == 2
    for f, v in zip((3, 4), got):
        assert v.dtype == np.float64
        np.testing.assert_allclose(v, tet + f)


def test_surfaces_need_a_pattern_and_name_a_missing_mesh(tmp_path):
    with pytest.raises(ReebkinError, match="--meshes"):
        _surfaces(None, [0])
    with pytest.raises(ReebkinError, match="000007.mesh.ply") as info:
        _surfaces(str(tmp_path / "{frame}.mesh.ply"), [7])
    assert "\n" not in str(info.value)
