"""Users' own studios through the workflow: every input form and calibration format, frame gaps
and subsets, reruns on edited inputs, kills, determinism.

One synthetic reference run (6 frames, 6 cameras at 160x120, 40 mm voxels) is re-expressed as
studios in other layouts and world frames (``_studios``); running them must reproduce the
reference once the axes are converted back (round trips).
"""

import json
import os
import signal
import subprocess
import time

import cv2
import numpy as np
import pandas as pd
import pytest

from reebkin.hull.carve import load_hull
from reebkin.mesh import read_ply

import _studios as st

pytestmark = pytest.mark.slow

STUDIO = "st"


@pytest.fixture(scope="module")
def ref(tmp_path_factory):
    """The reference up to its meshes (masks, hulls, meshes; the dataset's ground truth)."""
    work = st.run(tmp_path_factory.mktemp("reference"), st.TINY["datasets"], *st.REFERENCE_TARGETS)
    return st.Reference(work)


@pytest.fixture(scope="module")
def ref_full(ref):
    """The reference run to its end (joints, baselines, evaluation)."""
    return st.Reference(st.run(ref.work, st.TINY["datasets"]))


def _studio_entry(path, **extra):
    return {STUDIO: {"kind": "studio", "path": str(path), **extra}}


def _edist(work, dataset=STUDIO):
    table = pd.read_csv(work / "results" / "eval" / dataset / "reebkin.frames.tsv", sep="\t")
    return table["frame"].to_numpy(), table["edist_mm"].to_numpy()


def _joints(work, dataset=STUDIO):
    return pd.read_parquet(work / "results" / dataset / "joints.parquet")


def _internal(table, axes):
    return axes.from_studio_mm(table[["x_mm", "y_mm", "z_mm"]].to_numpy()) * 1000.0


def _jobs(stdout):
    """Job counts of a dry run's job-stats table."""
    counts, rows = {}, False
    for line in stdout.splitlines():
        if line.startswith("job ") and "count" in line:
            rows = True
            continue
        if rows:
            parts = line.split()
            if len(parts) == 2 and parts[1].isdigit():
                counts[parts[0]] = int(parts[1])
            elif counts:
                break
    return counts


@pytest.fixture(scope="module")
def zup(ref, tmp_path_factory):
    """The reference's masks, P-matrix calibration, Z up in centimetres, run whole."""
    base = tmp_path_factory.mktemp("zup")
    studio = st.pmatrix_studio(ref, base / "studio", {f: f for f in ref.frames})
    return st.run(base / "work", _studio_entry(studio)), studio


def test_pmatrix_zup_studio_round_trip(ref_full, zup):
    """Joints come out in the studio's axes (Z up, mm) and equal the reference's converted back."""
    ref = ref_full
    work, _ = zup
    got, want = _joints(work), ref.joints()
    assert list(got["frame"]) == list(want["frame"]) and list(got["joint"]) == list(want["joint"])
    for f in ref.frames:
        a = load_hull(work / "results" / "hull" / STUDIO / f"{f:06d}.hull.npz")
        np.testing.assert_array_equal(a.occupancy, ref.hull(f).occupancy)
    # The cameras come back from centimetre P matrices, so the grid's origin (and every mesh
    # vertex) differs from the reference's by rounding; the chain refit of a frame whose arm is
    # glued to the body is ill-conditioned and can turn that into millimetres there, and the
    # volume fit stops at a relative change (shapefit.FIT_TOLERANCE), not at the micrometre,
    # and where a bone is inside the data (its residuals zero) only the weak anchor holds it
    # (0.25 mm median here). So the typical joint must agree to a millimetre (an axis or offset
    # slip would move them all by centimetres) and none may move by more than a link's thickness,
    # but in one frame: where a glued arm's volume fit has two minima (its hand link pointing up
    # or down the forearm, both inside the hull), the rounding can pick the other (this studio's
    # frame 1 since session 11's longer arms: 69 mm at the hand), so there within a forearm.
    diff = np.abs(_internal(got, st.ZUP) - want[["x_mm", "y_mm", "z_mm"]].to_numpy())
    # The Z-up table's third column is the reference's height.
    height = np.abs(got["z_mm"].to_numpy() - want["y_mm"].to_numpy())
    per_frame = pd.Series(np.maximum(diff.max(axis=1), height)).groupby(got["frame"].to_numpy()).max()
    assert np.median(diff) < 1.0, np.median(diff)
    assert (per_frame > 25.0).sum() <= 1 and per_frame.max() < 100.0, per_frame.round(1).to_dict()
    np.testing.assert_allclose(_edist(work)[1], _edist(ref.work, st.DATASET)[1], atol=5.0)
    baseline = pd.read_parquet(work / "results" / "baselines" / STUDIO / "cylinder.joints.parquet")
    ref_baseline = pd.read_parquet(ref.work / "results" / "baselines" / st.DATASET / "cylinder.joints.parquet")
    np.testing.assert_allclose(_internal(baseline, st.ZUP), ref_baseline[["x_mm", "y_mm", "z_mm"]].to_numpy(),
                               atol=1e-3)
    assert (work / "results" / STUDIO / "skeleton.bvh").read_text().startswith("HIERARCHY")


