"""A lamp burnt out to a white core is found by the hue of its faint halo (halo.py); a white
light without one is still dropped."""
import cv2
import numpy as np
import pytest

from lampcap.core.detection.detect import detect
from lampcap.core.detection.hue import hsv, hue_distance
from lampcap.core.detection.moments import LARGE_AREA
from lampcap.core.settings import Settings
from lampcap.core.synth.render import hue_to_bgr

from rendered_lamps import assert_same

THRESHOLD = 20
#: Where each light is drawn, (x, y) in a 320x240 frame.
BURNT, WHITE, NOISY = (100.3, 120.6), (200.7, 80.2), (240.4, 170.5)


def _light(image, centre, glow, hue=None, rng=None, sigma=1.5, gain=6.0):
    """A light whose core burns out to white (255 * gain at its centre) with a glow around it:
    `glow` levels of the lamp's hue at the centre, falling off 2.5 times slower than the core;
    rng: the glow of a random hue in each 4x4 block instead (a white light on colour noise)."""
    ys, xs = np.indices(image.shape[:2])
    r2 = (xs - centre[0]) ** 2 + (ys - centre[1]) ** 2
    image += (255.0 * gain * np.exp(-0.5 * r2 / sigma ** 2))[..., None]
    if rng is None:
        colour = hue_to_bgr(np.array(hue))
    else:
        blocks = rng.uniform(0.0, 360.0, (image.shape[0] // 4, image.shape[1] // 4))
        colour = hue_to_bgr(blocks.repeat(4, axis=0).repeat(4, axis=1))
    image += (glow * np.exp(-0.5 * r2 / (2.5 * sigma) ** 2))[..., None] * colour


def _chroma_420(bgr):
    """The colour halved in resolution as H.264 (4:2:0) keeps it."""
    ycc = cv2.cvtColor(bgr, cv2.COLOR_BGR2YCrCb)
    h, w = bgr.shape[:2]
    for c in (1, 2):
        small = cv2.resize(ycc[..., c], (w // 2, h // 2), interpolation=cv2.INTER_AREA)
        ycc[..., c] = cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)
    return cv2.cvtColor(ycc, cv2.COLOR_YCrCb2BGR)


def _frame(seed, hue, glow):
    """A dark 320x240 frame with a burnt-out lamp of this hue and glow at BURNT, a white light
    at WHITE and a white light on strong colour noise at NOISY."""
    rng = np.random.default_rng(seed)
    image = np.full((240, 320, 3), 3.0)
    _light(image, BURNT, glow, hue)
    _light(image, WHITE, 0.0, 0.0)
    _light(image, NOISY, 40.0, rng=rng)
    image += rng.normal(0.0, 2.0, image.shape)
    return _chroma_420(np.clip(image, 0, 255).astype(np.uint8))


def _coloured_pixels(image, centre, settings):
    """The clearly coloured pixels (settings.min_saturation, min_hue_value) above THRESHOLD
    within 6 px of centre: what the colour test counts."""
    x, y = int(round(centre[0])), int(round(centre[1]))
    patch = image[y - 6:y + 7, x - 6:x + 7]
    _, sat, value = hsv(patch)
    bright = patch.mean(axis=2) >= THRESHOLD
    return int((bright & (sat >= settings.min_saturation)
                & (value >= settings.min_hue_value)).sum())


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("hue", [92.0, 215.0, 340.0])
@pytest.mark.parametrize("glow", [20.0, 30.0])
def test_a_burnt_out_lamp_is_found_by_its_halo_and_white_lights_are_not(seed, hue, glow):
    settings = Settings()
    image = _frame(seed, hue, glow)
    assert _coloured_pixels(image, BURNT, settings) < 3     # colourless by the plain test
    full = detect(image, settings, THRESHOLD, sparse=False)
    assert len(full.xy) == 1                                 # the white lights are dropped
    assert np.linalg.norm(full.xy[0] - BURNT) < 0.2
    assert hue_distance(full.hue[0], hue) < 8.0
    assert_same(full, detect(image, settings, THRESHOLD))    # the sparse pass finds the same


def test_a_white_light_beside_nothing_stays_dropped_at_any_brightness():
    """No glow: whatever its brightness (a reflection, a white lamp), nothing is found."""
    for gain in (0.5, 1.0, 3.0, 12.0):
        image = np.full((240, 320, 3), 3.0)
        _light(image, WHITE, 0.0, 0.0, gain=gain)
        image += np.random.default_rng(4).normal(0.0, 2.0, image.shape)
        image = _chroma_420(np.clip(image, 0, 255).astype(np.uint8))
        assert len(detect(image, Settings(), THRESHOLD, sparse=False).xy) == 0
        assert len(detect(image, Settings(), THRESHOLD).xy) == 0


def test_a_large_burnt_out_lamp_is_found_the_same_by_both_passes():
    """A lamp filmed close (over 1000 px, measured on its crop by the sparse pass) burnt out to
    white: almost none of its pixels is clearly coloured, and both passes find it at its hue."""
    settings = Settings()
    image = np.full((240, 320, 3), 3.0)
    _light(image, BURNT, 25.0, 340.0, sigma=6.0)
    image += np.random.default_rng(5).normal(0.0, 2.0, image.shape)
    image = _chroma_420(np.clip(image, 0, 255).astype(np.uint8))
    _, sat, value = hsv(image)
    bright = image.mean(axis=2) >= THRESHOLD
    assert bright.sum() > LARGE_AREA
    assert (bright & (sat >= settings.min_saturation)
            & (value >= settings.min_hue_value)).sum() < 3     # colourless by the plain test
    full = detect(image, settings, THRESHOLD, sparse=False)
    assert len(full.xy) == 1 and np.linalg.norm(full.xy[0] - BURNT) < 0.2
    assert hue_distance(full.hue[0], 340.0) < 8.0
    assert_same(full, detect(image, settings, THRESHOLD))
