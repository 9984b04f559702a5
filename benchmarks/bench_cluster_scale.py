"""Cost per frame and per job of every rule, and what a large capture or a sweep takes on a cluster.

Reads the Snakemake benchmark files (``results/benchmarks/``) of finished runs, one working
directory each (the default run and the tiny test run give two job sizes), and fits each rule's
CPU seconds and peak memory per job as ``base + per_frame * frames``, where ``frames`` is what the
job touches: a chunk's frames for hull, mesh and reeb, an interval's for fit, cluster and
segments, one for a picture, the dataset's for the rest (silhouettes: per camera). CPU time, not
wall time: it does not stretch on a shared machine. These are the figures behind ``JOB_SIZES`` in
``workflow/rules/common.smk``.

With ``--slurm-dir`` (a working directory run through ``--executor slurm``), the cost of a
cluster job itself is measured too: the jobs' elapsed time in ``sacct`` less the time their rules
spent inside (Snakemake starting in the job, building its DAG, checking files), per job.

Then the model is run forward for a capture of ``--frames`` frames and ``--cameras`` cameras
(default 10,000 and 15) and for a sweep of ``--points`` runs of the default config (default 100):
each rule's jobs (``frames_per_job``, interval size and overlap from the config defaults; the
group sizes of ``workflow/profiles/slurm``) with their modelled CPU time plus the per-job cost,
scheduled greedily on N single-core slots, stage after stage (a stage starts when the stages it
reads are done, which is how the workflow's gathers behave). It prints total CPU hours, cluster
jobs, the critical path and the wall time on each N of ``--cores``.

Usage: ``python benchmarks/bench_cluster_scale.py [WORKDIR ...] [--slurm-dir DIR] [--frames 10000]
[--cameras 15] [--points 100] [--cores 16,64,256,1024]``. WORKDIR defaults to the checkout.
Writes ``benchmarks/out/bench_cluster_scale.csv`` (one row per rule).
"""

import argparse
import csv
import heapq
import json
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import yaml

from _common import print_markdown, write_csv

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).parent / "out" / "bench_cluster_scale.csv"
PROFILE = ROOT / "workflow" / "profiles" / "slurm" / "config.yaml"
# Benchmark directory -> (rule, what one job touches, the group it belongs to on the cluster).
STAGES = {
    "synth": ("synth", "dataset", None),
    "silhouettes": ("silhouettes", "camera", "cameras"),
    "hull": ("hull", "chunk", "frames"),
    "mesh": ("mesh", "chunk", "frames"),
    "reeb": ("reeb", "chunk", "frames"),
    "select": ("select", "dataset", None),
    "fit": ("fit", "interval", "intervals"),
    "kin": ("cluster", "interval", "intervals"),
    "segments": ("segments", "interval", "intervals"),
    "integrate": ("integrate", "dataset", None),
    "baselines": ("baseline", "dataset", None),
    "eval": ("evaluate", "dataset", "evaluation"),
    "figures": ("figures", "dataset", None),
    "pictures": ("picture", "frame", "pictures"),
}
LOCAL = ("tables", "indices", "sweeps")
_CHUNK = re.compile(r"^(\d{6})-(\d{6})$")
_SUBMITTED = re.compile(r"has been submitted with SLURM jobid (\d+)")


def _dataset_frames(work, dataset):
    for base in (work / "resources" / "datasets" / dataset, ):
        path = base / "dataset.json"
        if path.exists():
            return len(json.loads(path.read_text())["frames"])
    raise SystemExit(f"{work}: no resources/datasets/{dataset}/dataset.json; run the workflow there first")


def _interval_frames(work, dataset, interval):
    table = work / "results" / "select" / dataset / "intervals.tsv"
    with open(table) as fh:
        for row in csv.DictReader(fh, delimiter="\t"):
            if int(row["interval"]) == int(interval):
                return int(row["stop"]) - int(row["start"]) + 1
    raise SystemExit(f"{table}: no interval {interval}")


def read_jobs(work):
    """One dict per benchmarked job of a run: stage, rule, frames, cpu_s, wall_s, rss_mb."""
    root = work / "results" / "benchmarks"
    if not root.is_dir():
        raise SystemExit(f"{work}: no results/benchmarks/; run the workflow there first")
    jobs = []
    for path in sorted(root.rglob("*.tsv")):
        parts = path.relative_to(root).parts
        stage = parts[0]
        if stage in LOCAL or stage not in STAGES:
            continue
        rule, scope, _ = STAGES[stage]
        dataset = parts[1] if len(parts) == 3 else Path(parts[1]).stem
        name = Path(parts[-1]).stem
        if stage == "baselines" and name == "kimimaro_budget":
            rule = "baseline_budget"
        if scope == "chunk":
            lo, hi = (int(x) for x in _CHUNK.match(name).groups())
            frames = hi - lo + 1
        elif scope == "interval":
            frames = _interval_frames(work, dataset, name)
        elif scope == "frame":
            frames = 1
        else:
            frames = _dataset_frames(work, dataset)
        bench = next(csv.DictReader(open(path), delimiter="\t"))
        jobs.append({"stage": stage, "rule": rule, "frames": frames, "cpu_s": float(bench["cpu_time"]),
                     "wall_s": float(bench["s"]), "rss_mb": float(bench["max_rss"])})
    return jobs


