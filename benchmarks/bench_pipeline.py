"""End-to-end wall-clock of the default run, and where the time goes.

Runs ``snakemake -s Snakefile --directory SCRATCH --cores N`` on the default
config in a scratch working directory (``config/`` copied, the already
synthesised dataset linked in, so synthesis is excluded and the checkout's
``results/`` is not touched). The run's wall-clock and the CPU time of
Snakemake with all its jobs (``os.wait4``) are measured; then every job's
shell command (printed by ``--printshellcmds``) is re-run **alone**, one after
the other, which gives each job's own CPU time and peak RSS, and the time is
split into:

* **start-up**: interpreter start and the stage module's imports, the median
  CPU time of ``reebkin <command> --help`` (bounded by the job's own CPU);
* **in-stage**: the rest of the job's CPU time, the stage's own work;
* **Snakemake**: the run's CPU time less the jobs' (DAG, scheduling, benchmarks).

The issue's target is the run "from silhouettes to tables": the span from the
first job's start to the last job's end, read off the time stamps of
Snakemake's log (:func:`jobs_span`), is printed beside the whole wall time,
whose difference is Snakemake's own start-up (its imports, which load every
installed executor plugin, the Snakefile and the DAG).

CPU time is the fair figure on a shared machine (other processes stretch wall
time, not CPU time); the wall times of the run come from its benchmark files.

Then the evaluation phase alone (the baselines, the evaluation, the figures and
the pictures, with what the report gathers from them) is run again on the
finished directory with ``--forcerun`` of those rules, ``--eval-repeats`` times,
and its median wall time is printed: the issue's budget for it is 30 s.

Usage: ``python benchmarks/bench_pipeline.py [--cores 2] [--keep] [--no-replay]``.
Writes ``benchmarks/out/bench_pipeline.csv`` (one row per stage and a total).
"""

import argparse
import csv
import datetime
import io
import json
import logging
import os
import re
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

from _common import run_child, write_csv

log = logging.getLogger("bench_pipeline")

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).parent / "out" / "bench_pipeline.csv"
BIN = Path(sys.executable).parent
# Benchmark directory of a rule -> the reebkin command its job runs.
COMMAND = {"silhouettes": "silhouettes", "hull": "hull", "mesh": "mesh", "reeb": "reeb",
           "select": "select", "fit": "fit", "kin": "cluster", "integrate": "integrate",
           "baselines": "baseline", "eval": "evaluate", "figures": "figures", "pictures": "picture",
           "indices": "gather", "tables": "gather"}
# The in-stage time a stage logs at the end of a per-frame or per-camera line.
_STEPS = re.compile(r"(\d+) of (\d+) steps \(100%\) done")
# The stages that run per frame (the rest run per interval, per method or once).
PER_FRAME = ("silhouettes", "hull", "mesh", "reeb")
_SHELL = re.compile(r"^Shell command: (.*)$", re.M)
# The time stamp Snakemake prints before each job's start and end, e.g. "[Tue Dec 22 10:08:12 2026]".
_STAMP = re.compile(r"^\[(\w{3} \w{3} +\d+ \d\d:\d\d:\d\d \d{4})\]$", re.M)
# The evaluation phase: baselines, evaluation, figures and pictures (and the tables after them).
EVAL_RULES = ("baseline", "baseline_budget", "evaluate", "figures", "picture", "segments")


def make_scratch(dataset, *, name="walk"):
    """A temporary working directory with config/ copied and the dataset linked in."""
    scratch = Path(tempfile.mkdtemp(prefix="reebkin_bench_"))
    shutil.copytree(ROOT / "config", scratch / "config")
    (scratch / "resources" / "datasets").mkdir(parents=True)
    (scratch / "resources" / "datasets" / name).symlink_to(Path(dataset).resolve())
    return scratch


def jobs_span(log_path):
    """Wall s from the first job's start to the last job's end, from a Snakemake log's stamps.

    This is the run "from silhouettes to tables": it leaves out Snakemake's own
    start-up (imports, parsing, the DAG) before the first job. The stamps have
    a resolution of 1 s.
    """
    stamps = [datetime.datetime.strptime(" ".join(m.split()), "%a %b %d %H:%M:%S %Y")
              for m in _STAMP.findall(Path(log_path).read_text())]
    return (stamps[-1] - stamps[0]).total_seconds() if stamps else float("nan")


def run_snakemake(scratch, *, cores, extra=(), log_name="snakemake.log"):
    """(wall s, CPU s of Snakemake and all its jobs, job count) of one run in `scratch`."""
    cmd = [str(BIN / "snakemake"), "-s", str(ROOT / "Snakefile"), "--directory", str(scratch),
           "--cores", str(cores), "--printshellcmds", *extra]
    wall, cpu, _, text = run_child(cmd, scratch / log_name, env=_env())
    steps = _STEPS.findall(text)
    return wall, cpu, int(steps[-1][1]) if steps else 0


def _env():
    # The rules find reebkin on PATH (their shell prefix), as in an activated environment.
    return {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}


