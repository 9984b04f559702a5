"""Silhouettes by background subtraction against a background plate.

A pixel is foreground when its colour cannot be explained as the background
colour seen through a shadow or a highlight: the colour is decomposed, as in
Horprasert et al., into a *brightness distortion* ``alpha`` (the scale that
brings the background colour closest to the pixel) and a *chromaticity
distortion* (the distance that remains). A shadow of the same chroma keeps
the chromaticity distortion small and only lowers ``alpha``, so it stays
background unless it is darker than ``brightness_low`` allows.

The raw classification is then cleaned: its outer rim (``rim_px``) loses the
pixels that differ from the plate in chroma but not in luma, the colour that
a lossy codec's half-resolution chroma smears onto the background beside the
subject; then optional opening and closing with discs, removal of connected
components smaller than ``min_blob_px``, and filling of holes no larger than
``max_hole_px``.
"""

import dataclasses
import logging
from pathlib import Path

import cv2
import numpy as np

from ..errors import ReebkinError
from ..params import param

__all__ = ["SilhouetteParams", "SilhouetteExtractor", "extract_silhouette", "read_image",
           "read_camera_frames", "distance_to_silhouette"]

log = logging.getLogger(__name__)

#: Video file suffixes looked for in ``videos/``, in this order.
VIDEO_SUFFIXES = (".mp4", ".avi", ".mkv", ".mov")

# ITU-R BT.601 luma weights in OpenCV's BGR order: the luma a JPEG/MPEG codec keeps at full resolution.
_LUMA_BGR = np.array([0.114, 0.587, 0.299], np.float32)

# Guards a division by the background colour's squared norm on black pixels.
_EPS_NORM2 = 1e-6


@dataclasses.dataclass(frozen=True)
class SilhouetteParams:
    """Background subtraction: colour-distortion thresholds and mask clean-up."""

    blur_px: float = param(0.0, "Gaussian blur sigma (pixels) applied to image and plate before "
                                "comparing them, against strong sensor noise; 0 = none (a blur "
                                "grows the silhouette by about its sigma).",
                           minimum=0.0)
    noise_level: float = param(12.0, "Colour difference |I - E| (RGB norm, 0-255 levels) below which "
                                     "a pixel is background whatever its distortions.", minimum=0.0)
    chroma_threshold: float = param(0.06, "Chromaticity distortion |I - alpha E| / (alpha |E|) above "
                                          "which a pixel is foreground (about the tangent of the "
                                          "colour angle).", exclusive_minimum=0.0)
    brightness_low: float = param(0.45, "Brightness ratio alpha below which a pixel is foreground "
                                        "(darker than any cast shadow).", minimum=0.0, maximum=1.0)
    brightness_high: float = param(1.25, "Brightness ratio alpha above which a pixel is foreground "
                                         "(brighter than any highlight).", minimum=1.0)
    rim_px: int = param(1, "Width (pixels) of the outer rim of the raw foreground where a pixel that "
                           "differs from the plate in colour but not in luma is dropped: lossy "
                           "codecs subsample chroma (4:2:0) and bleed the subject's colour onto "
                           "the background beside it; 0 = keep every pixel.", minimum=0)
    rim_luma_level: float = param(6.0, "Luma difference |Y - Y_E| (0-255 levels, BGR images) below which a "
                                       "rim pixel counts as chroma bleed.", minimum=0.0)
    open_px: int = param(0, "Radius (pixels) of the disc of the morphological opening that removes "
                            "speckle; 0 = none.", minimum=0)
    close_px: int = param(0, "Radius (pixels) of the disc of the morphological closing that bridges "
                             "thin gaps; 0 = none.", minimum=0)
    min_blob_px: int = param(80, "Foreground connected components with fewer pixels are removed.",
                             minimum=0)
    max_hole_px: int = param(150, "Background holes (components not touching the image border) with "
                                   "at most this many pixels are filled; real gaps between limbs "
                                   "and body are usually larger.", minimum=0)


