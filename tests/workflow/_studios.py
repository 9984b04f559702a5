"""Studios re-expressed from a finished synthetic reference run, for the studio workflow tests.

Every builder writes a studio directory in another layout and world frame than the synthetic
dataset (Z up in centimetres, P-matrix or Panoptic calibration, unpadded mask names, volumes,
meshes), so that running it must give the reference's results once the axes are converted back.
"""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import yaml

from reebkin.camera import load_calibration
from reebkin.hull.carve import load_hull
from reebkin.mesh import read_ply
from reebkin.studio import Axes

ROOT = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
DATASET = "tiny"

TINY = {
    "seed": 0,
    "datasets": {DATASET: {"kind": "deepmimic", "clip": "walk", "fps": 10, "max_frames": 6}},
    "synth": {"n_cameras": 6, "width": 160, "height": 120},
    "hull": {"voxel_mm": 40.0},
    "select": {"interval_size": 4},
    "execution": {"frames_per_job": 3},
}
#: The studio frame (Z up, centimetres) the builders re-express the reference in.
ZUP = Axes(up="z", unit=0.01)


def snakemake(work, *args, timeout=3600):
    return subprocess.run([SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "--cores", "2", *args], cwd=work,
                          capture_output=True, text=True, timeout=timeout)


def workdir(path, datasets):
    """A working directory whose config is TINY's with `datasets` in place of its own."""
    path.mkdir(parents=True, exist_ok=True)
    (path / "config").mkdir(exist_ok=True)
    (path / "config" / "config.yaml").write_text(yaml.safe_dump({**TINY, "datasets": datasets}))
    if not (path / "config" / "sweeps").exists():
        shutil.copytree(ROOT / "config" / "sweeps", path / "config" / "sweeps")
    return path


def run(path, datasets, *targets):
    work = workdir(path, datasets)
    res = snakemake(work, *targets)
    assert res.returncode == 0, res.stderr[-4000:]
    return work


