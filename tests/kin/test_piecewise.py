"""Tests of reebkin.kin.piecewise: the piecewise structure and its kin.json (Sec 2.5)."""

import sys
from pathlib import Path

import numpy as np
import pytest

from reebkin.errors import ReebkinError
from reebkin.kin.cluster import piecewise_structure
from reebkin.kin.piecewise import load_structure, save_structure

sys.path.insert(0, str(Path(__file__).parent))

from _walker import walker  # noqa: E402


def test_deterministic_input_unchanged_and_json_round_trip(tmp_path):
    frames, positions, edges, _ = walker()
    before = positions.copy()
    a = piecewise_structure(frames, positions, edges)
    b = piecewise_structure(frames, positions, edges)
    np.testing.assert_array_equal(positions, before)
    np.testing.assert_array_equal(a.joint_positions, b.joint_positions)
    save_structure(tmp_path / "k.kin.json", a)
    c = load_structure(tmp_path / "k.kin.json")
    assert c.joint_names == a.joint_names
    np.testing.assert_allclose(c.joint_positions, a.joint_positions, atol=1e-8)
    np.testing.assert_array_equal(c.joint_parents, a.joint_parents)


def test_load_bad_file_raises(tmp_path):
    (tmp_path / "bad.kin.json").write_text("{}")
    with pytest.raises(ReebkinError, match="bad.kin.json"):
        load_structure(tmp_path / "bad.kin.json")