def _fit(frames, values):
    """(base, per frame) of values ~ base + per_frame * frames, base >= 0."""
    frames, values = np.asarray(frames, float), np.asarray(values, float)
    if len(set(frames)) >= 2:
        slope, base = np.polyfit(frames, values, 1)
        if base >= 0 and slope >= 0:
            return float(base), float(slope)
    # One job size, or a fit through negative values: the cost is all per frame.
    return 0.0, float(values.sum() / max(frames.sum(), 1.0))


def rule_costs(jobs):
    """Per rule: jobs, frames per job, fitted CPU s (base, per frame) and memory (base, per frame)."""
    rows = []
    for rule in dict.fromkeys(j["rule"] for j in jobs):
        mine = [j for j in jobs if j["rule"] == rule]
        frames = [j["frames"] for j in mine]
        cpu_base, cpu_frame = _fit(frames, [j["cpu_s"] for j in mine])
        mem_base, mem_frame = _fit(frames, [j["rss_mb"] for j in mine])
        rows.append({"rule": rule, "jobs": len(mine), "frames_per_job": "/".join(str(f) for f in sorted(set(frames))),
                     "cpu_s_per_job": cpu_base, "cpu_s_per_frame": cpu_frame,
                     "cpu_s_median": float(np.median([j["cpu_s"] for j in mine])),
                     "rss_mb_max": max(j["rss_mb"] for j in mine), "rss_mb_per_frame": mem_frame})
    return rows


def _elapsed_s(text):
    """Seconds of a sacct Elapsed field, [D-]HH:MM:SS."""
    days, _, clock = text.rpartition("-")
    h, m, s = (int(x) for x in clock.split(":"))
    return (int(days) if days else 0) * 86400 + h * 3600 + m * 60 + s


def slurm_overhead(work):
    """(cluster jobs, median elapsed s, mean overhead s per job) of the last SLURM run in `work`."""
    logs = sorted((work / ".snakemake" / "log").glob("*.snakemake.log"))
    ids = sorted({m for log in logs[-1:] for m in _SUBMITTED.findall(log.read_text())})
    if not ids:
        raise SystemExit(f"{work}: the last Snakemake log submitted no SLURM job")
    fields = ["-X", "-n", "-P", "-o", "JobID,Elapsed,State", "-j", ",".join(ids)]
    res = subprocess.run(["sacct", *fields], capture_output=True, text=True)
    if res.returncode:
        # No accounting database: the job completion log has the same fields.
        res = subprocess.run(["sacct", "--completion", *fields], capture_output=True, text=True, check=True)
    elapsed = [_elapsed_s(line.split("|")[1]) for line in res.stdout.splitlines() if line.strip()]
    inside = sum(j["wall_s"] for j in read_jobs(work))
    return len(elapsed), float(np.median(elapsed)), max(0.0, (sum(elapsed) - inside) / len(elapsed))


def _group_sizes():
    profile = yaml.safe_load(PROFILE.read_text())
    return {k: int(v) for k, v in (item.split("=") for item in profile.get("group-components", []))}


def plan(*, frames, cameras, frames_per_job, interval_size, overlap, synth, evaluated):
    """The stages of one run: [(stage, [(rule, frames) per rule job ...], group, stages it reads)].

    A synthetic dataset is synthesised first; one with ground truth is evaluated (the baselines,
    the evaluation of every method and the figures).
    """
    n_chunks = math.ceil(frames / frames_per_job)
    n_intervals = max(1, math.ceil((frames - overlap) / (interval_size - overlap)))
    chunk = [min(frames_per_job, frames)] * n_chunks
    stages = [("synth", [("synth", frames)] if synth else [], None, []),
              ("silhouettes", [("silhouettes", frames)] * cameras, "cameras", ["synth"]),
              ("frames", [(r, f) for f in chunk for r in ("hull", "mesh", "reeb")], "frames", ["silhouettes"]),
              ("select", [("select", frames)], None, ["frames"]),
              ("intervals", [(r, interval_size) for _ in range(n_intervals) for r in ("fit", "cluster", "segments")],
               "intervals", ["select"]),
              ("integrate", [("integrate", frames)], None, ["intervals"]),
              ("baseline", [("baseline", frames)] * 2, None, ["frames"]),
              ("baseline_budget", [("baseline_budget", frames)], None, ["baseline"]),
              ("evaluate", [("evaluate", frames)] * 4, "evaluation", ["integrate", "baseline_budget"]),
              ("figures", [("figures", frames)], None, ["evaluate"]),
              ("pictures", [("picture", 1)] * 3, "pictures", ["frames"])]
    evaluation = {"baseline", "baseline_budget", "evaluate", "figures"}
    return [s for s in stages if evaluated or s[0] not in evaluation]


def _job_cost(costs, rule, frames):
    c = costs[rule]
    return c["cpu_s_per_job"] + c["cpu_s_per_frame"] * frames


