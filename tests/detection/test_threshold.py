"""The binarisation threshold (paper 3.3, Fig. 4): between the room and the lamps."""
import numpy as np

from lampcap.core.detection.threshold import (binarise, curvature_threshold, frame_threshold,
                                              intensity, intensity_histogram, sampled_threshold)
from lampcap.core.synth.render import render_frame

from rendered_lamps import camera, standing_lamps

CAMERA = camera(320, 240)


def test_curvature_threshold_sits_between_room_and_lamps():
    image, _ = render_frame(CAMERA, standing_lamps(), rng=np.random.default_rng(0))
    gray = intensity(image)
    t = curvature_threshold(intensity_histogram(gray))
    room = np.percentile(gray, 99.0)         # the room and noise: 99% of the pixels
    assert room - 5 <= t <= 40, t
    # Binarised at T, nothing but the lamps' discs is left: 15 lamps, about 30 px each.
    assert 15 * 10 < binarise(gray, t).sum() < 15 * 80


def test_curvature_threshold_on_a_known_histogram():
    """A steep background peak falling into a flat tail: T is at the foot of the fall, past the
    room's noise floor (4 sigmas above its level: 5 + 4 * 2)."""
    levels = np.arange(256)
    hist = 1e5 * np.exp(-0.5 * ((levels - 5) / 2.0) ** 2) + 2.0
    t = curvature_threshold(hist)
    assert 13 <= t <= 16


def test_threshold_leaves_a_faint_body_dark():
    """Compressed footage: a narrow room peak (no noise left), a faint body 4 levels above it
    (12% of the frame) and lamps far brighter. T stays above the body's glow."""
    levels = np.arange(256)
    hist = (6e4 * np.exp(-0.5 * ((levels - 1) / 0.5) ** 2)
            + 9e3 * np.exp(-0.5 * ((levels - 5) / 1.0) ** 2) + 4.0)
    t = curvature_threshold(hist)
    assert 9 <= t <= 20, t


def test_the_histogram_counts_every_level_as_bincount_does():
    gray = np.random.default_rng(4).integers(0, 256, (241, 333), dtype=np.uint8)
    gray[:100] = 7                                      # one level holding a third of them
    hist = intensity_histogram(gray)
    assert hist.dtype == np.float64 and hist.shape == (256,)
    np.testing.assert_array_equal(hist, np.bincount(gray.ravel(), minlength=256))


def test_a_sampled_threshold_is_within_a_level_of_the_whole_frames():
    """Measured on every other pixel of every other row at 1080p, on the whole of smaller
    frames."""
    big, _ = render_frame(camera(1920, 1080), standing_lamps(), rng=np.random.default_rng(1))
    assert abs(sampled_threshold(big) - frame_threshold(big)) <= 1
    small, _ = render_frame(camera(640, 480), standing_lamps(), rng=np.random.default_rng(2))
    assert sampled_threshold(small) == frame_threshold(small)
