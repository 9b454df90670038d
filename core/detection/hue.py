"""Hue on the colour circle: a patch's HSV, distances and means of hues, and Otsu's split of a
set of hues into two classes (paper 3.5, Fig. 6)."""
from __future__ import annotations

import cv2
import numpy as np

#: A lamp candidate shows at least this many pixels of clear colour (its halo).
MIN_COLOURED_PIXELS = 3


def hsv(patch: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue (degrees, 0..360), saturation and value (0..1) of a BGR uint8 patch, float32 each."""
    channels = cv2.cvtColor(patch.astype(np.float32) / 255.0, cv2.COLOR_BGR2HSV)
    return channels[..., 0], channels[..., 1], channels[..., 2]


def circular_mean_deg(angles: np.ndarray, weights: np.ndarray | None = None) -> float:
    """Mean of angles in degrees on the circle, in [0, 360); NaN for no angles."""
    if angles.size == 0:
        return float("nan")
    rad = np.deg2rad(angles)
    w = np.ones_like(rad) if weights is None else weights
    mean = np.rad2deg(np.arctan2((w * np.sin(rad)).sum(), (w * np.cos(rad)).sum()))
    return float(mean % 360.0)


def mean_hues(blob: np.ndarray, hue: np.ndarray, weight: np.ndarray, count: int) -> np.ndarray:
    """Weighted circular mean (degrees, [0, 360)) of the hues of each of count blobs, at once
    (circular_mean_deg of each; blob: each hue's blob), (count,)."""
    rad = np.deg2rad(hue)
    mean_hue = np.rad2deg(np.arctan2(np.bincount(blob, weights=weight * np.sin(rad),
                                                 minlength=count),
                                     np.bincount(blob, weights=weight * np.cos(rad),
                                                 minlength=count)))
    mean_hue %= 360.0
    return mean_hue


def hue_distance(a, b):
    """Distance between hues in degrees on the circle (0..180); works on arrays."""
    d = np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)) % 360.0
    return np.minimum(d, 360.0 - d)


def hue_offset(a, b):
    """The signed turn from hue b to hue a in degrees, in [-180, 180); works on arrays."""
    return (np.asarray(a, dtype=float) - np.asarray(b, dtype=float) + 180.0) % 360.0 - 180.0


def hue_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """hue_distance of hues in [0, 360], without its modulo (the same values, faster)."""
    d = np.abs(np.subtract(a, b, dtype=np.float64))
    return np.minimum(d, 360.0 - d)


def hue_span(hues: np.ndarray) -> int:
    """Whole degrees from the first to the last occupied whole degree of some hues, the short
    way round (past the widest empty stretch of the circle): 0 for hues in one degree, or none."""
    counts = _degree_counts(hues)
    if not counts.any():
        return 0
    return 359 - _widest_empty_run(counts)[1]


def _degree_counts(hues: np.ndarray) -> np.ndarray:
    """How many hues round to each whole degree, (360,)."""
    return np.bincount(np.round(hues).astype(int) % 360, minlength=360)


def _widest_empty_run(counts: np.ndarray) -> tuple[int, int]:
    """(start, length) of the longest run of empty degrees of counts round the circle (the first
    of equally long ones); (0, 0) when no degree is empty. counts holds at least one hue."""
    empty = counts == 0
    if not empty.any():
        return 0, 0
    doubled = np.concatenate([empty, empty]).astype(np.int8)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], doubled, [0]])))
    starts, ends = edges[::2], edges[1::2]
    longest = int(np.argmax(ends - starts))
    return int(starts[longest]), int(ends[longest] - starts[longest])


def otsu_hue_classes(hues: np.ndarray) -> tuple[float, float, float, np.ndarray]:
    """Split a set of hues in two by Otsu's discriminant-analysis threshold (paper 3.5, Fig. 6).

    Hue is circular, so the hues are first rotated to put the widest empty stretch of the circle
    at 0 degrees. Returns (threshold, mode_low, mode_high, is_high): the threshold and each class's
    most frequent hue in degrees (unrotated), and which hues fall in the upper class.
    """
    start, length = _widest_empty_run(_degree_counts(hues))
    origin = (start + length // 2) % 360
    rotated = (hues - origin) % 360.0
    levels = np.round(rotated * (255.0 / 360.0)).astype(np.uint8).reshape(-1, 1)
    level_t, _ = cv2.threshold(levels, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    is_high = levels[:, 0] > level_t
    threshold = level_t * 360.0 / 255.0
    binned = np.round(rotated).astype(int) % 360

    def mode(sel):
        if not sel.any():
            return float("nan")
        return float((np.argmax(np.bincount(binned[sel], minlength=360)) + origin) % 360)

    return float((threshold + origin) % 360), mode(~is_high), mode(is_high), is_high
