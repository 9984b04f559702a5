"""Reading a studio's per-frame inputs: camera images, masks, volumes and meshes.

Each reader takes a :class:`~reebkin.studio.manifest.Studio` and returns
library data: images as OpenCV arrays, world geometry already converted to
the internal frame (Y up, metres) by the studio's axes.

Volumes (``volumes:`` pattern, ``.npz`` or MATLAB ``.mat``) hold three
arrays named like a hull file: ``occupancy`` (nx, ny, nz), nonzero inside,
indexed ``[x, y, z]`` along the studio's axes; ``origin`` (3,), the studio
position of voxel ``[0, 0, 0]``'s centre; ``voxel_size`` (scalar), the voxel
edge; both in studio units. Meshes (``meshes:`` pattern, ``.ply`` or
``.obj``, read by Open3D) are triangle meshes in studio units.
"""

import logging

import numpy as np

from ..errors import ReebkinError

__all__ = ["read_camera_frames", "read_mask", "read_volume", "read_mesh", "voxelise_mesh"]

log = logging.getLogger(__name__)

_VOLUME_ARRAYS = ("occupancy", "origin", "voxel_size")


def read_camera_frames(studio, camera, frames):
    """Yield ``(frame, image)`` for the listed frames of one camera.

    Parameters
    ----------
    studio : Studio
        With ``videos`` or ``images`` input.
    camera : str
    frames : sequence of int
        Frame numbers, increasing. From a video, frame ``n`` is its frame
        index ``n - studio.video_first_frame`` (read in order, the others
        skipped); from images, the file the pattern names.

    Yields
    ------
    frame : int
    image : (h, w, 3) uint8
        BGR.

    Raises
    ------
    ReebkinError
        When a file is missing or the video ends before a listed frame.
    """
    import cv2

    from ..hull.silhouette import read_image

    if studio.input_form == "images":
        for f in frames:
            yield f, read_image(studio.input_path(camera=camera, frame=f),
                                what=f"frame {f} of camera '{camera}'")
        return
    if studio.input_form != "videos":
        raise ReebkinError(f"{studio.manifest}: '{studio.input_form}' input has no camera images; "
                           "background subtraction needs videos or images")
    path = studio.input_path(camera=camera)
    if not path.is_file():
        raise ReebkinError(f"{path}: camera '{camera}' video not found; add it or fix the 'videos' "
                           f"pattern of {studio.manifest}")
    capture = cv2.VideoCapture(str(path))
    if not capture.isOpened():
        raise ReebkinError(f"{path}: camera '{camera}' video cannot be opened; re-encode it as H.264 mp4")
    try:
        index = 0
        for f in frames:
            want = studio.video_index(f)
            while index < want:
                if not capture.grab():
                    break
                index += 1
            ok, image = capture.read() if index == want else (False, None)
            if not ok:
                raise ReebkinError(f"{path}: camera '{camera}' video has only {index} frames but frame {f} "
                                   f"is its frame {want} (video_first_frame {studio.video_first_frame}); "
                                   "re-export the video or shorten the frame list")
            index += 1
            yield f, image
    finally:
        capture.release()


def read_mask(studio, camera, frame):
    """One ready-made silhouette as a 0/255 uint8 mask (0 background, > 0 person).

    Returns None when the file does not exist (the hull's policy decides).
    """
    import cv2

    path = studio.input_path(camera=camera, frame=frame)
    if not path.is_file():
        return None
    mask = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if mask is None:
        raise ReebkinError(f"{path}: frame {frame} camera '{camera}' silhouette is not an image; "
                           "replace the file")
    if mask.ndim == 3:
        mask = mask.max(axis=2)
    return np.where(mask > 0, 255, 0).astype(np.uint8)


