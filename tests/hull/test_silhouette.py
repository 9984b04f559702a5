import json
import logging

import cv2
import numpy as np
import pytest

from reebkin.cli import main
from reebkin.errors import ReebkinError
from reebkin.hull import SilhouetteExtractor, SilhouetteParams, extract_silhouette, read_camera_frames
from reebkin.params import from_mapping

H, W = 240, 320
# Pixel noise of the synthetic camera (grey levels); well below noise_level.
NOISE_SIGMA = 3.0


def _background(seed=0):
    """A textured plate: smooth random colour blotches plus a faint checkerboard."""
    rng = np.random.default_rng(seed)
    blotches = cv2.GaussianBlur(rng.uniform(0, 1, (H, W, 3)).astype(np.float32), (0, 0), 6)
    blotches = (blotches - blotches.min()) / (blotches.max() - blotches.min())
    v, u = np.mgrid[0:H, 0:W]
    checker = (((u // 16) + (v // 16)) % 2)[..., None] * 25.0
    return np.clip(70 + 120 * blotches + checker, 0, 255)


def _scene(seed=0):
    """(background plate, image, object mask): a shaded ball with an arm, and its soft shadow."""
    rng = np.random.default_rng(seed + 1)
    bg = _background(seed)
    v, u = np.mgrid[0:H, 0:W].astype(np.float64)
    ball = (u - 150) ** 2 + (v - 110) ** 2 <= 55 ** 2
    arm = (np.abs(v - 110) <= 4) & (u >= 200) & (u <= 280)        # 9 px wide limb
    obj = ball | arm
    # Lambertian shading of a sphere lit from the upper left: 0.25..1.
    nx, ny = (u - 150) / 55, (v - 110) / 55
    nz = np.sqrt(np.clip(1 - nx ** 2 - ny ** 2, 0, 1))
    shade = np.where(ball, np.clip(0.25 + 0.75 * (-0.5 * nx - 0.5 * ny + 0.7 * nz), 0.25, 1.0), 0.8)
    colour = np.array([40.0, 60.0, 210.0])                          # BGR red, off the plate's greys
    # Soft shadow on the floor below-right: darkening down to 0.5 with a blurred edge.
    shadow = ((u - 190) / 80) ** 2 + ((v - 200) / 25) ** 2 <= 1
    darken = 1 - 0.5 * cv2.GaussianBlur(shadow.astype(np.float32), (0, 0), 5)
    img = bg * darken[..., None]
    img = np.where(obj[..., None], colour * shade[..., None], img)
    noisy = lambda x: np.clip(x + rng.normal(0, NOISE_SIGMA, x.shape), 0, 255).astype(np.uint8)
    return noisy(bg), noisy(img), obj


def _iou(mask, truth):
    m = mask > 0
    return (m & truth).sum() / (m | truth).sum()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_shaded_object_with_soft_shadow(seed):
    bg, img, obj = _scene(seed)
    mask = extract_silhouette(img, bg)
    assert mask.dtype == np.uint8 and set(np.unique(mask)) <= {0, 255}
    assert _iou(mask, obj) > 0.98


def test_shadow_alone_is_background():
    bg, img, obj = _scene()
    ext = SilhouetteExtractor(bg)
    v, u = np.mgrid[0:H, 0:W]
    shadow_core = (((u - 190) / 70) ** 2 + ((v - 205) / 15) ** 2 <= 1) & ~obj
    # Noise tails flip a few raw pixels; the opening removes them all.
    assert shadow_core.sum() > 500 and ext.classify(img)[shadow_core].mean() < 0.15
    assert not ext.extract(img)[shadow_core].any()


def test_darker_than_any_shadow_is_foreground():
    bg = np.full((40, 40, 3), 150, np.uint8)
    img = bg.copy()
    img[10:30, 10:30] = 30                # same grey chroma, alpha 0.2 < brightness_low
    mask = extract_silhouette(img, bg)
    assert mask[10:30, 10:30].all() and mask.sum() // 255 == 400


@pytest.mark.parametrize("rim_px, area", [(1, 20 * 20), (0, 22 * 22)])
def test_chroma_bleed_rim(rim_px, area):
    bg = np.full((60, 60, 3), 120, np.uint8)
    img = bg.copy()
    img[19:41, 19:41] = (100, 130, 110)       # 1-px ring: another colour, the plate's luma (120.6)
    img[20:40, 20:40] = (30, 200, 30)         # subject
    img[5:12, 45:55] = (100, 130, 110)        # an isoluminant blob keeps its inside, loses its rim
    mask = extract_silhouette(img, bg, params=SilhouetteParams(rim_px=rim_px, min_blob_px=0)) > 0
    assert mask[19:41, 19:41].sum() == area
    assert mask[5:12, 45:55].sum() == (5 * 8 if rim_px else 7 * 10)


@pytest.mark.parametrize("seed", [0, 1])
def test_rim_trim_undoes_jpeg_chroma_subsampling(seed):
    bg, img, obj = _scene(seed)
    jpeg = lambda x: cv2.imdecode(cv2.imencode(".jpg", x, [cv2.IMWRITE_JPEG_QUALITY, 75])[1], 1)  # noqa: E731
    bg, img = jpeg(bg), jpeg(img)             # 4:2:0 chroma, as MJPEG and MPEG-4 store it
    trimmed = _iou(extract_silhouette(img, bg), obj)
    assert trimmed > 0.97 and trimmed > 0.02 + _iou(extract_silhouette(img, bg, params=SilhouetteParams(rim_px=0)), obj)


def test_cleanup_speckle_blobs_and_holes():
    bg = np.full((H, W, 3), 120, np.uint8)
    img = bg.copy()
    img[50:190, 60:160] = (30, 200, 30)                           # subject
    img[100:104, 100:104] = bg[0, 0]                              # 16 px false hole: filled
    img[60:110, 170:230] = (30, 200, 30)                          # 3000 px separate subject part
    img[80:90, 190:202] = bg[0, 0]                                # 120 px hole (< max_hole_px): filled
    img[10:16, 280:286] = (30, 200, 30)                           # 36 px blob: dropped
    rng = np.random.default_rng(3)
    img[rng.integers(0, H, 40), rng.integers(200, W, 40)] = 255   # speckle: dropped
    big = img.copy()
    big[80:160, 80:140] = bg[0, 0]                                # 4800 px hole: a real gap, kept
    mask = extract_silhouette(img, bg)
    assert mask[100:104, 100:104].all() and mask[80:90, 190:202].all()
    assert not mask[10:16, 280:286].any()
    assert mask.sum() // 255 == 140 * 100 + 50 * 60
    assert not extract_silhouette(big, bg)[90:150, 90:130].any()


def test_subject_touching_border_kept():
    bg = np.full((60, 60, 3), 120, np.uint8)
    img = bg.copy()
    img[:, :20] = (20, 20, 220)
    mask = extract_silhouette(img, bg, params=SilhouetteParams(min_blob_px=0))
    assert mask[:, :20].all() and not mask[:, 21:].any()


def test_extractor_reused_and_inputs_unchanged():
    bg, img, _ = _scene()
    bg0, img0 = bg.copy(), img.copy()
    ext = SilhouetteExtractor(bg)
    a = ext.extract(img)
    assert not ext.extract(bg).any()
    np.testing.assert_array_equal(ext.extract(img), a)
    np.testing.assert_array_equal(bg, bg0)
    np.testing.assert_array_equal(img, img0)


def _whole_frame_cleanup(raw, p):
    """The clean-up of SilhouetteExtractor.extract applied to the whole frame (reference).

    The rim trim is left out: the test images differ from the plate in luma everywhere.
    """
    from reebkin.hull.silhouette import _disc, _drop_small_components

    mask = raw.astype(np.uint8)
    if p.open_px:
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, _disc(p.open_px))
    r = p.close_px
    mask = cv2.copyMakeBorder(mask, r, r, r, r, cv2.BORDER_CONSTANT, value=0)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, _disc(r))[r:-r, r:-r]
    mask = _drop_small_components(mask, p.min_blob_px)
    return (1 - _drop_small_components(1 - mask, p.max_hole_px + 1, keep_border=True)) * 255


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("close_px", [1, 3])
def test_cleanup_on_subject_box_equals_whole_frame(seed, close_px):
    # Random blobs, holes and specks, some touching the image border.
    rng = np.random.default_rng(seed)
    bg = np.full((90, 120, 3), 120, np.uint8)
    img = bg.copy()
    for _ in range(rng.integers(1, 8)):
        y, x = rng.integers(-10, 90), rng.integers(-10, 120)
        h, w = rng.integers(1, 40, 2)
        img[max(0, y):y + h, max(0, x):x + w] = (20, 200, 30)
    for _ in range(5):
        y, x = rng.integers(0, 90), rng.integers(0, 120)
        img[y:y + rng.integers(1, 12), x:x + rng.integers(1, 12)] = 120
    p = SilhouetteParams(open_px=1, close_px=close_px, min_blob_px=int(rng.integers(0, 60)), max_hole_px=40)
    ext = SilhouetteExtractor(bg, params=p)
    np.testing.assert_array_equal(ext.extract(img), _whole_frame_cleanup(ext.classify(img), p))


@pytest.mark.parametrize("bg_shape, img_shape", [((10, 10, 3), (10, 12, 3)), ((10, 10, 3), (10, 10))])
def test_shape_mismatch(bg_shape, img_shape):
    ext = SilhouetteExtractor(np.zeros(bg_shape, np.uint8))
    with pytest.raises(ValueError, match="does not match"):
        ext.extract(np.zeros(img_shape, np.uint8))


def test_bad_background():
    with pytest.raises(ValueError, match="uint8"):
        SilhouetteExtractor(np.zeros((10, 10, 3)))


def test_params_from_config():
    p = from_mapping(SilhouetteParams, {"chroma_threshold": 0.1}, where="config key 'silhouettes'")
    assert p.chroma_threshold == 0.1 and p.noise_level == SilhouetteParams().noise_level
    with pytest.raises(ReebkinError, match="silhouettes"):
        from_mapping(SilhouetteParams, {"chroma": 0.1}, where="config key 'silhouettes'")


# ---- frame reading and the CLI stage -----------------------------------------

def _dataset(tmp_path, *, kind="images", n_video=None, frames=(3, 4, 5), video="c00.mp4", fourcc="mp4v"):
    bg, img, obj = _scene()
    ds = tmp_path / "ds"
    (ds / "backgrounds").mkdir(parents=True)
    cv2.imwrite(str(ds / "backgrounds" / "c00.png"), bg)
    images = [img, bg, np.roll(img, 20, axis=1)]       # frame 4 is empty
    if kind == "images":
        for f, im in zip(frames, images):
            (ds / "images" / "c00").mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(ds / "images" / "c00" / f"{f:06d}.png"), im)
    else:
        (ds / "videos").mkdir()
        writer = cv2.VideoWriter(str(ds / "videos" / video), cv2.VideoWriter_fourcc(*fourcc), 10, (W, H))
        for im in images[:n_video]:
            writer.write(im)
        writer.release()
    # A video starts at frame 3 here: frame n is its frame index n - video_first_frame.
    extra = {} if kind == "images" else {"video_first_frame": frames[0]}
    (ds / "dataset.json").write_text(json.dumps({"name": "t", "fps": 10, "frames": list(frames),
                                                 "cameras": ["c00"], **extra}))
    return ds, images, obj


