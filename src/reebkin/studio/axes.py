"""A studio's own world frame and the library's: up axis and unit, converted once each way.

Inside the library the world is right-handed, Y up, in metres. A studio
names its own up axis (``x, y, z, -x, -y, -z``) and its unit (metres per
world unit). :class:`Axes` maps a studio point ``X`` to the internal point
``unit * R @ X``, where ``R`` is the proper rotation that carries the
studio's up axis onto +Y:

========  ==========================  ===========
``up``    internal ``(x, y, z)``      rotation
========  ==========================  ===========
``y``     ``( x,  y,  z)``            identity
``-y``    ``( x, -y, -z)``            180 deg about X
``z``     ``( x,  z, -y)``            -90 deg about X
``-z``    ``( x, -z,  y)``            +90 deg about X
``x``     ``(-y,  x,  z)``            +90 deg about Z
``-x``    ``( y, -x,  z)``            -90 deg about Z
========  ==========================  ===========

Every ``R`` is a signed permutation, so an occupancy grid is carried over
exactly (axes swapped and flipped, no resampling). Results leave the library
in the studio's own axes in millimetres: :meth:`Axes.to_studio_mm`.
"""

import dataclasses

import numpy as np

from ..camera import Camera

__all__ = ["UP_AXES", "Axes", "up_rotation"]

_ROTATIONS = {
    "y": ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
    "-y": ((1, 0, 0), (0, -1, 0), (0, 0, -1)),
    "z": ((1, 0, 0), (0, 0, 1), (0, -1, 0)),
    "-z": ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
    "x": ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
    "-x": ((0, 1, 0), (-1, 0, 0), (0, 0, 1)),
}

#: The up axes a manifest may name.
UP_AXES = tuple(_ROTATIONS)


def up_rotation(up):
    """The rotation (3, 3) float64 carrying the studio axis `up` onto +Y.

    Examples
    --------
    >>> up_rotation("z") @ np.array([0.0, 0.0, 1.0])
    array([0., 1., 0.])
    """
    if up not in _ROTATIONS:
        raise ValueError(f"up axis {up!r}; allowed: {list(UP_AXES)}")
    return np.array(_ROTATIONS[up], dtype=np.float64)


@dataclasses.dataclass(frozen=True)
class Axes:
    """A studio's world frame relative to the internal one (Y up, metres).

    Attributes
    ----------
    up : str
        The studio's up axis, one of :data:`UP_AXES`.
    unit : float
        Metres per studio world unit.

    Examples
    --------
    >>> a = Axes(up="z", unit=0.01)
    >>> a.to_internal(np.array([[100.0, 0.0, 200.0]])).tolist()
    [[1.0, 2.0, 0.0]]
    >>> a.to_studio_mm(np.array([[1.0, 2.0, 3.0]])).tolist()
    [[1000.0, -3000.0, 2000.0]]
    """

    up: str = "y"
    unit: float = 1.0

    def __post_init__(self):
        if self.up not in _ROTATIONS:
            raise ValueError(f"up axis {self.up!r}; allowed: {list(UP_AXES)}")
        if not (np.isfinite(self.unit) and self.unit > 0):
            raise ValueError(f"unit {self.unit!r} must be a positive number of metres per world unit")

    @property
    def rotation(self):
        """(3, 3) float64 studio-to-internal rotation ``R``."""
        return up_rotation(self.up)

    @property
    def is_identity(self):
        """True for a Y-up studio in metres (nothing to convert)."""
        return self.up == "y" and self.unit == 1.0

    def matrix(self):
        """(4, 4) float64 homogeneous studio-to-internal transform ``[unit R, 0; 0, 1]``."""
        m = np.eye(4)
        m[:3, :3] = self.unit * self.rotation
        return m

    def to_internal(self, points):
        """Studio points (..., 3) in world units -> internal points (..., 3) float64 metres."""
        p = np.asarray(points, dtype=np.float64)
        return self.unit * (p @ self.rotation.T)

    def to_studio(self, points):
        """Internal points (..., 3) metres -> studio points (..., 3) float64 in world units."""
        p = np.asarray(points, dtype=np.float64)
        return (p @ self.rotation) / self.unit

    def to_studio_mm(self, points):
        """Internal points (..., 3) metres -> the studio's axes in millimetres (the output tables)."""
        return 1000.0 * (np.asarray(points, dtype=np.float64) @ self.rotation)

    def from_studio_mm(self, points_mm):
        """Points (..., 3) in the studio's axes in millimetres -> internal metres."""
        return (np.asarray(points_mm, dtype=np.float64) / 1000.0) @ self.rotation.T

    def camera_to_internal(self, camera):
        """A :class:`~reebkin.camera.Camera` calibrated in studio units -> the internal frame.

        With ``X_s = R.T X_i / unit`` the camera's ``x_cam = R_c X_s + t_c``
        becomes, scaled by `unit` (which leaves every pixel unchanged),
        ``x_cam = (R_c R.T) X_i + unit t_c``.

        Examples
        --------
        >>> cam = Camera("c", 8, 8, np.eye(3), np.zeros(5), np.eye(3), np.array([0., 0., 500.]))
        >>> c = Axes(up="z", unit=0.01).camera_to_internal(cam)
        >>> c.t.tolist(), float(np.linalg.det(c.R).round(6))
        ([0.0, 0.0, 5.0], 1.0)
        """
        R = self.rotation
        return dataclasses.replace(camera, R=camera.R @ R.T, t=self.unit * np.asarray(camera.t, np.float64))

    def volume_to_internal(self, occupancy, origin, voxel_size):
        """A studio occupancy grid -> the same grid in internal axes, exactly.

        Parameters
        ----------
        occupancy : (nx, ny, nz) bool
            Indexed ``[x, y, z]`` along the studio's axes.
        origin : (3,) float64
            Studio centre of voxel ``[0, 0, 0]``, world units.
        voxel_size : float
            Voxel edge, world units.

        Returns
        -------
        occupancy : (nx', ny', nz') bool
            Indexed along the internal axes.
        origin : (3,) float64
            Internal centre of voxel ``[0, 0, 0]``, metres.
        voxel_size : float
            Metres.

        Examples
        --------
        >>> occ = np.zeros((2, 3, 4), bool); occ[1, 2, 3] = True
        >>> o, org, v = Axes(up="z", unit=0.5).volume_to_internal(occ, np.zeros(3), 2.0)
        >>> o.shape, np.argwhere(o)[0].tolist(), (org + v * np.argwhere(o)[0]).tolist()
        ((2, 4, 3), [1, 3, 0], [1.0, 3.0, -2.0])
        """
        occ = np.asarray(occupancy, dtype=bool)
        if occ.ndim != 3:
            raise ValueError(f"occupancy must be 3-D, got shape {occ.shape}")
        R = self.rotation
        # Internal axis a is studio axis perm[a], with sign sign[a].
        perm = np.abs(R).argmax(axis=1)
        sign = R[np.arange(3), perm]
        out = np.transpose(occ, perm)
        studio_origin = np.asarray(origin, dtype=np.float64).reshape(3)
        for a in range(3):
            if sign[a] < 0:
                out = np.flip(out, axis=a)
        # The internal voxel [0,0,0] is the studio voxel at the far end of every flipped axis.
        corner = studio_origin + voxel_size * np.where(
            sign[np.argsort(perm)] < 0, np.array(occ.shape) - 1, 0)
        lo = self.to_internal(corner)
        return np.ascontiguousarray(out), lo, float(voxel_size) * self.unit