def job_commands(scratch):
    """The shell command of every job of the run, in the order they ran."""
    text = (scratch / "snakemake.log").read_text()
    return [c for c in _SHELL.findall(text) if c.strip() != "None"]


def replay(scratch, commands):
    """Each job's command re-run alone, one after the other: (stage, wall, CPU, peak RSS) per job.

    Run alone, a job's CPU time is its own (Snakemake's benchmark files sample it
    and miss short jobs' ends); its peak RSS is read from the kernel.
    """
    jobs = []
    for i, cmd in enumerate(commands):
        words = cmd.split()
        sub = words[1] if len(words) > 1 else "?"
        if sub == "baseline":
            sub += ":" + words[words.index("--method") + 1]
        wall, cpu, rss, _ = run_child(cmd, scratch / f"replay_{i:03d}.log", cwd=scratch, env=_env(), shell=True)
        jobs.append({"command": sub, "wall_s": wall, "cpu_s": cpu, "max_rss_mb": rss})
    return jobs


def startup_cpu(command, *, repeats=3):
    """Median CPU seconds of ``reebkin <command> --help`` (interpreter start, the stage's imports)."""
    with tempfile.TemporaryDirectory() as tmp:
        return statistics.median(run_child([str(BIN / "reebkin"), command, "--help"], Path(tmp) / "log")[1]
                                 for _ in range(repeats))


def benchmark_walls(scratch):
    """Per-command (jobs, summed wall s) of the run's Snakemake benchmark files."""
    walls = {}
    for path in sorted((scratch / "results" / "benchmarks").rglob("*.tsv")):
        stage = path.relative_to(scratch / "results" / "benchmarks").parts[0]
        command = COMMAND.get(stage, stage) + (f":{path.stem}" if stage == "baselines" else "")
        with open(path) as fh:
            row = next(csv.DictReader(fh, delimiter="\t"))
        jobs, wall = walls.get(command, (0, 0.0))
        walls[command] = (jobs + 1, wall + float(row["s"]))
    return walls


def qualifying(scratch, dataset="walk"):
    """(qualifying frames, frames) of the select stage's qualify.tsv."""
    with open(scratch / "results" / "select" / dataset / "qualify.tsv") as fh:
        rows = list(csv.DictReader(fh, delimiter="\t"))
    frames = {r["frame"] for r in rows}
    good = {r["frame"] for r in rows if r["qualifies"] in ("True", "true", "1")}
    return len(good), len(frames)


def analyse(jobs, walls, startup):
    """One row per command (stage), then the total, from the replayed jobs."""
    rows = []
    for command in sorted({j["command"] for j in jobs}):
        sub = [j for j in jobs if j["command"] == command]
        cpu = sum(j["cpu_s"] for j in sub)
        up = min(startup[command.split(":")[0]], min(j["cpu_s"] for j in sub)) * len(sub)
        rows.append({"stage": command, "jobs": len(sub), "run_wall_s": walls.get(command, (0, 0.0))[1],
                     "alone_wall_s": sum(j["wall_s"] for j in sub), "cpu_s": cpu, "startup_cpu_s": up,
                     "in_stage_cpu_s": cpu - up, "max_rss_mb": max(j["max_rss_mb"] for j in sub)})
    total = {k: sum(r[k] for r in rows) for k in ("jobs", "run_wall_s", "alone_wall_s", "cpu_s", "startup_cpu_s",
                                                    "in_stage_cpu_s")}
    rows.append({"stage": "TOTAL", **total, "max_rss_mb": max(r["max_rss_mb"] for r in rows)})
    return rows


def eval_phase(scratch, *, cores, repeats):
    """Wall s and jobs' span (:func:`jobs_span`) of each re-run of the evaluation phase
    (:data:`EVAL_RULES` forced), and its job count."""
    walls, spans, jobs = [], [], 0
    for i in range(repeats):
        wall, _, jobs = run_snakemake(scratch, cores=cores, extra=["--forcerun", *EVAL_RULES],
                                      log_name=f"snakemake_eval_{i}.log")
        walls.append(wall)
        spans.append(jobs_span(scratch / f"snakemake_eval_{i}.log"))
    return walls, spans, jobs