def test_read_image_sequence(tmp_path):
    ds, images, _ = _dataset(tmp_path)
    got = list(read_camera_frames(ds, "c00", [3, 4, 5]))
    assert [f for f, _ in got] == [3, 4, 5]
    np.testing.assert_array_equal(got[0][1], images[0])


@pytest.mark.parametrize("video, fourcc", [("c00.mp4", "mp4v"), ("c00.avi", "MJPG"), ("c00.mkv", "FFV1")])
def test_read_video(tmp_path, video, fourcc):
    ds, images, obj = _dataset(tmp_path, kind="video", n_video=3, video=video, fourcc=fourcc)
    got = list(read_camera_frames(ds, "c00", [3, 4, 5]))
    assert len(got) == 3 and got[0][1].shape == (H, W, 3)
    bg = cv2.imread(str(ds / "backgrounds" / "c00.png"))
    assert _iou(extract_silhouette(got[0][1], bg), obj) > 0.97      # survives lossy coding


def test_short_video_names_camera(tmp_path):
    ds, _, _ = _dataset(tmp_path, kind="video", n_video=2)
    with pytest.raises(ReebkinError, match="camera 'c00' video has only 2 frames but frame 5 is its frame 2"):
        list(read_camera_frames(ds, "c00", [3, 4, 5]))


