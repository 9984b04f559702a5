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


def _blas_threads(task, f):
    from threadpoolctl import threadpool_info

    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


@pytest.mark.parametrize("workers", [1, 2])
def test_the_work_has_one_blas_thread_here_or_in_a_worker(workers):
    # A threaded BLAS rounds differently; the fits must not depend on where they ran.
    from threadpoolctl import threadpool_info, threadpool_limits

    if not any(lib["user_api"] == "blas" for lib in threadpool_info()):
        pytest.skip("numpy's BLAS is not visible to threadpoolctl")
    with threadpool_limits(limits=2, user_api="blas"):
        seen = map_frames(_blas_threads, None, range(2), workers=workers)
        after = _blas_threads(None, 0)
    assert all(n == 1 for threads in seen for n in threads)
    # The limit is lifted again once the map returns.
    assert all(n == 2 for n in after)