def markdown(rows, run, qualify):
    out = io.StringIO()
    out.write("| stage | jobs | wall s in the run | wall s alone | CPU s | start-up CPU s | in-stage CPU s | "
              "outside share | peak RSS MB |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n")
    for r in rows:
        out.write(f"| {r['stage']} | {r['jobs']} | {r['run_wall_s']:.1f} | {r['alone_wall_s']:.1f} | {r['cpu_s']:.1f} | "
                  f"{r['startup_cpu_s']:.1f} | {r['in_stage_cpu_s']:.1f} | "
                  f"{100 * (1 - r['in_stage_cpu_s'] / r['cpu_s']):.0f} % | {r['max_rss_mb']:.0f} |\n")
    t = rows[-1]
    outside = (t["startup_cpu_s"] + run["dry_cpu_s"]) / (t["cpu_s"] + run["dry_cpu_s"])
    out.write(f"\nSilhouettes to tables (the first job's start to the last one's end): **{run['span_s']:.0f} s** "
              f"with --cores {run['cores']}; Snakemake's start-up before its first job: "
              f"{run['wall_s'] - run['span_s']:.0f} s wall.\n")
    out.write(f"\nEnd to end: **{run['wall_s']:.1f} s** wall with --cores {run['cores']} "
              f"(load average {run['load'][0]:.1f} before, {run['load'][1]:.1f} after), {run['jobs']} jobs, "
              f"{run['cpu_s']:.1f} CPU s for Snakemake and all its jobs (so at least "
              f"{run['cpu_s'] / run['cores']:.1f} s on {run['cores']} idle cores). Jobs re-run alone: "
              f"{t['cpu_s']:.1f} CPU s (CPU time too stretches when the machine is shared), of which start-up "
              f"(interpreter, imports) {t['startup_cpu_s']:.1f} s and in-stage work {t['in_stage_cpu_s']:.1f} s; "
              f"Snakemake's own start-up and DAG (a dry run of the finished directory): {run['dry_cpu_s']:.1f} CPU s. "
              f"Share outside the stages' own work: {100 * outside:.0f} %. "
              f"Frames qualifying as initial models: {qualify[0]} of {qualify[1]}.\n")
    hull = next((r for r in rows if r["stage"] == "hull"), None)
    if hull and hull["in_stage_cpu_s"] > 0:
        per_frame = {"hull": hull["in_stage_cpu_s"] / run["frames"]}
        per_frame["per-frame stages"] = sum(r["in_stage_cpu_s"] for r in rows if r["stage"] in PER_FRAME) / run["frames"]
        per_frame["whole run"] = run["cpu_s"] / run["frames"]
        out.write(f"\nPer frame ({run['frames']} frames), CPU s against the visual hull alone (the floor):\n\n"
                  "| work | CPU s / frame | x hull |\n|---|---:|---:|\n")
        for name, value in per_frame.items():
            out.write(f"| {name} | {value:.3f} | {value / per_frame['hull']:.1f} |\n")
    return out.getvalue()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", default=ROOT / "resources" / "datasets" / "walk", type=Path,
                        help="an already synthesised dataset directory (linked, not copied)")
    parser.add_argument("--cores", type=int, default=2)
    parser.add_argument("--no-replay", action="store_true", help="skip re-running each job alone")
    parser.add_argument("--keep", action="store_true", help="keep the scratch directory")
    parser.add_argument("--snakemake-args", default="", help="extra Snakemake arguments, space separated")
    parser.add_argument("--tag", default="", help="suffix of the CSV name")
    parser.add_argument("--eval-repeats", type=int, default=3,
                        help="re-runs of the evaluation phase alone (0: none)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")

    scratch = make_scratch(args.dataset)
    log.info("scratch directory %s", scratch)
    load0 = os.getloadavg()[0]
    wall, cpu, n_jobs = run_snakemake(scratch, cores=args.cores, extra=args.snakemake_args.split())
    run = {"wall_s": wall, "cpu_s": cpu, "jobs": n_jobs, "cores": args.cores, "load": (load0, os.getloadavg()[0]),
           "span_s": jobs_span(scratch / "snakemake.log"),
           "frames": len(json.loads((Path(args.dataset) / "dataset.json").read_text())["frames"])}
    run["dry_cpu_s"] = run_snakemake(scratch, cores=args.cores, extra=["--dry-run", *args.snakemake_args.split()],
                                     log_name="snakemake_dry.log")[1]
    qualify = qualifying(scratch)
    walls = benchmark_walls(scratch)
    if args.no_replay:
        jobs = [{"command": c, "wall_s": w, "cpu_s": float("nan"), "max_rss_mb": float("nan")}
                for c, (n, w) in walls.items()]
    else:
        jobs = replay(scratch, job_commands(scratch))
    startup = {c: startup_cpu(c) for c in {j["command"].split(":")[0] for j in jobs}}
    rows = analyse(jobs, walls, startup)
    print(markdown(rows, run, qualify))
    if args.eval_repeats > 0:
        eval_walls, eval_spans, eval_jobs = eval_phase(scratch, cores=args.cores, repeats=args.eval_repeats)
        print(f"Evaluation phase alone ({', '.join(EVAL_RULES)} forced, {eval_jobs} jobs, "
              f"--cores {args.cores}): median **{statistics.median(eval_spans):.0f} s** from its first "
              f"job to its last, {statistics.median(eval_walls):.1f} s wall with Snakemake's start-up, over "
              f"{len(eval_walls)} runs ({', '.join(f'{w:.1f}' for w in eval_walls)} s; load average "
              f"{os.getloadavg()[0]:.1f} after).")
    if args.keep:
        print(f"Scratch directory kept: {scratch}")
    else:
        shutil.rmtree(scratch)
    totals = {"total_wall_s": round(wall, 3), "jobs_span_s": run["span_s"], "total_cpu_s": round(cpu, 3),
              "cores": args.cores}
    OUT.parent.mkdir(exist_ok=True)
    write_csv(OUT.with_name(f"bench_pipeline{args.tag}.csv"), [{**r, **totals} for r in rows],
              list(rows[0]) + list(totals))


if __name__ == "__main__":
    main()