def test_editing_a_mask_in_place_reruns_exactly_its_chunk(zup):
    work, studio = zup
    res = st.snakemake(work, "-n")
    assert res.returncode == 0 and "Nothing to be done" in res.stdout + res.stderr, res.stdout[-2000:]
    mask = studio / "c02" / "4.png"
    image = cv2.imread(str(mask), cv2.IMREAD_GRAYSCALE)
    image[:5, :5] = 255 - image[:5, :5]
    cv2.imwrite(str(mask), image)
    res = st.snakemake(work, "-n")
    assert res.returncode == 0, res.stderr[-2000:]
    jobs = _jobs(res.stdout)
    # Frame 4 is in chunk 000003-000005: its hull, mesh and Reeb graph, then what reads all frames.
    assert jobs["hull"] == jobs["mesh"] == jobs["reeb"] == 1, jobs
    outputs = [line.split(":", 1)[1].strip() for line in res.stdout.splitlines()
               if line.strip().startswith("output: results/hull/")]
    assert outputs == [f"results/hull/{STUDIO}/000003-000005.hull.tsv"]
    assert "silhouettes" not in jobs and "synth" not in jobs


def test_start_and_max_frames_address_the_video(ref, tmp_path):
    """Frames 2-5 of a whole video (start 2, max_frames 4) are its frames 2-5, not 0-3.

    Their masks are byte for byte the reference's, so every later stage (and Edist) equals the
    reference run's on those frames, as the gap test checks for a studio of masks.
    """
    legacy = st.legacy_copy(ref, tmp_path / "legacy")
    work = st.workdir(tmp_path / "work", _studio_entry(legacy, start=2, max_frames=4))
    dry = st.snakemake(work, "-n")
    assert dry.returncode == 0, dry.stderr[-2000:]
    assert "000002-000004.hull.tsv" in dry.stdout and "000005-000005.hull.tsv" in dry.stdout
    assert "000000-000002" not in dry.stdout
    cams = [c.id for c in ref.cameras]
    res = st.snakemake(work, *[f"results/silhouettes/{STUDIO}/{c}.silhouettes.tsv" for c in cams])
    assert res.returncode == 0, res.stderr[-3000:]
    for c in cams:
        written = sorted(p.name for p in (work / "results" / "silhouettes" / STUDIO / c).glob("*.png"))
        assert written == [f"{f:06d}.png" for f in (2, 3, 4, 5)]
        for f in (2, 3, 4, 5):
            got = work / "results" / "silhouettes" / STUDIO / c / f"{f:06d}.png"
            assert got.read_bytes() == ref.mask(c, f).read_bytes(), (c, f)


@pytest.mark.parametrize("build", ["panoptic_images", "opencv_videos"])
def test_image_and_video_studios_carve_the_reference_hull(ref, tmp_path, build):
    studio = getattr(st, f"{build}_studio")(ref, tmp_path / "studio")
    work = st.run(tmp_path / "work", _studio_entry(studio), f"results/hull/{STUDIO}/000000-000002.hull.tsv")
    for f in (0, 1, 2):
        got = load_hull(work / "results" / "hull" / STUDIO / f"{f:06d}.hull.npz")
        want = ref.hull(f)
        np.testing.assert_array_equal(got.occupancy, want.occupancy)
        np.testing.assert_allclose(got.origin, want.origin, atol=1e-9)


