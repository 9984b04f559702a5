"""Benchmark of the kinematic stages (select, fit, cluster, integrate; Sec 2.3-2.5).

Multiresolution Reeb graphs of a stick human walking along +z over 80 frames
(resampled every frame, 3 mm noise; ``tests/kin/_stickgraph.py``) are run
through model selection and fitting intervals, the deformation of every
interval (Eq 7-9, backward Euler, model update by SIM), clustering and
integration, at Reeb level 3 (~30 nodes) and level 4 (~60 nodes). Reports
medians of wall time per stage, the time spent in SIM and its number of
calls, deformation steps, and the fit quality (distance of each deformed
node to the nearest node of its frame's graph). Printed as a Markdown table;
written to ``benchmarks/out/bench_kin.csv``.

Run: ``nice .venv/bin/python benchmarks/bench_kin.py [--repeats 3] [--frames 80]``
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1] / "tests" / "kin"))

from _stickgraph import walking_graphs  # noqa: E402

from _common import print_markdown, write_csv  # noqa: E402
from reebkin.kin.deform import DeformParams, fit_interval  # noqa: E402
from reebkin.kin.select import SelectParams, centrality, choose_intervals, qualify  # noqa: E402
from reebkin.kin.simcache import SimilarityCache  # noqa: E402
from reebkin.reeb.similarity import GraphMatcher  # noqa: E402


class TimedSim:
    """SIM of reebkin.reeb.similarity, timing every call."""

    def __init__(self):
        self.matcher = GraphMatcher()
        self.seconds = 0.0
        self.calls = 0

    def __call__(self, a, b):
        t = time.perf_counter()
        out = self.matcher.similarity(a, b)
        self.seconds += time.perf_counter() - t
        self.calls += 1
        return out


def run_once(graphs, level):
    """One pass through the four stages; returns timings and quality figures."""
    frames = np.array(sorted(graphs), dtype=np.int64)
    timed = TimedSim()
    sim = SimilarityCache(graphs, sim=timed)
    params = SelectParams(level=level)
    t0 = time.perf_counter()
    quals = [qualify(graphs[int(f)].levels[level], params=params) for f in frames]
    ok = np.array([q.qualifies for q in quals])
    score = np.array([q.score for q in quals])
    cent = centrality(frames, ok if ok.any() else np.ones(len(frames), bool), sim,
                      radius=params.centrality_radius)
    iv = choose_intervals(frames, ok, score, centrality=cent, params=params)
    t_select = time.perf_counter() - t0
    sim_select = timed.seconds
    t0 = time.perf_counter()
    fits = []
    for m, a, b in zip(iv.model_frame, iv.start, iv.stop):
        sel = frames[(frames >= a) & (frames <= b)]
        # Each interval is its own job in the workflow: a fresh SIM cache, as there.
        fits.append(fit_interval(graphs, int(m), sel, level=level, deform_params=DeformParams(),
                                 sim=SimilarityCache(graphs, sim=timed)))
    t_fit = time.perf_counter() - t0
    near = []
    for r in fits:
        for i, f in enumerate(r.frames):
            target = graphs[int(f)].levels[level].centroid
            d = np.linalg.norm(r.positions[i][:, None] - target[None], axis=2).min(axis=1)
            near.append(d)
    near = np.concatenate(near)
    steps = np.concatenate([r.n_iter[r.n_iter > 0] for r in fits])
    row = {"level": level, "nodes": fits[0].positions.shape[1], "frames": len(frames),
           "intervals": len(fits), "select_s": t_select, "fit_s": t_fit,
           "sim_s": timed.seconds, "sim_select_s": sim_select, "sim_fit_s": timed.seconds - sim_select,
           "sim_calls": timed.calls,
           "sim_ms_per_call": 1000 * timed.seconds / max(timed.calls, 1),
           "steps_median": float(np.median(steps)),
           "not_converged": int(sum((~r.converged).sum() for r in fits)),
           "fit_ms_per_frame": 1000 * (t_fit - (timed.seconds - sim_select)) / len(steps),
           "node_to_target_median_mm": 1000 * float(np.median(near)),
           "node_to_target_p95_mm": 1000 * float(np.percentile(near, 95))}
    row.update(_cluster_integrate(fits, frames))
    row["select_fit_s"] = t_select + t_fit
    row["kin_total_s"] = row["select_fit_s"] + row["cluster_s"] + row["integrate_s"]
    row["sim_share_of_select_fit"] = timed.seconds / row["select_fit_s"]
    return row


def _cluster_integrate(fits, frames):
    """Time the cluster and integrate stages on the fits (NaN when they fail on this input)."""
    from reebkin.kin.cluster import piecewise_structure
    from reebkin.kin.integrate import IntegrateParams, integrate_structures

    out = {"cluster_s": float("nan"), "integrate_s": float("nan")}
    t0 = time.perf_counter()
    try:
        structures = [piecewise_structure(r.frames, r.positions, r.edges) for r in fits]
    except Exception as exc:  # the benchmark reports, it does not debug other stages
        out["cluster_error"] = type(exc).__name__
        return out
    out["cluster_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        # The paper's integration: it needs only the fits (method 'chains' also reads the graphs).
        integrate_structures(structures, [(r.frames, r.positions, r.edges) for r in fits], frames,
                             params=IntegrateParams(method="paper"))
    except Exception as exc:
        out["integrate_error"] = type(exc).__name__
        return out
    out["integrate_s"] = time.perf_counter() - t0
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--frames", type=int, default=80)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "out" / "bench_kin.csv")
    args = parser.parse_args()
    graphs = walking_graphs(args.frames, resolution=4)
    rows = []
    for level in (3, 4):
        runs = [run_once(graphs, level) for _ in range(args.repeats)]
        row = {}
        for k in runs[0]:
            vals = [r.get(k) for r in runs]
            row[k] = float(np.median(vals)) if isinstance(vals[0], float) else vals[0]
        rows.append(row)
    keys = sorted({k for r in rows for k in r}, key=lambda k: list(rows[-1]).index(k)
                  if k in rows[-1] else 999)
    print_markdown(rows, keys)
    write_csv(args.out, rows, keys)


if __name__ == "__main__":
    main()
