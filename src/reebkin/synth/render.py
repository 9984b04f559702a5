"""Ray-cast rendering of the CG body in a textured room: images, plates, exact masks.

Each virtual camera of Sec 3.2 sees the shaded body over a static
background: a room whose tiled floor and smoothly textured walls are
ray-cast once per camera. Per frame only the rays of the pixels the body can
cover are cast against the body, and the body's soft shadow darkens the
floor, so that silhouette extraction downstream has to cope with shadows
like in a real studio. The exact silhouette of a camera is the set of pixels
whose ray meets the body before the room.
"""

import dataclasses

import numpy as np

from ..camera import camera_center, project
from .body import BODY_PARTS

__all__ = ["Renderer", "RenderedFrame", "render_frame", "camera_rays", "PART_COLOURS"]

#: Linear RGB albedo of each body part (clothes and skin), in [0, 1].
PART_COLOURS = {
    "head": (0.85, 0.64, 0.52), "neck": (0.85, 0.64, 0.52), "hand": (0.85, 0.64, 0.52),
    "forearm": (0.85, 0.64, 0.52),
    "chest": (0.20, 0.32, 0.62), "abdomen": (0.20, 0.32, 0.62), "upper_arm": (0.20, 0.32, 0.62),
    "pelvis": (0.28, 0.24, 0.20), "thigh": (0.28, 0.24, 0.20), "shank": (0.28, 0.24, 0.20),
    "foot": (0.10, 0.10, 0.11), "hair": (0.16, 0.10, 0.06), "skirt": (0.55, 0.16, 0.22),
}

_KEY = np.array([0.35, 1.0, 0.25]) / np.linalg.norm([0.35, 1.0, 0.25])  # towards the key light
_FILL = np.array([-0.5, 0.4, -0.6]) / np.linalg.norm([-0.5, 0.4, -0.6])
_AMBIENT, _KEY_GAIN, _FILL_GAIN = 0.32, 0.55, 0.22
_SHADOW_CELL = 0.02       # metres per shadow-map cell on the floor
_SHADOW_CONE = 0.22       # radians, half angle of the area light (soft penumbra)
_SHADOW_RAYS = 8          # per light (key and sky)
_SHADOW_BLUR = 1.5        # cells, Gaussian sigma of the penumbra smoothing
_CONTACT_CONE = 0.5       # radians, wide sky cone that darkens the floor near contacts
_CONTACT_WEIGHT = 0.35    # share of the sky term in the floor shadow
_PIXEL_PAD = 2            # pixels around the projected body that are ray-cast
_FLOOR_EPS = 1e-3         # shadow rays start this far above the floor
_UNDISTORT_ITERATIONS = 30  # converges to < 1e-6 px for |k1| <= 0.3 over the image


@dataclasses.dataclass(frozen=True, eq=False)
class RenderedFrame:
    """One frame seen by every camera.

    Attributes
    ----------
    images : tuple of (H, W, 3) uint8
        BGR images (OpenCV order), one per camera.
    masks : tuple of (H, W) uint8
        Exact silhouettes, 0 or 255.
    """

    images: tuple
    masks: tuple


def camera_rays(camera):
    """World rays through the centres of all pixels of a camera.

    Parameters
    ----------
    camera : reebkin.camera.Camera

    Returns
    -------
    rays : (H, W, 6) float32
        Origin (camera centre) and unit direction of each pixel ``[v, u]``;
        lens distortion is undone, so the ray of pixel ``(u, v)`` projects
        back to ``(u, v)`` with :func:`reebkin.camera.project`.

    Examples
    --------
    >>> from reebkin.camera import Camera
    >>> cam = Camera("c", 3, 3, np.array([[1., 0, 1], [0, 1, 1], [0, 0, 1]]), np.zeros(5),
    ...              np.eye(3), np.zeros(3))
    >>> camera_rays(cam)[1, 1, 3:]
    array([0., 0., 1.], dtype=float32)
    """
    h, w = camera.height, camera.width
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    K = camera.K
    yd = (v - K[1, 2]) / K[1, 1]
    xd = (u - K[0, 2] - K[0, 1] * yd) / K[0, 0]
    x, y = _undistort(xd, yd, camera.dist)
    d = np.stack([x, y, np.ones_like(x)], axis=-1) @ camera.R  # camera -> world: R.T @ d
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    o = np.broadcast_to(camera_center(camera), d.shape)
    return np.concatenate([o, d], axis=-1).astype(np.float32)