def test_no_source_names_camera(tmp_path):
    ds, _, _ = _dataset(tmp_path)
    with pytest.raises(ReebkinError, match="camera 'c09'"):
        list(read_camera_frames(ds, "c09", [0]))


def test_video_frames_are_addressed_by_number(tmp_path):
    """Frames 4 and 5 of a video from frame 3 are its 2nd and 3rd images, whatever the list holds."""
    ds, images, _ = _dataset(tmp_path, kind="video", n_video=3, video="c00.avi", fourcc="MJPG")
    whole = dict(read_camera_frames(ds, "c00", [3, 4, 5]))
    part = dict(read_camera_frames(ds, "c00", [4, 5]))
    assert sorted(part) == [4, 5]
    for f in (4, 5):
        np.testing.assert_array_equal(part[f], whole[f])
    assert np.abs(part[4].astype(int) - whole[3].astype(int)).mean() > 1.0


def test_cli_silhouettes(tmp_path, caplog):
    ds, images, obj = _dataset(tmp_path)
    out = str(tmp_path / "sil" / "c00" / "{frame}.png")
    with caplog.at_level(logging.WARNING):
        assert main(["silhouettes", "--dataset", str(ds), "--camera", "c00", "--output", out,
                     "--params", '{"min_blob_px": 50}']) == 0
    assert "frame 4: empty silhouette" in caplog.text
    bg = cv2.imread(str(ds / "backgrounds" / "c00.png"))
    for f, im in zip((3, 4, 5), images):
        mask = cv2.imread(out.format(frame=f"{f:06d}"), cv2.IMREAD_UNCHANGED)
        expected = extract_silhouette(im, bg, params=SilhouetteParams(min_blob_px=50))
        np.testing.assert_array_equal(mask, expected)
    assert not list((tmp_path / "sil" / "c00").glob(".*"))          # no temporary left behind


