"""The sparse region finder gives the same detections as detect's full-frame pass."""
import cv2
import numpy as np
import pytest

from lampcap.core import regions
from lampcap.core.detect import (_hsv, _split_by_hue, binarise, curvature_threshold, detect,
                                 intensity, intensity_histogram)
from lampcap.core.lamps import LAMPS
from lampcap.core.settings import Settings
from lampcap.core.synth.camera import Camera
from lampcap.core.synth.render import RenderStyle, render_frame

from test_detect import far_apart, standing_lamps


def camera(width, height):
    return Camera(position=(0.0, -4.0, 1.0), look=(0.0, 1.0, 0.0), fov_y_deg=40.0, width=width,
                  height=height)


def assert_same(a, b):
    assert len(a.xy) == len(b.xy)
    np.testing.assert_allclose(a.xy, b.xy, atol=1e-9)
    np.testing.assert_allclose(a.area, b.area, atol=1e-9)
    np.testing.assert_allclose(a.hue, b.hue, atol=1e-3)
    np.testing.assert_array_equal(a.split, b.split)


@pytest.mark.parametrize("size", [(320, 240), (640, 480), (1280, 720), (962, 541)])
@pytest.mark.parametrize("seed", [0, 1])
def test_sparse_detection_equals_the_full_frame_pass(size, seed):
    rng = np.random.default_rng(seed)
    lamps = standing_lamps() + rng.normal(0.0, 0.02, (15, 3))
    image, _ = render_frame(camera(*size), lamps, rng=rng)
    threshold = curvature_threshold(intensity_histogram(intensity(image)))
    settings = Settings()
    assert_same(detect(image, settings, threshold, sparse=False),
                detect(image, settings, threshold))


@pytest.mark.parametrize("pair", [("elbow.R", "elbow.L"), ("head", "neck")])
def test_sparse_detection_splits_overlapping_lamps_the_same_way(pair):
    lamps = np.full((15, 3), 50.0)
    a, b = LAMPS.index(pair[0]), LAMPS.index(pair[1])
    lamps[a] = [0.0, 0.0, 1.0]
    lamps[b] = [0.035, 0.0, 1.005]
    image, _ = render_frame(camera(1280, 720), lamps, style=RenderStyle(body=False),
                            rng=np.random.default_rng(6))
    full = detect(image, Settings(), 4, sparse=False)
    assert full.split.all() and len(full.xy) == 2
    assert_same(full, detect(image, Settings(), 4))


def test_lamps_at_the_frame_edges_and_speckle():
    """Components touching the frame's edges, noise specks and a white light."""
    rng = np.random.default_rng(3)
    lamps = np.full((15, 3), 50.0)
    lamps[:12] = far_apart(12, spacing=0.45)
    image, _ = render_frame(camera(640, 480), lamps, style=RenderStyle(body=False), rng=rng)
    image[0:12, 300:318] = (0, 60, 250)        # a coloured lamp cut by the top edge
    image[470:480, 0:14] = (250, 90, 0)        # and one in the bottom-left corner
    image[200:260, 632:640] = (40, 250, 40)    # and one cut by the right edge
    speckle = rng.random(image.shape[:2]) < 0.002
    image[speckle] = 200
    image[100:110, 100:110] = 220               # colourless
    for threshold in (4, 20):
        assert_same(detect(image, Settings(), threshold, sparse=False),
                    detect(image, Settings(), threshold))


def test_blobs_are_the_full_frame_components_in_opencv_order():
    rng = np.random.default_rng(7)
    image, _ = render_frame(camera(960, 720), standing_lamps(), rng=rng)
    gray = intensity(image)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(binarise(gray, 4), connectivity=8)
    big = [k for k in range(1, count) if stats[k, 4] >= 20]
    found = regions.find_blobs(image, 4, 20)
    assert found.count == len(big)
    np.testing.assert_array_equal(found.box, stats[big, :4])
    np.testing.assert_array_equal(found.area, stats[big, 4])
    for k, label in enumerate(big):
        ys, xs = np.nonzero(labels == label)
        sel = found.blob == k
        np.testing.assert_array_equal(found.x[sel], xs)
        np.testing.assert_array_equal(found.y[sel], ys)


@pytest.mark.parametrize("shape", [(1080, 1920, 3), (480, 640, 3), (241, 322, 3), (5, 7, 3),
                                   (100, 101)])
def test_lattice_is_every_third_pixel(shape):
    frame = np.random.default_rng(0).integers(0, 256, shape, dtype=np.uint8)
    np.testing.assert_array_equal(regions.lattice(frame), frame[::3, ::3])


def test_regions_cover_every_lattice_hit_of_a_kept_cluster():
    rng = np.random.default_rng(1)
    image, _ = render_frame(camera(1280, 720), standing_lamps(), rng=rng)
    boxes = regions.regions_of_interest(image, 4, 1)
    hits = np.argwhere(intensity(image[::3, ::3]) > 4) * 3
    inside = np.zeros(len(hits), bool)
    for x0, y0, x1, y1 in boxes:
        inside |= ((hits[:, 1] >= x0) & (hits[:, 1] < x1) & (hits[:, 0] >= y0)
                   & (hits[:, 0] < y1))
    assert inside.all()


def test_merge_boxes_leaves_no_overlap():
    boxes = np.array([[0, 0, 10, 10], [5, 5, 20, 20], [30, 30, 40, 40], [19, 0, 31, 2]])
    merged = regions.merge_boxes(boxes)
    assert len(merged) == 2
    assert [0, 0, 31, 20] in merged.tolist() and [30, 30, 40, 40] in merged.tolist()


def test_vectorised_split_test_agrees_with_detect():
    """may_split_by_hue decides as detect._split_by_hue's first level does, blob by blob."""
    rng = np.random.default_rng(4)
    settings = Settings()
    hues, blob, expected = [], [], []
    cases = [rng.normal(140, 4, 200), np.concatenate([rng.normal(140, 4, 200),
                                                      rng.normal(172, 4, 150)]),
             np.concatenate([rng.normal(355, 3, 100), rng.normal(180, 3, 100)]),
             np.concatenate([rng.normal(90, 5, 300), rng.normal(150, 5, 20)]),
             rng.uniform(0, 360, 50), np.full(30, 12.0)]
    for k, h in enumerate(cases):
        h = (h % 360).astype(np.float32)
        hues.append(h)
        blob.append(np.full(len(h), k))
        expected.append(_split_by_hue(h, np.ones(len(h), bool), settings) is not None)
    got = regions.may_split_by_hue(np.concatenate(hues), np.concatenate(blob), len(cases),
                                   settings)
    np.testing.assert_array_equal(got, expected)
    assert got[1] and got[2] and not got[0]


def test_no_lamps_no_detections():
    image = np.zeros((720, 1280, 3), np.uint8)
    assert len(detect(image, Settings(), 10).xy) == 0
    assert _hsv(image[:1, :1])[0].shape == (1, 1)