class Renderer:
    """Renders frames of a body surface for a fixed set of cameras.

    The room, the background plates and the rays are computed once here and
    reused for every frame.

    Parameters
    ----------
    cameras : sequence of reebkin.camera.Camera
    room_half_size : float
        Half the side of the square room (walls at ``|x|, |z| = room_half_size``), metres.
    room_height : float
        Ceiling height, metres.
    centre : (2,) float64
        Room centre ``(x, z)``.
    shadow_strength : float
        Darkening of the floor in full shadow, in [0, 1].
    noise : float
        Standard deviation of the sensor noise added to each image, in 8-bit levels.
    seed : int
        Seed of the floor and wall textures and of the sensor noise.

    Notes
    -----
    This produces the "multi-viewpoints videos" of step (1) of Sec 2.1 for the
    CG experiment of Sec 3.2.

    Examples
    --------
    >>> from reebkin.synth.body import BodyModel, stick_figure
    >>> from reebkin.synth.studio import make_studio
    >>> rest, roles = stick_figure()
    >>> body = BodyModel(rest, roles, voxel_size=0.03, blend=0.015, girth=1.0).pose(rest)
    >>> cams = make_studio(np.array([-.5, 0, -.5]), np.array([.5, 1.8, .5]), n_cameras=2,
    ...                    heights=(1.5,), radius=3.0, width=32, height=24, fov_deg=None,
    ...                    margin=0.1, k1=0.0)
    >>> out = Renderer(cams, room_half_size=5.0, room_height=4.0, centre=(0.0, 0.0),
    ...                shadow_strength=0.5, noise=0.0, seed=0).render(body)
    >>> out.images[0].shape, bool(out.masks[1].max() == 255)
    ((24, 32, 3), True)
    """

    def __init__(self, cameras, *, room_half_size, room_height, centre, shadow_strength, noise, seed):
        import open3d as o3d

        self._o3d = o3d
        self.cameras = tuple(cameras)
        self.shadow_strength = float(shadow_strength)
        self.noise = float(noise)
        self.seed = int(seed)
        self._palette = np.array([PART_COLOURS[p] for p in BODY_PARTS], dtype=np.float32)
        cx, cz = float(centre[0]), float(centre[1])
        room = o3d.t.geometry.RaycastingScene()
        self._room_ids = {}
        for name, (verts, tris) in _room_meshes(cx, cz, room_half_size, room_height).items():
            self._room_ids[room.add_triangles(o3d.core.Tensor(verts), o3d.core.Tensor(tris))] = name
        self._textures = _Textures(np.random.default_rng(self.seed))
        self._views = [self._view(room, cam) for cam in self.cameras]
        self._light_dirs = _light_directions(_KEY, _SHADOW_CONE, _SHADOW_RAYS, seed=self.seed)
        self._sky_dirs = _light_directions(np.array([0.0, 1.0, 0.0]), _CONTACT_CONE, _SHADOW_RAYS, seed=self.seed + 1)

    def _view(self, room, cam):
        rays = camera_rays(cam)
        hit = room.cast_rays(self._o3d.core.Tensor(rays.reshape(-1, 6)))
        t = hit["t_hit"].numpy()
        gid = hit["geometry_ids"].numpy()
        normal = hit["primitive_normals"].numpy()
        points = rays[..., :3].reshape(-1, 3) + rays[..., 3:].reshape(-1, 3) * t[:, None]
        colour = np.zeros((len(t), 3), dtype=np.float32)
        floor = np.zeros(len(t), dtype=bool)
        for geometry, name in self._room_ids.items():
            sel = gid == geometry
            colour[sel] = self._textures.colour(name, points[sel])
            if name == "floor":
                floor = sel
        shade = _AMBIENT + _KEY_GAIN * np.abs(normal @ _KEY) + _FILL_GAIN * np.abs(normal @ _FILL)
        background = (colour * shade[:, None].astype(np.float32)).reshape(cam.height, cam.width, 3)
        floor_xz = np.where(floor[:, None], points[:, [0, 2]], np.nan).astype(np.float32)
        return {"rays": rays, "t": t.reshape(cam.height, cam.width), "background": background,
                "plate": _to_bgr8(background), "floor_idx": np.flatnonzero(floor),
                "floor_xz": floor_xz.reshape(cam.height, cam.width, 2)}

    @property
    def plates(self):
        """Background plates, one (H, W, 3) uint8 BGR image per camera (no subject)."""
        return tuple(v["plate"] for v in self._views)

    def render(self, surface, *, frame=0):
        """Images and exact masks of one body surface in every camera.

        Parameters
        ----------
        surface : reebkin.synth.body.BodySurface
        frame : int
            Frame number; seeds the sensor noise.

        Returns
        -------
        RenderedFrame
        """
        o3d = self._o3d
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(o3d.core.Tensor(surface.vertices.astype(np.float32)),
                            o3d.core.Tensor(surface.faces.astype(np.uint32)))
        shadow, shadow_lo = self._shadow_map(scene, surface.vertices)
        colours = self._palette[surface.part]
        images, masks = [], []
        for i, (cam, view) in enumerate(zip(self.cameras, self._views)):
            image = view["background"].copy()
            self._apply_shadow(image, cam, view, shadow, shadow_lo)
            mask = np.zeros((cam.height, cam.width), dtype=np.uint8)
            box = _pixel_box(cam, surface.vertices)
            if box is not None:
                (u0, u1), (v0, v1) = box
                rays = view["rays"][v0:v1, u0:u1]
                hit = scene.cast_rays(o3d.core.Tensor(np.ascontiguousarray(rays).reshape(-1, 6)))
                t = hit["t_hit"].numpy().reshape(v1 - v0, u1 - u0)
                inside = np.isfinite(t) & (t < view["t"][v0:v1, u0:u1])
                mask[v0:v1, u0:u1][inside] = 255
                prim = hit["primitive_ids"].numpy().reshape(v1 - v0, u1 - u0)[inside]
                uv = hit["primitive_uvs"].numpy().reshape(v1 - v0, u1 - u0, 2)[inside]
                image[v0:v1, u0:u1][inside] = _shade_body(surface, colours, prim, uv)
            if self.noise > 0:
                rng = np.random.default_rng([self.seed, frame, i])
                image += rng.normal(0.0, self.noise / 255.0, image.shape).astype(np.float32)
            images.append(_to_bgr8(image))
            masks.append(mask)
        return RenderedFrame(tuple(images), tuple(masks))

    def _shadow_map(self, scene, vertices):
        """Occlusion of the floor by the body, blurred: (nx, nz) float32 and its corner."""
        import cv2

        # The map covers where the body's box falls on the floor along every light ray.
        box = np.stack([vertices.min(axis=0), vertices.max(axis=0)])
        corners = np.array([[x, y, z] for x in box[:, 0] for y in box[:, 1] for z in box[:, 2]])
        dirs = np.concatenate([self._light_dirs, self._sky_dirs])
        feet = corners[None] - corners[None, :, 1:2] / dirs[:, None, 1:2] * dirs[:, None]
        lo = feet[..., [0, 2]].reshape(-1, 2).min(axis=0) - 3 * _SHADOW_BLUR * _SHADOW_CELL
        hi = feet[..., [0, 2]].reshape(-1, 2).max(axis=0) + 3 * _SHADOW_BLUR * _SHADOW_CELL
        n = np.ceil((hi - lo) / _SHADOW_CELL).astype(int) + 1
        gx, gz = np.meshgrid(lo[0] + _SHADOW_CELL * np.arange(n[0]), lo[1] + _SHADOW_CELL * np.arange(n[1]),
                             indexing="ij")
        origins = np.stack([gx.ravel(), np.full(gx.size, _FLOOR_EPS), gz.ravel()], axis=1)
        occlusion = np.zeros(gx.size, dtype=np.float32)
        for dirs, weight in ((self._light_dirs, 1 - _CONTACT_WEIGHT), (self._sky_dirs, _CONTACT_WEIGHT)):
            rays = np.concatenate([np.repeat(origins, len(dirs), axis=0), np.tile(dirs, (len(origins), 1))], axis=1)
            t = scene.cast_rays(self._o3d.core.Tensor(rays.astype(np.float32)))["t_hit"].numpy()
            occlusion += weight * np.isfinite(t).reshape(-1, len(dirs)).mean(axis=1)
        occlusion = cv2.GaussianBlur(occlusion.reshape(n[0], n[1]), (0, 0), _SHADOW_BLUR)
        return occlusion, lo

    def _apply_shadow(self, image, cam, view, shadow, lo):
        if self.shadow_strength <= 0:
            return
        hi = lo + _SHADOW_CELL * np.array(shadow.shape)
        quad = np.array([[lo[0], 0, lo[1]], [hi[0], 0, lo[1]], [hi[0], 0, hi[1]], [lo[0], 0, hi[1]]])
        uv, z = project(cam, quad)
        if np.all(z > 0):   # the floor patch's image lies inside its corners' box
            u0, v0 = np.clip(np.floor(uv.min(axis=0)).astype(int) - _PIXEL_PAD, 0, [cam.width, cam.height])
            u1, v1 = np.clip(np.ceil(uv.max(axis=0)).astype(int) + _PIXEL_PAD + 1, 0, [cam.width, cam.height])
        else:
            u0, v0, u1, v1 = 0, 0, cam.width, cam.height
        xz = view["floor_xz"][v0:v1, u0:u1]
        with np.errstate(invalid="ignore"):
            cell = np.floor((xz - lo.astype(np.float32)) / _SHADOW_CELL)
            inside = np.all((cell >= 0) & (cell < shadow.shape), axis=-1)
        cell = cell[inside].astype(np.int64)
        dark = 1.0 - self.shadow_strength * shadow[cell[:, 0], cell[:, 1]]
        image[v0:v1, u0:u1][inside] *= dark[:, None]