def run_together(runs):
    """Run several (path, datasets) workflows at once; their working directories, in order."""
    works = [workdir(path, datasets) for path, datasets in runs]
    procs = [subprocess.Popen([SNAKEMAKE, "-s", str(ROOT / "Snakefile"), "--cores", "2"], cwd=w,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for w in works]
    for p in procs:
        _, err = p.communicate(timeout=3600)
        assert p.returncode == 0, err[-4000:]
    return works


#: The reference run up to the surface meshes: what the studios are re-expressed from.
REFERENCE_TARGETS = [f"results/mesh/{DATASET}/{chunk}.mesh.tsv" for chunk in ("000000-000002", "000003-000005")]


class Reference:
    """A finished run of TINY: its dataset directory and results."""

    def __init__(self, work):
        self.work = Path(work)
        self.dataset = self.work / "resources" / "datasets" / DATASET
        self.cameras = load_calibration(self.dataset / "calibration.json")
        self.frames = json.loads((self.dataset / "dataset.json").read_text())["frames"]

    def mask(self, camera, frame):
        return self.work / "results" / "silhouettes" / DATASET / camera / f"{frame:06d}.png"

    def hull(self, frame):
        return load_hull(self.work / "results" / "hull" / DATASET / f"{frame:06d}.hull.npz")

    def mesh(self, frame):
        return read_ply(self.work / "results" / "mesh" / DATASET / f"{frame:06d}.mesh.ply")

    def joints(self):
        return pd.read_parquet(self.work / "results" / DATASET / "joints.parquet")


def _manifest(ref, dest, frames, extra, axes):
    doc = {"fps": 10, "frames": list(frames), "cameras": [c.id for c in ref.cameras],
           "up": axes.up, "unit": axes.unit, **extra}
    (dest / "dataset.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))


def _start(ref, dest):
    dest.mkdir(parents=True)


def write_groundtruth(ref, dest, numbers, axes):
    """The reference ground truth in the studio's axes (mm) and frame numbers `numbers[f]`."""
    gt = dest / "groundtruth"
    gt.mkdir()
    table = pd.read_parquet(ref.dataset / "groundtruth" / "joints.parquet")
    table = table[table["frame"].isin(list(numbers))].copy()
    xyz = axes.to_studio_mm(table[["x_mm", "y_mm", "z_mm"]].to_numpy() / 1000.0)
    table[["x_mm", "y_mm", "z_mm"]] = xyz
    table["frame"] = table["frame"].map(numbers).astype(np.int64)
    table.to_parquet(gt / "joints.parquet", index=False)
    for name in ("skeleton.json", "subject.json"):
        shutil.copy(ref.dataset / "groundtruth" / name, gt / name)


def own_cameras(ref, axes):
    """The reference cameras calibrated in the studio's world (inverse of Axes.camera_to_internal)."""
    R = axes.rotation
    return [(c, c.R @ R, c.t / axes.unit) for c in ref.cameras]


def pmatrix_studio(ref, dest, numbers, *, axes=ZUP):
    """Masks of the reference (unpadded names, renumbered by `numbers`), P-matrix files, Z up in cm."""
    _start(ref, dest)
    for cam, R, t in own_cameras(ref, axes):
        (dest / cam.id).mkdir()
        P = cam.K @ np.hstack([R, t[:, None]])
        (dest / cam.id / "cam_par.txt").write_text(cam.id + " " + " ".join(f"{x:.17g}" for x in P.ravel()) + "\n")
        for f, n in numbers.items():
            shutil.copy(ref.mask(cam.id, f), dest / cam.id / f"{n}.png")
    _manifest(ref, dest, numbers.values(), {"calibration": {"format": "pmatrix", "path": "{camera}/cam_par.txt"},
                                       "silhouettes": "{camera}/{frame}.png"}, axes)
    write_groundtruth(ref, dest, numbers, axes)
    return dest


def panoptic_images_studio(ref, dest, *, axes=ZUP):
    """The reference videos as image files, a Panoptic calibration, Z up in cm."""
    _start(ref, dest)
    entries = []
    for cam, R, t in own_cameras(ref, axes):
        entries.append({"name": cam.id, "type": "hd", "resolution": [cam.width, cam.height], "K": cam.K.tolist(),
                        "distCoef": cam.dist.tolist(), "R": R.tolist(), "t": t.reshape(3, 1).tolist()})
        video = next((ref.dataset / "videos").glob(f"{cam.id}.*"))
        capture = cv2.VideoCapture(str(video))
        (dest / "img" / cam.id).mkdir(parents=True)
        for f in ref.frames:
            ok, image = capture.read()
            assert ok
            cv2.imwrite(str(dest / "img" / cam.id / f"{f:04d}.png"), image)
        capture.release()
        (dest / "plates").mkdir(exist_ok=True)
        shutil.copy(ref.dataset / "backgrounds" / f"{cam.id}.png", dest / "plates" / f"{cam.id}.png")
    (dest / "calibration_take.json").write_text(json.dumps({"cameras": entries}))
    _manifest(ref, dest, ref.frames, {"calibration": {"format": "panoptic", "path": "calibration_take.json"},
                                 "images": "img/{camera}/{frame:04d}.png",
                                 "backgrounds": "plates/{camera}.png"}, axes)
    return dest


def opencv_videos_studio(ref, dest, *, axes=Axes(up="-x", unit=0.001)):
    """The reference videos and plates, an OpenCV FileStorage YAML per camera, X down in mm."""
    _start(ref, dest)
    (dest / "calib").mkdir()
    for cam, R, t in own_cameras(ref, axes):
        fs = cv2.FileStorage(str(dest / "calib" / f"{cam.id}.yml"), cv2.FILE_STORAGE_WRITE)
        fs.write("camera_matrix", cam.K)
        fs.write("distortion_coefficients", cam.dist.reshape(1, 5))
        fs.write("rvec", cv2.Rodrigues(R)[0])
        fs.write("tvec", t.reshape(3, 1))
        fs.release()
    shutil.copytree(ref.dataset / "videos", dest / "videos")
    shutil.copytree(ref.dataset / "backgrounds", dest / "backgrounds")
    suffix = next((ref.dataset / "videos").iterdir()).suffix
    _manifest(ref, dest, ref.frames, {"calibration": {"format": "opencv", "path": "calib/{camera}.yml"},
                                 "videos": "videos/{camera}" + suffix, "backgrounds": "backgrounds/{camera}.png"},
              axes)
    return dest


def volumes_studio(ref, dest, *, suffix=".npz", axes=ZUP):
    """The reference hulls as the studio's own occupancy grids (its axes and unit)."""
    _start(ref, dest)
    (dest / "vol").mkdir()
    for f in ref.frames:
        hull = ref.hull(f)
        shape = np.array(hull.occupancy.shape)
        corners = hull.origin + hull.voxel_size * (np.array(np.meshgrid(*[[0, 1]] * 3, indexing="ij")).reshape(3, -1).T
                                                   * (shape - 1))
        own_corners = axes.to_studio(corners)
        origin, voxel = own_corners.min(axis=0), hull.voxel_size / axes.unit
        own_shape = np.round((own_corners.max(axis=0) - origin) / voxel).astype(int) + 1
        centres = axes.to_studio(hull.origin + hull.voxel_size * np.argwhere(hull.occupancy))
        idx = np.round((centres - origin) / voxel).astype(int)
        own = np.zeros(own_shape, np.uint8)
        own[tuple(idx.T)] = 1
        arrays = {"occupancy": own, "origin": origin, "voxel_size": voxel}
        path = dest / "vol" / f"{f:06d}{suffix}"
        if suffix == ".mat":
            from scipy.io import savemat

            savemat(str(path), arrays)
        else:
            np.savez(path, **arrays)
    _manifest(ref, dest, ref.frames, {"volumes": "vol/{frame:06d}" + suffix}, axes)
    write_groundtruth(ref, dest, {f: f for f in ref.frames}, axes)
    return dest


def meshes_studio(ref, dest, *, suffix=".ply", axes=ZUP):
    """The reference surface meshes in the studio's axes and unit, written by Open3D."""
    import open3d as o3d

    _start(ref, dest)
    (dest / "mesh").mkdir()
    for f in ref.frames:
        vertices, faces = ref.mesh(f)
        mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(axes.to_studio(vertices)),
                                         o3d.utility.Vector3iVector(faces.astype(np.int32)))
        assert o3d.io.write_triangle_mesh(str(dest / "mesh" / f"{f:04d}{suffix}"), mesh, write_ascii=False)
    _manifest(ref, dest, ref.frames, {"meshes": "mesh/{frame:04d}" + suffix}, axes)
    return dest


def legacy_copy(ref, dest):
    """The synthetic dataset directory itself (dataset.json layout), as a user's studio."""
    shutil.copytree(ref.dataset, dest)
    return dest
