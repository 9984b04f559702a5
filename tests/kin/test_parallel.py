"""Tests of reebkin.kin.parallel: per-frame work over forked workers."""

import os

import numpy as np
import pytest

from reebkin.kin.parallel import map_frames


def _frame_sum(task, f):
    arrays, offset = task
    return float(arrays[f].sum()) + offset(f), os.getpid()


@pytest.mark.parametrize("workers", [1, 2, 3])
@pytest.mark.parametrize("frames", [[], [4], [3, 0, 2, 1, 5]])
def test_results_in_frame_order_for_any_workers(workers, frames):
    # The task holds a lambda, which cannot be pickled: the workers inherit it by forking.
    arrays = [np.full(3, k, dtype=np.float64) for k in range(6)]
    out = map_frames(_frame_sum, (arrays, lambda f: 0.5 * f), frames, workers=workers)
    assert [value for value, _ in out] == [3.0 * f + 0.5 * f for f in frames]


def test_several_workers_run_elsewhere_and_one_runs_here():
    here = map_frames(_frame_sum, ([np.zeros(1)] * 4, lambda f: 0.0), range(4), workers=1)
    assert {pid for _, pid in here} == {os.getpid()}
    away = map_frames(_frame_sum, ([np.zeros(1)] * 4, lambda f: 0.0), range(4), workers=2)
    assert os.getpid() not in {pid for _, pid in away}