def render_frame(cameras, surface, *, room_half_size, room_height, centre, shadow_strength, noise, seed):
    """One-shot :class:`Renderer`: images and masks of one surface."""
    return Renderer(cameras, room_half_size=room_half_size, room_height=room_height, centre=centre,
                    shadow_strength=shadow_strength, noise=noise, seed=seed).render(surface)


def _undistort(xd, yd, dist):
    """Invert the OpenCV lens model of :func:`reebkin.camera.project` by fixed-point iteration."""
    k1, k2, p1, p2, k3 = (float(c) for c in dist)
    x, y = xd.copy(), yd.copy()
    if not any((k1, k2, p1, p2, k3)):
        return x, y
    for _ in range(_UNDISTORT_ITERATIONS):
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        x = (xd - (2 * p1 * x * y + p2 * (r2 + 2 * x * x))) / radial
        y = (yd - (p1 * (r2 + 2 * y * y) + 2 * p2 * x * y)) / radial
    return x, y


def _pixel_box(cam, vertices):
    uv, z = project(cam, vertices)
    uv = uv[z > 0]
    if len(uv) == 0:
        return None
    u0 = int(np.clip(np.floor(uv[:, 0].min()) - _PIXEL_PAD, 0, cam.width))
    u1 = int(np.clip(np.ceil(uv[:, 0].max()) + _PIXEL_PAD + 1, 0, cam.width))
    v0 = int(np.clip(np.floor(uv[:, 1].min()) - _PIXEL_PAD, 0, cam.height))
    v1 = int(np.clip(np.ceil(uv[:, 1].max()) + _PIXEL_PAD + 1, 0, cam.height))
    if u1 <= u0 or v1 <= v0:
        return None
    return (u0, u1), (v0, v1)


