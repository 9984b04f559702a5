"""Tests of reebkin.stages.evaluate: reading an acquired structure."""

import json

import numpy as np
import pandas as pd

from reebkin.stages.evaluate import load_structure


def _write(tmp_path, rows, structure):
    joints, meta = tmp_path / "j.parquet", tmp_path / "s.json"
    pd.DataFrame(rows).to_parquet(joints, index=False)
    meta.write_text(json.dumps(structure))
    return joints, meta


def test_load_structure_groups_rows_by_frame_in_table_order(tmp_path):
    # Frames interleaved and out of order; frame 7 listed by the structure without rows.
    rows = {"frame": [5, 3, 5, 3], "joint": ["b", "a", "a", "b"], "parent": ["a", "", "", "a"],
            "x_mm": [1.0, 2.0, 3.0, 4.0], "y_mm": [0.0] * 4, "z_mm": [0.0] * 4}
    frames, positions, parents, fixed, _ = load_structure(*_write(tmp_path, rows, {"frames": [7]}))
    assert frames.tolist() == [3, 5, 7] and fixed is None
    assert [p[:, 0].tolist() for p in positions] == [[2.0, 4.0], [1.0, 3.0], []]
    assert [p.tolist() for p in parents] == [[-1, 0], [1, -1], []]


def test_load_structure_of_a_fixed_structure(tmp_path):
    rows = {"frame": [1, 0, 1], "joint": ["b", "a", "a"], "x_mm": [1.0, 2.0, 3.0],
            "y_mm": [0.0] * 3, "z_mm": [0.0] * 3}
    structure = {"joints": [{"name": "a", "parent": None}, {"name": "b", "parent": "a"}]}
    frames, _, _, fixed, fixed_parents = load_structure(*_write(tmp_path, rows, structure))
    assert frames.tolist() == [0, 1] and fixed_parents.tolist() == [-1, 0]
    np.testing.assert_array_equal(fixed[:, :, 0], [[2.0, np.nan], [3.0, 1.0]])