class SilhouetteExtractor:
    """Background statistics of one camera, reused over its frames.

    Parameters
    ----------
    background : (h, w, 3) uint8
        The background plate in OpenCV's BGR order (only the rim's luma test
        depends on the order).
    params : SilhouetteParams, optional

    Notes
    -----
    Step (1) of the paper's Sec 2.1 needs one silhouette per camera and
    frame; the paper does not say how they were obtained. The colour model
    is that of Horprasert et al. [1]_ reduced to one background plate: the
    per-pixel colour spread is replaced by the global ``noise_level``.

    References
    ----------
    .. [1] T. Horprasert, D. Harwood, L. S. Davis, "A statistical approach for
       real-time robust background subtraction and shadow detection",
       ICCV Frame-Rate Workshop, 1999.

    Examples
    --------
    >>> bg = np.full((20, 20, 3), 100, np.uint8)
    >>> img = bg.copy(); img[5:15, 5:15] = (20, 200, 40)      # object
    >>> img[:, :3] = 60                                       # soft shadow, same chroma
    >>> ext = SilhouetteExtractor(bg, params=SilhouetteParams(min_blob_px=0, blur_px=0, open_px=0))
    >>> int(ext.extract(img).sum() // 255)
    100
    """

    def __init__(self, background, *, params=None):
        params = SilhouetteParams() if params is None else params
        background = np.asarray(background)
        if background.ndim != 3 or background.shape[2] != 3 or background.dtype != np.uint8:
            raise ValueError(f"background must be (h, w, 3) uint8, got {background.shape} {background.dtype}")
        self.params = params
        self.shape = background.shape[:2]
        self._background = self._smooth(background)
        self._plate = np.ascontiguousarray(background) if params.blur_px <= 0 else None
        self._norm2 = np.maximum(np.einsum("ijk,ijk->ij", self._background, self._background), _EPS_NORM2)
        self._open = _disc(params.open_px)
        self._close = _disc(params.close_px)
        self._rim = _disc(params.rim_px)

    def _smooth(self, image):
        image = image.astype(np.float32)
        if self.params.blur_px > 0:
            image = cv2.GaussianBlur(image, (0, 0), self.params.blur_px)
        return image

    def classify(self, image):
        """Raw per-pixel foreground test, before clean-up.

        Parameters
        ----------
        image : (h, w, 3) uint8

        Returns
        -------
        foreground : (h, w) bool
        """
        image = np.asarray(image)
        if image.shape[:2] != self.shape or image.ndim != 3 or image.shape[2] != 3:
            raise ValueError(f"image shape {image.shape} does not match background {self.shape + (3,)}")
        p = self.params
        bg = self._background
        # Every foreground pixel must differ from the plate by more than the noise, so the
        # distortions are computed only where it does (the subject and its shadows, a small
        # share of the frame); squared norms avoid a square root per pixel.
        if self._plate is not None:
            # Unblurred: |I - E| > noise needs a channel difference above noise / sqrt(3),
            # which OpenCV finds on the 8-bit images far faster than a float pass.
            b, g, r = cv2.split(cv2.absdiff(image, self._plate))
            ys, xs = np.nonzero(cv2.max(cv2.max(b, g), r) > p.noise_level / np.sqrt(3.0))
            colour, plate = image[ys, xs].astype(np.float32), bg[ys, xs]
            diff = colour - plate
            far = np.einsum("ij,ij->i", diff, diff) > p.noise_level ** 2
            ys, xs, colour, plate = ys[far], xs[far], colour[far], plate[far]
        else:
            img = self._smooth(image)
            diff = img - bg
            ys, xs = np.nonzero(np.einsum("ijk,ijk->ij", diff, diff) > p.noise_level ** 2)
            colour, plate = img[ys, xs], bg[ys, xs]
        norm2 = self._norm2[ys, xs]
        alpha = np.einsum("ij,ij->i", colour, plate) / norm2
        residual = np.linalg.norm(colour - alpha[:, None] * plate, axis=1)
        chroma = residual > p.chroma_threshold * alpha * np.sqrt(norm2)
        keep = chroma | (alpha < p.brightness_low) | (alpha > p.brightness_high)
        foreground = np.zeros(self.shape, bool)
        foreground[ys[keep], xs[keep]] = True
        return foreground

    def _trim_rim(self, mask, image, background):
        """Drop, in place, the rim pixels of `mask` (0/1 uint8) whose luma matches the plate's.

        A codec that stores chroma at half resolution smears the subject's
        colour one or two pixels onto the background; those pixels keep the
        background's luma, which the codec stores at full resolution.
        """
        inner = cv2.erode(mask, self._rim, borderType=cv2.BORDER_CONSTANT, borderValue=0)
        ys, xs = np.nonzero(mask > inner)
        luma = (self._smooth(image)[ys, xs] - background[ys, xs]) @ _LUMA_BGR
        weak = np.abs(luma) < self.params.rim_luma_level
        mask[ys[weak], xs[weak]] = 0

    def extract(self, image):
        """Clean silhouette of one frame.

        Parameters
        ----------
        image : (h, w, 3) uint8

        Returns
        -------
        mask : (h, w) uint8
            255 on the subject, 0 elsewhere.
        """
        p = self.params
        raw = self.classify(image).astype(np.uint8)
        out = np.zeros_like(raw)
        x, y, w, h = cv2.boundingRect(raw)
        if w == 0:
            return out
        # The clean-up runs on the subject's box only. The margin exceeds every
        # structuring element, so the box ends in a ring of background: the opening,
        # the closing and the components are those of the whole frame (the ring is
        # the outside, which touches the image border).
        m = max(p.open_px, p.close_px, p.rim_px) + 2
        x0, y0 = max(0, x - m), max(0, y - m)
        x1, y1 = min(raw.shape[1], x + w + m), min(raw.shape[0], y + h + m)
        mask = raw[y0:y1, x0:x1]
        if self._rim is not None:
            self._trim_rim(mask, image[y0:y1, x0:x1], self._background[y0:y1, x0:x1])
        if self._open is not None:
            mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self._open)
        if self._close is not None:
            # Pad with background so that the closing does not glue the
            # silhouette to the image border (OpenCV's default border would).
            r = p.close_px
            mask = cv2.copyMakeBorder(mask, r, r, r, r, cv2.BORDER_CONSTANT, value=0)
            mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, self._close)[r:-r, r:-r]
        mask = _drop_small_components(mask, p.min_blob_px)
        mask = 1 - _drop_small_components(1 - mask, p.max_hole_px + 1, keep_border=True)
        out[y0:y1, x0:x1] = mask * np.uint8(255)
        return out