def _shade_body(surface, colours, prim, uv):
    """Lambertian shading with interpolated vertex normals and part colours."""
    tri = surface.faces[prim]
    w = np.stack([1.0 - uv[:, 0] - uv[:, 1], uv[:, 0], uv[:, 1]], axis=1)
    n = np.einsum("nk,nkd->nd", w, surface.normals[tri])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    albedo = np.einsum("nk,nkd->nd", w, colours[tri])
    shade = _AMBIENT + _KEY_GAIN * np.maximum(n @ _KEY, 0) + _FILL_GAIN * np.maximum(n @ _FILL, 0)
    return (albedo * shade[:, None]).astype(np.float32)


def _to_bgr8(image):
    return np.ascontiguousarray((np.clip(image, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)[..., ::-1])


def _light_directions(axis, cone, n, *, seed):
    """`n` unit directions spread over a cone around `axis` (stratified, deterministic)."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    cos_t = 1.0 - (k + rng.random(n)) / n * (1.0 - np.cos(cone))
    phi = 2 * np.pi * (k * 0.618034 % 1.0)
    sin_t = np.sqrt(1.0 - cos_t ** 2)
    local = np.stack([sin_t * np.cos(phi), cos_t, sin_t * np.sin(phi)], axis=1)
    a = axis / np.linalg.norm(axis)
    e1 = np.cross(a, [0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.cross(a, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(e1, a)
    return local[:, [0]] * e1 + local[:, [1]] * a + local[:, [2]] * e2


def _room_meshes(cx, cz, s, height):
    """Inward-facing quads of the floor, four walls and the ceiling."""
    x0, x1, z0, z1 = cx - s, cx + s, cz - s, cz + s
    quads = {
        "floor": [(x0, 0, z0), (x1, 0, z0), (x1, 0, z1), (x0, 0, z1)],
        "ceiling": [(x0, height, z0), (x0, height, z1), (x1, height, z1), (x1, height, z0)],
        "wall_x0": [(x0, 0, z0), (x0, 0, z1), (x0, height, z1), (x0, height, z0)],
        "wall_x1": [(x1, 0, z0), (x1, height, z0), (x1, height, z1), (x1, 0, z1)],
        "wall_z0": [(x0, 0, z0), (x0, height, z0), (x1, height, z0), (x1, 0, z0)],
        "wall_z1": [(x0, 0, z1), (x1, 0, z1), (x1, height, z1), (x0, height, z1)],
    }
    tris = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)
    return {k: (np.array(v, dtype=np.float32), tris) for k, v in quads.items()}


class _Textures:
    """Procedural room textures: tiled noisy floor, smooth walls."""

    _TILE = 0.6          # metres
    _GROUT = 0.012       # metres
    _WALL_BASE = {"wall_x0": (0.72, 0.68, 0.58), "wall_x1": (0.55, 0.62, 0.66),
                  "wall_z0": (0.66, 0.60, 0.66), "wall_z1": (0.60, 0.66, 0.56), "ceiling": (0.8, 0.8, 0.78)}

    def __init__(self, rng):
        self._tile_tone = rng.uniform(-0.08, 0.08, size=(64, 64)).astype(np.float32)
        self._fine = rng.uniform(-1, 1, size=(256, 256)).astype(np.float32)
        self._coarse = {k: rng.uniform(-1, 1, size=(32, 32)).astype(np.float32) for k in self._WALL_BASE}

    def colour(self, name, points):
        if name == "floor":
            return self._floor(points[:, 0], points[:, 2])
        a, b = (points[:, 2], points[:, 1]) if name in ("wall_x0", "wall_x1") else (points[:, 0], points[:, 1])
        if name == "ceiling":
            a, b = points[:, 0], points[:, 2]
        base = np.array(self._WALL_BASE[name], dtype=np.float32)
        lattice = self._coarse[name]
        g = 0.6 * _value_noise(lattice, a / 1.3, b / 1.3) + 0.4 * _value_noise(lattice, a / 0.4 + 7, b / 0.4 + 3)
        return np.clip(base * (1.0 + 0.18 * g[:, None]), 0, 1).astype(np.float32)

    def _floor(self, x, z):
        ix, iz = np.floor(x / self._TILE).astype(np.int64), np.floor(z / self._TILE).astype(np.int64)
        tone = self._tile_tone[ix % 64, iz % 64]
        fx, fz = x / self._TILE - ix, z / self._TILE - iz
        g = self._GROUT / self._TILE
        grout = (np.minimum(fx, 1 - fx) < g) | (np.minimum(fz, 1 - fz) < g)
        checker = ((ix + iz) % 2 == 0).astype(np.float32) * 0.06
        speckle = 0.035 * _value_noise(self._fine, x / 0.05, z / 0.05)
        base = np.array([0.62, 0.58, 0.52], dtype=np.float32)
        c = base * (1.0 + tone + checker + speckle)[:, None]
        c[grout] = (0.35, 0.34, 0.33)
        return np.clip(c, 0, 1).astype(np.float32)


def _value_noise(lattice, a, b):
    """Smooth value noise of a periodic random lattice at coordinates ``(a, b)`` (lattice units)."""
    n0, n1 = lattice.shape
    i, j = np.floor(a).astype(np.int64), np.floor(b).astype(np.int64)
    fa, fb = a - i, b - j
    sa, sb = fa * fa * (3 - 2 * fa), fb * fb * (3 - 2 * fb)
    i0, i1, j0, j1 = i % n0, (i + 1) % n0, j % n1, (j + 1) % n1
    top = lattice[i0, j0] * (1 - sa) + lattice[i1, j0] * sa
    bottom = lattice[i0, j1] * (1 - sa) + lattice[i1, j1] * sa
    return (top * (1 - sb) + bottom * sb).astype(np.float32)