def test_cli_unknown_camera(tmp_path, capsys):
    ds, _, _ = _dataset(tmp_path)
    assert main(["silhouettes", "--dataset", str(ds), "--camera", "c07", "--output", str(tmp_path / "{frame}.png")]) == 2
    assert "camera 'c07' is not listed" in capsys.readouterr().err


@pytest.mark.parametrize("margin", [0, 3, 40])
def test_distance_window_equals_the_whole_images_table_there(margin):
    from types import SimpleNamespace

    from reebkin.hull.silhouette import distance_to_silhouette
    cam = SimpleNamespace(id="c", width=50, height=30)
    mask = np.zeros((30, 50), np.uint8)
    mask[10:14, 20:31] = 255
    mask[18, 12] = 255
    whole, zero = distance_to_silhouette(cam, mask)
    window, corner = distance_to_silhouette(cam, mask, margin=margin)
    assert zero.tolist() == [0, 0]
    assert corner.tolist() == [max(10 - margin, 0), max(12 - margin, 0)]
    h, w = window.shape
    assert (h, w) == (min(18 + margin, 29) - corner[0] + 1, min(30 + margin, 49) - corner[1] + 1)
    # Exact Euclidean distances in both, to float32 rounding.
    np.testing.assert_allclose(window, whole[corner[0]:corner[0] + h, corner[1]:corner[1] + w], rtol=1e-6)


@pytest.mark.parametrize("cover, margin", [([[2, 45]], None), ([[29, 0], [0, 49]], None),
                                           ([[25, 20]], 2), ([], None)])
def test_distance_window_holds_the_cells_to_cover(cover, margin):
    from types import SimpleNamespace

    from reebkin.hull.silhouette import distance_to_silhouette
    cam = SimpleNamespace(id="c", width=50, height=30)
    mask = np.zeros((30, 50), np.uint8)
    mask[10:14, 20:31] = 255
    whole, _ = distance_to_silhouette(cam, mask)
    window, corner = distance_to_silhouette(cam, mask, margin=margin, cover=np.array(cover))
    cells = np.array(cover + [[10, 20], [13, 30]])
    grow = margin or 0
    assert corner.tolist() == np.maximum(cells.min(axis=0) - grow, 0).tolist()
    assert (np.array(window.shape) + corner - 1).tolist() == \
        np.minimum(cells.max(axis=0) + grow, [29, 49]).tolist()
    h, w = window.shape
    np.testing.assert_allclose(window, whole[corner[0]:corner[0] + h, corner[1]:corner[1] + w], rtol=1e-6)