@pytest.mark.parametrize("suffix", [".npz", ".mat"])
def test_volume_studio_enters_at_the_mesh_stage(ref, tmp_path, suffix):
    studio = st.volumes_studio(ref, tmp_path / "studio", suffix=suffix)
    work = st.workdir(tmp_path / "work", _studio_entry(studio))
    dry = st.snakemake(work, "-n", f"results/mesh/{STUDIO}/000000-000002.mesh.tsv")
    assert dry.returncode == 0 and "silhouettes" not in _jobs(dry.stdout), dry.stdout[-2000:]
    res = st.snakemake(work, f"results/mesh/{STUDIO}/000000-000002.mesh.tsv")
    assert res.returncode == 0, res.stderr[-3000:]
    for f in (0, 1, 2):
        got = load_hull(work / "results" / "hull" / STUDIO / f"{f:06d}.hull.npz")
        want = ref.hull(f)
        np.testing.assert_array_equal(got.occupancy, want.occupancy)
        np.testing.assert_allclose(got.origin, want.origin, atol=1e-9)
        v, faces = read_ply(work / "results" / "mesh" / STUDIO / f"{f:06d}.mesh.ply")
        rv, rfaces = ref.mesh(f)
        np.testing.assert_array_equal(faces, rfaces)
        np.testing.assert_allclose(v, rv, atol=1e-9)


@pytest.mark.parametrize("suffix", [".ply", ".obj"])
def test_mesh_studio_enters_at_the_reeb_stage(ref, tmp_path, suffix):
    studio = st.meshes_studio(ref, tmp_path / "studio", suffix=suffix)
    work = st.workdir(tmp_path / "work", _studio_entry(studio))
    target = f"results/reeb/{STUDIO}/000000-000002.reeb.tsv"
    dry = st.snakemake(work, "-n", target)
    jobs = _jobs(dry.stdout)
    assert dry.returncode == 0 and "hull" not in jobs and "silhouettes" not in jobs, dry.stdout[-2000:]
    res = st.snakemake(work, target, f"results/hull/{STUDIO}/000000-000002.hull.tsv")
    assert res.returncode == 0, res.stderr[-3000:]
    for f in (0, 1, 2):
        v, faces = read_ply(work / "results" / "mesh" / STUDIO / f"{f:06d}.mesh.ply")
        rv, rfaces = ref.mesh(f)
        assert len(faces) == len(rfaces)
        np.testing.assert_allclose(np.sort(v, axis=0), np.sort(rv, axis=0), atol=1e-5)
        # The voxelised mesh (the baselines' hull) covers the reference hull's voxels.
        hull, want = load_hull(work / "results" / "hull" / STUDIO / f"{f:06d}.hull.npz"), ref.hull(f)
        assert abs(hull.volume - want.volume) < 0.35 * want.volume


@pytest.fixture(scope="module")
def gapped(ref, tmp_path_factory):
    """Frames 0, 1, 2, 4, 5 under their own numbers (a gap at 3), and renumbered 0-4."""
    base = tmp_path_factory.mktemp("gaps")
    keep = [0, 1, 2, 4, 5]
    gap = st.pmatrix_studio(ref, base / "gap", {f: f for f in keep})
    flat = st.pmatrix_studio(ref, base / "flat", {f: i for i, f in enumerate(keep)})
    work_gap, work_flat = st.run_together([(base / "work_gap", _studio_entry(gap)),
                                           (base / "work_flat", _studio_entry(flat))])
    return work_gap, work_flat, base, gap


