"""A frame's intensity, its histogram and the binarisation threshold (paper 3.3, Fig. 4).

intensity (HSI's I) -> histogram -> threshold at the point of maximum curvature, never below the
room's noise and a faintly lit body (room_floor) -> binarise with speckle removed.
"""
from __future__ import annotations

import math

import cv2
import numpy as np

_THIRDS = np.full((1, 3), 1.0 / 3.0, dtype=np.float32)
#: Share of a frame's pixels that are dark (the room, the body) at the very least: lamps and their
#: halos never cover more than 3% of a frame.
DARK_SHARE = 0.97
#: The foot is looked for within this many levels past the walk's start: a bright window or
#: screen (a bump high in the histogram) must not pull T up to its own foot.
FOOT_SEARCH_LEVELS = 64
#: The threshold walk starts at least this many noise sigmas above the room's level...
NOISE_FLOOR_SIGMAS = 4.0
#: ...and at least this share of the way from the room's level up to the lamps' (the level of
#: the brightest LAMP_CORE_SHARE of a frame's pixels): lamps are far brighter than a faintly lit
#: body, which compression brightens and smears between them.
ROOM_MARGIN_SHARE = 0.05
LAMP_CORE_SHARE = 1e-4
#: The 3x3 square of the opening that removes speckle (binarise), also the dilation that closes
#: gaps of a pixel within a lamp's coloured ring (split.split_by_place).
OPEN_KERNEL = np.ones((3, 3), np.uint8)


def intensity(frame: np.ndarray) -> np.ndarray:
    """HSI intensity I = (R + G + B) / 3 of a BGR uint8 frame, as uint8."""
    if frame.ndim == 2:
        return frame
    return cv2.transform(frame, _THIRDS).reshape(frame.shape[:2])


#: cv2.calcHist counts in float32, exact up to 2**24 pixels a level: frames up to this size.
_EXACT_HIST_PIXELS = 2 ** 24


def intensity_histogram(gray: np.ndarray) -> np.ndarray:
    """Counts of each intensity level 0..255 (uint8 gray)."""
    if gray.size > _EXACT_HIST_PIXELS:
        return np.bincount(gray.ravel(), minlength=256).astype(np.float64)
    # OpenCV's histogram: the same counts as np.bincount's, four times faster at 1080p.
    return cv2.calcHist([gray], [0], None, [256], [0, 256]).ravel().astype(np.float64)


def histogram_curvature(hist: np.ndarray) -> np.ndarray:
    """Curvature of the histogram drawn as a curve, per intensity level.

    The curve is y(x) with x the intensity level (0..255) and y the count as a fraction of the
    highest count, lightly smoothed; k = y'' / (1 + y'^2)^(3/2) by central differences. Positive k
    is a bend that turns upward: largest at the foot of the dark background's peak, where its steep
    fall meets the long flat tail of the few lamp pixels (whose counts are tiny on this scale).
    """
    y = hist / max(float(hist.max()), 1.0)
    y = np.convolve(np.pad(y, 2, mode="edge"), np.array([1, 4, 6, 4, 1]) / 16.0, mode="valid")
    dy = np.gradient(y)
    d2y = np.gradient(dy)
    return d2y / (1.0 + dy * dy) ** 1.5


def curvature_threshold(hist: np.ndarray) -> int:
    """The binarisation threshold T of paper 3.3 (Fig. 4).

    Walking from the histogram's maximum toward brighter levels, T is the level where the
    histogram curve bends most sharply (largest positive curvature): the foot of the dark
    pixels' peak, before the lamps. The walk starts past the level below which DARK_SHARE of
    the pixels lie, so a dimly lit body (a second dark peak next to the room's) is not mistaken
    for the foot: lamps never cover more than a few percent of a frame. T is at least
    room_floor: a faint body only a little above the room's level would otherwise stay above T
    and join the lamps touching it into one blob (large frames, strong compression).
    """
    cumulative = np.cumsum(hist)
    bulk = int(np.searchsorted(cumulative, DARK_SHARE * cumulative[-1]))
    start = max(int(np.argmax(hist)), min(bulk, noise_floor(hist) + FOOT_SEARCH_LEVELS))
    if start >= 254:
        return 254
    curvature = histogram_curvature(hist)
    foot = int(start + 1 + np.argmax(curvature[start + 1:start + 1 + FOOT_SEARCH_LEVELS]))
    return min(max(foot, room_floor(hist)), 254)


def room_floor(hist: np.ndarray) -> int:
    """The lowest threshold that leaves the room and a faintly lit body dark, from the histogram.

    The larger of noise_floor (the room's noise) and the room's level plus ROOM_MARGIN_SHARE of
    the way up to the lamps' level. Compression removes the sensor noise that noise_floor
    measures, but it also spreads a dim body's light into the gaps between stacked lamps (a
    side view's neck, shoulder and elbow); lamps are many times brighter than that glow.
    """
    mode = int(np.argmax(hist))
    above = np.cumsum(hist[::-1])[::-1]        # pixels at or above each level
    lamps = int(np.flatnonzero(above >= LAMP_CORE_SHARE * above[0])[-1])
    margin = int(round(mode + ROOM_MARGIN_SHARE * max(lamps - mode, 0)))
    return max(noise_floor(hist), margin)


def noise_floor(hist: np.ndarray) -> int:
    """The room's level plus NOISE_FLOOR_SIGMAS times its noise, from the histogram's dark peak.

    The noise is the peak's half width at half height on its dark side (mirrored: the bright
    side holds the body and the lamps), as a Gaussian's sigma, at least one level.
    """
    mode = int(np.argmax(hist))
    below = np.flatnonzero(hist[:mode + 1] < 0.5 * hist[mode])
    half_width = mode - int(below[-1]) if below.size else mode
    sigma = max(half_width / 1.1774, 1.0)
    return int(round(mode + NOISE_FLOOR_SIGMAS * sigma))


def binarise(gray: np.ndarray, threshold: int) -> np.ndarray:
    """Foreground mask (uint8 0/1) of pixels brighter than the threshold, with speckle removed."""
    mask = (gray > threshold).astype(np.uint8)
    return cv2.morphologyEx(mask, cv2.MORPH_OPEN, OPEN_KERNEL)


def frame_threshold(frame: np.ndarray) -> int:
    """The binarisation threshold of one BGR frame: curvature_threshold of its intensity
    histogram (a take's first frame gives its threshold)."""
    return curvature_threshold(intensity_histogram(intensity(frame)))


#: sampled_threshold measures a frame's histogram on about this many of its pixels at least.
SAMPLE_PIXELS = 500_000


def sampled_threshold(frame: np.ndarray) -> int:
    """frame_threshold measured on every s-th pixel of every s-th row of a large frame (s from
    SAMPLE_PIXELS: 2 at 1080p, 4 at 4K, 1 up to 1280x720), for a quarter to a sixteenth of its
    cost: the histogram keeps its shape, and the threshold is within a level of the whole
    frame's (1080p takes). For thresholds that are compared, not detected at
    (opening.steady_threshold)."""
    height, width = frame.shape[:2]
    step = max(1, math.isqrt(height * width // SAMPLE_PIXELS))
    if step > 1:
        frame = cv2.resize(frame, (-(-width // step), -(-height // step)),
                           interpolation=cv2.INTER_NEAREST)
    return frame_threshold(frame)