def extract_silhouette(image, background, *, params=None):
    """One-shot :meth:`SilhouetteExtractor.extract`.

    Parameters
    ----------
    image, background : (h, w, 3) uint8
    params : SilhouetteParams, optional

    Returns
    -------
    mask : (h, w) uint8
        0/255.

    Examples
    --------
    >>> bg = np.zeros((8, 8, 3), np.uint8); img = bg.copy(); img[2:6, 2:6] = 200
    >>> extract_silhouette(img, bg, params=SilhouetteParams(min_blob_px=0, blur_px=0, open_px=0))[3]
    array([  0,   0, 255, 255, 255, 255,   0,   0], dtype=uint8)
    """
    return SilhouetteExtractor(background, params=params).extract(image)


def _disc(radius):
    if radius <= 0:
        return None
    if radius == 1:
        # OpenCV's 3x3 "ellipse" is a cross, which would clip every convex corner.
        return np.ones((3, 3), np.uint8)
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))


def _drop_small_components(mask, min_size, *, keep_border=False):
    """Zero the 8-connected components of `mask` (0/1 uint8) smaller than `min_size`.

    With `keep_border`, components touching the image border are kept
    whatever their size (the outside of a silhouette is not a hole).
    """
    if min_size <= 1 or not mask.any():
        return mask
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    keep = stats[:, cv2.CC_STAT_AREA] >= min_size
    if keep_border:
        h, w = mask.shape
        x, y = stats[:, cv2.CC_STAT_LEFT], stats[:, cv2.CC_STAT_TOP]
        bw, bh = stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]
        keep |= (x == 0) | (y == 0) | (x + bw == w) | (y + bh == h)
    keep[0] = False
    return keep[labels].astype(np.uint8)


