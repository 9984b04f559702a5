"""The workflow on a real SLURM cluster: the SLURM profile gives the tables of a local run.

Needs a SLURM cluster answering on this machine, with this directory on its (shared) file system:
`bash scripts/slurm_cluster.sh start` brings up a single-node one from Debian's packages, and
`.ci/run` does so before the tests. Without one the test is skipped and says why.
"""

import re
import shutil
import subprocess

import pandas as pd
import pytest
import yaml

from test_workflow import ROOT, TINY, _snakemake, _workdir, tiny_run  # noqa: F401 (a fixture)

PROFILE = ROOT / "workflow" / "profiles" / "slurm"
# The rules the profile keeps off the queue (localrules in workflow/rules/report.smk).
LOCAL_RULES = {"timing", "configuration", "datasets_table", "sweep_table", "picture_index", "segments_index"}
# The test cluster has no accounting database, so the plugin asks squeue for job states (kept
# 600 s by MinJobAge); the first status check comes early because the tiny jobs are short.
SLURM_ARGS = ["--workflow-profile", str(PROFILE), "--slurm-status-command", "squeue", "--slurm-no-account",
              "--slurm-init-seconds-before-status-checks", "5", "--latency-wait", "10"]
# "... submitted with SLURM jobid 12 (log: .../slurm_logs/rule_synth/..." or ".../group_frames_.../".
# The profile's largest bundle of independent jobs (group-components) asks for this many cores.
BUNDLE_CORES = max([int(item.split("=")[1]) for item in
                    yaml.safe_load((PROFILE / "config.yaml").read_text()).get("group-components", [])] + [1])
_SUBMITTED = re.compile(r"has been submitted with SLURM jobid (\d+) \(log: .*?/slurm_logs/(rule|group)_(\w+)/")
# What the two runs write that must agree byte for byte: every table, structure and BVH file
# (timing.tsv and the benchmark files are the runs' own wall times).
_COMPARED = ("*.tsv", "*.json", "*.bvh", "*.yaml")


def _cluster_problem():
    """Why no SLURM node could take a job here, or None when one can."""
    if shutil.which("sinfo") is None or shutil.which("sbatch") is None:
        return "no SLURM client (sinfo, sbatch) on PATH; `bash scripts/slurm_cluster.sh start` brings up a cluster"
    try:
        res = subprocess.run(["sinfo", "-h", "-N", "-o", "%t %c"], capture_output=True, text=True, timeout=30)
    except subprocess.TimeoutExpired:
        return "sinfo did not answer within 30 s"
    if res.returncode:
        return f"no SLURM controller answers ({res.stderr.strip()}); `bash scripts/slurm_cluster.sh start`"
    nodes = [line.split() for line in res.stdout.splitlines() if line.strip()]
    up = [int(cpus) for state, cpus in nodes if state.rstrip("*~#!%$@^-") in ("idle", "mix", "mixed", "alloc", "allocated")]
    if not up:
        return f"no SLURM node takes jobs (nodes: {res.stdout.split() or 'none'})"
    if max(up) < BUNDLE_CORES:
        return f"no SLURM node has the {BUNDLE_CORES} cores a bundle of the profile asks for (nodes: {up} cores)"
    return None


def _job_states(job_ids):
    """{job id: state} of finished jobs from sacct: the accounting database, else job completion."""
    ids = ",".join(sorted(job_ids))
    fields = ["-X", "-n", "-P", "-o", "JobID,State", "-j", ids]
    res = subprocess.run(["sacct", *fields], capture_output=True, text=True, timeout=60)
    if res.returncode and "accounting storage is disabled" in res.stderr:
        # A cluster without slurmdbd records finished jobs in its job completion log (jobcomp/filetxt).
        res = subprocess.run(["sacct", "--completion", *fields], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    return dict(line.split("|")[:2] for line in res.stdout.splitlines() if line.strip())


def _outputs(work):
    """{path: bytes} of the compared files of a run, and {path: table} of its Parquet files."""
    results = work / "results"
    files = {}
    for pattern in _COMPARED:
        for path in results.rglob(pattern):
            rel = path.relative_to(results).as_posix()
            if not rel.startswith("benchmarks/") and rel != "tables/timing.tsv":
                files[rel] = path.read_bytes()
    tables = {p.relative_to(results).as_posix(): pd.read_parquet(p) for p in results.rglob("*.parquet")}
    return files, tables


@pytest.fixture(scope="module")
def cluster():
    problem = _cluster_problem()
    if problem:
        pytest.skip(f"SLURM test skipped: {problem}")


@pytest.mark.slow
@pytest.mark.xdist_group("tiny_run")
def test_slurm_run_gives_the_local_tables(cluster, tiny_run, tmp_path):
    local = tiny_run
    (tmp_path / "slurm").mkdir()
    remote = _workdir(tmp_path / "slurm", TINY)
    res = _snakemake(*SLURM_ARGS, cwd=remote)
    log = res.stdout + res.stderr
    assert res.returncode == 0, log[-6000:]

    local_files, local_tables = _outputs(local)
    remote_files, remote_tables = _outputs(remote)
    assert "tiny/kinematic_structure.json" in local_files and "eval/tiny/reebkin.summary.tsv" in local_files
    assert sorted(remote_files) == sorted(local_files)
    differing = [rel for rel in local_files if remote_files[rel] != local_files[rel]]
    assert not differing, f"SLURM and local runs differ in {differing}"
    assert sorted(remote_tables) == sorted(local_tables) and "tiny/joints.parquet" in local_tables
    for rel, table in local_tables.items():
        pd.testing.assert_frame_equal(remote_tables[rel], table, check_exact=True, obj=rel)

    # Every job went through the scheduler and finished there; the gather rules stayed local;
    # a chunk's hull, mesh and Reeb graph were one job.
    submitted = _SUBMITTED.findall(log)
    assert submitted, log[-4000:]
    job_ids = {job_id for job_id, _, _ in submitted}
    states = _job_states(job_ids)
    assert states == {job_id: "COMPLETED" for job_id in job_ids}
    kinds = {(kind, name) for _, kind, name in submitted}
    assert ("rule", "synth") in kinds and any(kind == "group" and name.startswith("frames") for kind, name in kinds)
    assert not {name for kind, name in kinds if kind == "rule"} & (LOCAL_RULES | {"hull", "mesh", "reeb"})
