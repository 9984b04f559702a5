"""Independent per-frame work mapped over forked worker processes.

The per-frame fits of the integration (:mod:`reebkin.kin.chainrefine`,
:mod:`reebkin.kin.shapefit`) do not depend on one another. A job that is
given several threads runs them in that many processes; each worker keeps one
BLAS thread, since the job's threads are the workers, and so does a map run in
the job's own process. The workers are forked,
so a task (the clip's arrays, a lazy sequence of the frames' hulls) is
inherited, not pickled; only each frame's result travels back. The result is
the same for any number of workers.
"""

import multiprocessing

__all__ = ["map_frames"]

# The running map's (function, task): read by the forked workers.
_TASK = None


def _one_blas_thread():
    # A job's BLAS gets the job's threads; each worker already is one of them, and a worker
    # with threads of its own would spin against the others.
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def _in_process(func, task, frames):
    # One BLAS thread here too: a threaded BLAS rounds differently, and a fit with several
    # minima can then reach another, so the result would depend on the workers.
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        return [func(task, f) for f in frames]


def _call(f):
    func, task = _TASK
    return func(task, f)


def map_frames(func, task, frames, *, workers=1):
    """``[func(task, f) for f in frames]``, in `workers` forked processes when above 1.

    Parameters
    ----------
    func : callable
        A module-level function ``func(task, frame)``.
    task : object
        Whatever `func` needs besides the frame: inherited by the workers.
    frames : sequence of int
    workers : int
        Processes at once; 1 (or a single frame): in this process.

    Returns
    -------
    list
        One result per frame, in the order of `frames`.

    Examples
    --------
    >>> def _square(task, f):
    ...     return task * f * f
    >>> map_frames(_square, 2, range(4))
    [0, 2, 8, 18]
    """
    global _TASK
    frames = list(frames)
    if workers <= 1 or len(frames) < 2:
        return _in_process(func, task, frames)
    _TASK = (func, task)
    try:
        with multiprocessing.get_context("fork").Pool(min(workers, len(frames)),
                                                      initializer=_one_blas_thread) as pool:
            return pool.map(_call, frames, chunksize=1)
    finally:
        _TASK = None