def read_image(path, *, what="image"):
    """Read a colour image as (h, w, 3) uint8 (OpenCV BGR order).

    Raises
    ------
    ReebkinError
        When the file is missing or not an image.
    """
    path = Path(path)
    if not path.is_file():
        raise ReebkinError(f"{path}: {what} not found; check the dataset directory")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ReebkinError(f"{path}: cannot be read as an image; re-export it as PNG")
    return image


def read_camera_frames(dataset, camera, frames):
    """:func:`reebkin.studio.inputs.read_camera_frames` for a studio or its directory.

    `dataset` is a :class:`~reebkin.studio.Studio` or a directory to load one
    from; `camera` must be one of its cameras (else a one-line ``ReebkinError``).
    The frames, images and errors are those of the studio reader.
    """
    from ..studio import Studio, load_studio
    from ..studio.inputs import read_camera_frames as read

    studio = dataset if isinstance(dataset, Studio) else load_studio(dataset)
    if camera not in studio.cameras:
        raise ReebkinError(f"{studio.manifest}: camera '{camera}' is not listed (cameras: "
                           f"{list(studio.cameras)}); pass one of them")
    yield from read(studio, camera, frames)


def distance_to_silhouette(camera, mask, *, margin=None, cover=None):
    """Each pixel's distance (pixels) to the nearest silhouette pixel of one camera's mask.

    Parameters
    ----------
    camera : reebkin.camera.Camera
        The camera the mask belongs to (its image size is checked).
    mask : (height, width) array
        Nonzero on the person.
    margin : int, optional
        Only the window of the silhouette's bounding box grown by `margin`
        pixels (clipped to the image): the distances there are exact, since
        the window holds every silhouette pixel, and cost a fraction of the
        whole image's. None: the whole image (unless `cover` is given).
    cover : (k, 2) int64, optional
        Image (row, column) cells the window must hold besides the
        silhouette (those to be looked up); its margin is then `margin` or 0.

    Returns
    -------
    table : (h, w) float32 or None
        0 on the silhouette; None when the mask has no silhouette pixel.
    corner : (2,) int64
        Image row and column of ``table[0, 0]`` (zeros for the whole image).

    Raises
    ------
    ValueError
        When the mask is not the camera's image size.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> cam = SimpleNamespace(id="c", width=4, height=1)
    >>> table, corner = distance_to_silhouette(cam, np.array([[1, 0, 0, 0]]))
    >>> table.tolist(), corner.tolist()
    ([[0.0, 1.0, 2.0, 3.0]], [0, 0])
    >>> distance_to_silhouette(cam, np.array([[0, 0, 1, 0]]), margin=1)[0].tolist()
    [[1.0, 0.0, 1.0]]
    >>> distance_to_silhouette(cam, np.array([[0, 1, 0, 0]]), cover=np.array([[0, 3]]))[0].tolist()
    [[0.0, 1.0, 2.0]]
    >>> distance_to_silhouette(cam, np.zeros((1, 4)))[0] is None
    True
    """
    mask = np.asarray(mask)
    if mask.shape != (camera.height, camera.width):
        raise ValueError(f"camera '{camera.id}': mask {mask.shape} is not (height, width) "
                         f"({camera.height}, {camera.width})")
    corner = np.zeros(2, dtype=np.int64)
    # Non-zero pixels get their distance to the nearest zero one: the background is 1, the person 0.
    background = (mask == 0).view(np.uint8)
    if background.all():
        return None, corner
    if margin is not None or cover is not None:
        rows = np.flatnonzero(~background.all(axis=1))
        cols = np.flatnonzero(~background.all(axis=0))
        lo, hi = np.array([rows[0], cols[0]]), np.array([rows[-1], cols[-1]])
        if cover is not None and len(cover):
            cover = np.asarray(cover, dtype=np.int64).reshape(-1, 2)
            lo, hi = np.minimum(lo, cover.min(axis=0)), np.maximum(hi, cover.max(axis=0))
        grow = margin or 0
        corner = np.maximum(lo - grow, 0).astype(np.int64)
        background = background[corner[0]:hi[0] + grow + 1, corner[1]:hi[1] + grow + 1]
    return cv2.distanceTransform(background, cv2.DIST_L2, cv2.DIST_MASK_PRECISE), corner