def cluster_jobs(stage_jobs, group, groups):
    """The rule jobs of a stage bundled as the profile bundles them: [[(rule, frames), ...] per cluster job]."""
    if group == "frames":
        return [stage_jobs[i:i + 3] for i in range(0, len(stage_jobs), 3)]
    if group == "intervals":
        return [stage_jobs[i:i + 3] for i in range(0, len(stage_jobs), 3)]
    size = groups.get(group, 1) if group else 1
    return [stage_jobs[i:i + size] for i in range(0, len(stage_jobs), size)]


def simulate(stages, costs, overhead, cores):
    """(CPU s, cluster jobs, critical path s, wall s on `cores` slots) of a list of runs' stages.

    Each cluster job takes one slot for the per-job overhead plus its rule jobs one after the
    other (a group of independent jobs, as the cameras, runs them side by side on as many slots in
    a real cluster; one slot per job is the conservative reading). A stage's jobs start when the
    stages it reads are finished.
    """
    groups = _group_sizes()
    done_at, cpu, n_jobs, path = {}, 0.0, 0, {}
    slots = [0.0] * cores
    heapq.heapify(slots)
    for run, run_stages in enumerate(stages):
        for name, jobs, group, reads in run_stages:
            ready = max([done_at.get((run, r), 0.0) for r in reads], default=0.0)
            finish = ready
            longest = 0.0
            for bundle in cluster_jobs(jobs, group, groups):
                length = overhead + sum(_job_cost(costs, r, f) for r, f in bundle)
                cpu += length
                n_jobs += 1
                longest = max(longest, length)
                start = max(heapq.heappop(slots), ready)
                heapq.heappush(slots, start + length)
                finish = max(finish, start + length)
            done_at[(run, name)] = finish
            path[(run, name)] = max([path.get((run, r), 0.0) for r in reads], default=0.0) + (longest if jobs else 0.0)
    return cpu, n_jobs, max(path.values()), max(done_at.values())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("workdirs", nargs="*", type=Path, default=[ROOT])
    parser.add_argument("--slurm-dir", type=Path, help="a working directory run through --executor slurm")
    parser.add_argument("--overhead", type=float, help="per-job cost of a cluster job, s (else measured or 10)")
    parser.add_argument("--frames", type=int, default=10_000)
    parser.add_argument("--cameras", type=int, default=15)
    parser.add_argument("--points", type=int, default=100)
    parser.add_argument("--sweep-frames", type=int, default=80, help="frames of one sweep point (the default run)")
    parser.add_argument("--cores", default="16,64,256,1024")
    args = parser.parse_args()

    jobs = [j for work in args.workdirs for j in read_jobs(work.resolve())]
    rows = rule_costs(jobs)
    print(f"Cost per job and per frame (CPU s, fitted over {len(jobs)} jobs of {len(args.workdirs)} runs):\n")
    print_markdown(rows, ["rule", "jobs", "frames_per_job", "cpu_s_per_job", "cpu_s_per_frame", "cpu_s_median",
                          "rss_mb_max", "rss_mb_per_frame"])
    write_csv(OUT, rows, list(rows[0]))

    overhead = args.overhead
    if args.slurm_dir is not None:
        n, median, overhead_measured = slurm_overhead(args.slurm_dir.resolve())
        print(f"\nSLURM run {args.slurm_dir}: {n} cluster jobs, median elapsed {median:.1f} s, "
              f"{overhead_measured:.1f} s per job outside the rules")
        overhead = overhead if overhead is not None else overhead_measured
    overhead = 10.0 if overhead is None else overhead

    from reebkin.config import section_params
    defaults = {"frames_per_job": section_params({}, "execution").frames_per_job,
                "interval_size": section_params({}, "select").interval_size,
                "overlap": section_params({}, "select").overlap}
    costs = {r["rule"]: r for r in rows}
    capture = f"capture, {args.frames} frames x {args.cameras} cameras"
    workloads = [
        (capture, [plan(frames=args.frames, cameras=args.cameras, synth=False, evaluated=False, **defaults)]),
        (capture + ", with ground truth",
         [plan(frames=args.frames, cameras=args.cameras, synth=False, evaluated=True, **defaults)]),
        (f"sweep, {args.points} points of {args.sweep_frames} frames",
         [plan(frames=args.sweep_frames, cameras=15, synth=True, evaluated=True, **defaults)] * args.points)]
    out = []
    for label, stages in workloads:
        for n in (int(c) for c in args.cores.split(",")):
            cpu, n_jobs, critical, wall = simulate(stages, costs, overhead, n)
            out.append({"workload": label, "cores": n, "cluster_jobs": n_jobs, "cpu_h": cpu / 3600,
                        "critical_path_min": critical / 60, "wall_min": wall / 60})
    print(f"\nOn N cluster cores (per-job cost {overhead:.1f} s; frames_per_job {defaults['frames_per_job']}, "
          f"intervals of {defaults['interval_size']} frames):\n")
    print_markdown(out, ["workload", "cores", "cluster_jobs", "cpu_h", "critical_path_min", "wall_min"])


if __name__ == "__main__":
    main()