def test_frame_gaps_work_end_to_end(gapped):
    """A gap keeps the studio's numbers and changes nothing else.

    The listed frames are the sequence's samples, taken as consecutive (README, "Bring your own
    studio"): frames 0, 1, 2, 4, 5 give the hulls, meshes, Reeb graphs, intervals, joints and
    Edist of the same frames renumbered 0-4, each under its own number.
    """
    work_gap, work_flat, _, _ = gapped
    keep = [0, 1, 2, 4, 5]
    for i, f in enumerate(keep):
        a = load_hull(work_gap / "results" / "hull" / STUDIO / f"{f:06d}.hull.npz")
        b = load_hull(work_flat / "results" / "hull" / STUDIO / f"{i:06d}.hull.npz")
        assert np.array_equal(a.occupancy, b.occupancy) and np.allclose(a.origin, b.origin)
        mesh = f"results/mesh/{STUDIO}/{{:06d}}.mesh.ply"
        assert (work_gap / mesh.format(f)).read_bytes() == (work_flat / mesh.format(i)).read_bytes(), f
        # A Reeb graph file records its frame number; everything else must agree.
        graph = f"results/reeb/{STUDIO}/{{:06d}}.reeb.json"
        a, b = (json.loads((w / graph.format(n)).read_text()) for w, n in ((work_gap, f), (work_flat, i)))
        a.pop("frame", None), b.pop("frame", None)
        assert a == b, f
    intervals = [pd.read_csv(w / "results" / "select" / STUDIO / "intervals.tsv", sep="\t")
                 for w in (work_gap, work_flat)]
    for column in ("model_frame", "start", "stop"):
        assert intervals[0][column].tolist() == [keep[f] for f in intervals[1][column]], column
    joints, flat_joints = _joints(work_gap), _joints(work_flat)
    assert joints["frame"].tolist() == [keep[f] for f in flat_joints["frame"]]
    pd.testing.assert_frame_equal(joints.drop(columns="frame"), flat_joints.drop(columns="frame"),
                                  check_exact=True)
    frames, edist = _edist(work_gap)
    flat_frames, flat_edist = _edist(work_flat)
    assert frames.tolist() == keep and flat_frames.tolist() == [0, 1, 2, 3, 4]
    assert np.isfinite(edist).all()
    np.testing.assert_array_equal(edist, flat_edist)


def test_calibration_edit_reruns_every_hull_and_a_deleted_mask_is_noticed(gapped, tmp_path):
    """Every hull chunk reads the edited calibration; a deleted mask stops even a dry run, naming it.

    Snakemake alone would drop the hull job of the deleted mask's chunk and keep its old hull (a
    missing input whose job's output exists is not an error to it): the Snakefile checks instead.
    """
    _, work, base, _ = gapped
    studio = base / "flat"
    res = st.snakemake(work, "-n")
    assert res.returncode == 0 and "Nothing to be done" in res.stdout + res.stderr, res.stdout[-2000:]
    # The same camera written at another scale: new content, so every hull chunk is carved again.
    calibration = studio / "c00" / "cam_par.txt"
    label, *numbers = calibration.read_text().split()
    calibration.write_text(label + " " + " ".join(repr(2.0 * float(x)) for x in numbers) + "\n")
    res = st.snakemake(work, "-n")
    assert res.returncode == 0 and _jobs(res.stdout)["hull"] == 2, res.stdout[-2000:]
    moved = tmp_path / "1.png"
    (studio / "c05" / "1.png").rename(moved)
    try:
        res = st.snakemake(work, "-n")
        assert res.returncode != 0
        lines = [line for line in res.stderr.splitlines() if line.startswith("reebkin: error:")]
        assert len(lines) == 1 and "c05/1.png is missing" in lines[0] and "dataset.yaml" in lines[0], res.stderr
        # Asking for an output kept from before the deletion does not hide it either.
        res = st.snakemake(work, "-n", f"results/mesh/{STUDIO}/000000-000002.mesh.tsv")
        assert res.returncode != 0 and "c05/1.png is missing" in res.stderr
    finally:
        moved.rename(studio / "c05" / "1.png")


def test_killed_run_resumes_to_byte_identical_tables(gapped):
    """The same config run again, killed half-way and resumed, gives byte-identical tables."""
    work_gap, _, base, gap = gapped
    work = st.workdir(base / "work_killed", _studio_entry(gap))
    proc = subprocess.Popen([st.SNAKEMAKE, "-s", str(st.ROOT / "Snakefile"), "--cores", "2"], cwd=work,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    marker = work / "results" / "reeb" / STUDIO / "000000-000002.reeb.tsv"
    deadline = time.time() + 600
    while not marker.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (work / "results" / STUDIO / "joints.parquet").exists()
    assert st.snakemake(work, "--unlock").returncode == 0
    res = st.snakemake(work, "--rerun-incomplete")
    assert res.returncode == 0, res.stderr[-3000:]
    for rel in (f"results/{STUDIO}/joints.parquet", f"results/{STUDIO}/skeleton.bvh",
                f"results/{STUDIO}/kinematic_structure.json", f"results/eval/{STUDIO}/reebkin.frames.tsv",
                f"results/eval/{STUDIO}/cylinder.summary.tsv", f"results/select/{STUDIO}/intervals.tsv"):
        assert (work / rel).read_bytes() == (work_gap / rel).read_bytes(), rel