def read_volume(studio, frame):
    """One frame's occupancy grid in the internal frame.

    Returns
    -------
    occupancy : (nx, ny, nz) bool
    origin : (3,) float64
        Metres, internal axes.
    voxel_size : float
        Metres.
    """
    path = studio.input_path(frame=frame)
    if not path.is_file():
        raise ReebkinError(f"{path}: frame {frame} volume not found; add it or fix the 'volumes' pattern")
    try:
        if path.suffix == ".mat":
            from scipy.io import loadmat

            data = loadmat(str(path))
        else:
            with np.load(path) as npz:
                data = {k: npz[k] for k in npz.files}
    except Exception as exc:  # numpy and scipy raise several types for a bad file
        raise ReebkinError(f"{path}: frame {frame} volume cannot be read ({type(exc).__name__}); "
                           "write .npz or .mat with occupancy, origin, voxel_size")
    missing = [k for k in _VOLUME_ARRAYS if k not in data]
    if missing:
        raise ReebkinError(f"{path}: frame {frame} volume lacks {missing}; it needs arrays "
                           f"{list(_VOLUME_ARRAYS)}")
    occupancy = np.asarray(data["occupancy"]) != 0
    origin = np.asarray(data["origin"], np.float64).ravel()
    voxel = np.asarray(data["voxel_size"], np.float64).ravel()
    if occupancy.ndim != 3 or origin.size != 3 or voxel.size != 1 or not voxel[0] > 0:
        raise ReebkinError(f"{path}: frame {frame} volume needs a 3-D occupancy, a 3-vector origin and "
                           "a positive scalar voxel_size")
    return studio.axes.volume_to_internal(occupancy, origin, float(voxel[0]))


def read_mesh(studio, frame):
    """One frame's triangle mesh in the internal frame.

    Returns
    -------
    vertices : (n, 3) float64
        Metres, internal axes.
    faces : (m, 3) int64
    """
    import open3d as o3d

    path = studio.input_path(frame=frame)
    if not path.is_file():
        raise ReebkinError(f"{path}: frame {frame} mesh not found; add it or fix the 'meshes' pattern")
    mesh = o3d.io.read_triangle_mesh(str(path))
    # OBJ and some PLY writers repeat a vertex per face; the surface must be one connected sheet.
    mesh.remove_duplicated_vertices()
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.triangles, dtype=np.int64).reshape(-1, 3)
    if len(vertices) == 0 or len(faces) == 0:
        raise ReebkinError(f"{path}: frame {frame} mesh has no triangles (Open3D reads .ply and .obj); "
                           "check the file")
    return studio.axes.to_internal(vertices), faces


def voxelise_mesh(vertices, faces, voxel_size):
    """Occupancy of a closed triangle mesh on a grid: the hull the baselines read.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64
    voxel_size : float
        Voxel edge, same unit as `vertices`.

    Returns
    -------
    occupancy : (nx, ny, nz) bool
        A voxel is occupied when its centre is inside the mesh (Open3D's
        ray-casting parity test); one empty voxel pads every side.
    origin : (3,) float64
        Centre of voxel ``[0, 0, 0]``.

    Examples
    --------
    >>> import open3d as o3d
    >>> box = o3d.geometry.TriangleMesh.create_box(1.0, 1.0, 1.0)
    >>> occ, origin = voxelise_mesh(np.asarray(box.vertices), np.asarray(box.triangles), 0.25)
    >>> int(occ.sum()), occ.shape
    (64, (6, 6, 6))
    """
    import open3d as o3d

    vertices = np.asarray(vertices, np.float64)
    lo = vertices.min(axis=0)
    n = np.ceil((vertices.max(axis=0) - lo) / voxel_size).astype(int) + 2
    origin = lo - 0.5 * voxel_size
    axes = [origin[i] + voxel_size * np.arange(n[i]) for i in range(3)]
    centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(vertices.astype(np.float32)),
                        o3d.core.Tensor(np.asarray(faces, np.uint32)))
    inside = scene.compute_occupancy(o3d.core.Tensor(centres.astype(np.float32))).numpy()
    return inside.reshape(tuple(n)) > 0, origin
