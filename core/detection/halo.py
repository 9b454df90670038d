"""The colour of an overexposed lamp, from its halo.

A bright lamp filmed close, or one brighter than the rest (issue 13's lamps are 0.5-1.5x as
bright as each other), burns out to a white core: under H.264 its pixels above the threshold
hold almost no clear colour (the walk's front shoulder.R at 640x360: at most 1 of its 18-26
pixels is clearly coloured (settings.min_saturation and min_hue_value) over frames 11-24), and
detection's colour test would drop it as a white light. Its colour is still there, faint but
steady, in the dim pixels of the core's rim and the ring just outside it (there, 7-11 pixels of
saturation 0.15-0.5 and hues 75-100 for its 92). A colourless blob with a white core takes the
hue of those faint pixels when there are enough of them and they agree; a white light, a
reflection or sensor noise shows no such steady hue and stays dropped.
"""
from __future__ import annotations

import cv2
import numpy as np

from .hue import MIN_COLOURED_PIXELS, circular_mean_deg, hsv

#: A blob burns out when its brightest pixel's intensity is at least this (of 255).
WHITE_CORE = 200
#: How far outside the blob (px) its halo is looked for.
HALO_PX = 2
#: A faint pixel of the core's rim or halo: saturation and HSV value at least these...
FAINT_SATURATION, FAINT_VALUE = 0.15, 0.12
#: ...and their hues agree: the length of their saturation-weighted mean direction, 0..1.
MIN_AGREEMENT = 0.9
_RING_KERNEL = np.ones((2 * HALO_PX + 1, 2 * HALO_PX + 1), np.uint8)


def halo_hue(frame: np.ndarray, inside: np.ndarray, x0: int, y0: int, peak: float) -> float | None:
    """The hue (degrees) of a colourless blob burnt out to a white core, or None when it is no
    burnt-out lamp.

    inside: the blob's pixels in its box, whose top-left corner is (x0, y0) in the BGR frame;
    peak: its brightest pixel's intensity (at least WHITE_CORE for a burnt-out lamp). The faint
    pixels (FAINT_SATURATION, FAINT_VALUE) of the blob and its HALO_PX-px ring give the hue,
    saturation-weighted, if there are MIN_COLOURED_PIXELS of them and they agree (MIN_AGREEMENT).
    """
    if peak < WHITE_CORE:
        return None
    h, w = inside.shape
    top, left = max(0, y0 - HALO_PX), max(0, x0 - HALO_PX)
    bottom = min(frame.shape[0], y0 + h + HALO_PX)
    right = min(frame.shape[1], x0 + w + HALO_PX)
    mask = np.zeros((bottom - top, right - left), np.uint8)
    mask[y0 - top:y0 - top + h, x0 - left:x0 - left + w] = inside
    near = cv2.dilate(mask, _RING_KERNEL) > 0
    hues, sat, value = hsv(frame[top:bottom, left:right])
    faint = near & (sat >= FAINT_SATURATION) & (value >= FAINT_VALUE)
    if np.count_nonzero(faint) < MIN_COLOURED_PIXELS:
        return None
    rad, weight = np.deg2rad(hues[faint]), sat[faint]
    agreement = np.hypot((weight * np.sin(rad)).sum(), (weight * np.cos(rad)).sum()) / weight.sum()
    return circular_mean_deg(hues[faint], weight) if agreement >= MIN_AGREEMENT else None


def burnt_out_hues(frames, found, n_coloured: np.ndarray, mean_hue: np.ndarray) -> None:
    """halo_hue for the sparse pass: each colourless blob of found (a regions.Blobs of frames)
    that is a burnt-out lamp gets, in place, its halo's hue in mean_hue and MIN_COLOURED_PIXELS
    in n_coloured (so that it is kept as a lamp). Costs one comparison of the blobs when every
    blob shows colour, and a pass over the colourless blobs' pixels for their peaks otherwise."""
    colourless = n_coloured < MIN_COLOURED_PIXELS
    if not colourless.any():
        return
    large = np.zeros(found.count, bool) if found.large is None else found.large
    peak = np.zeros(found.count, np.uint8)
    pick = np.flatnonzero(colourless[found.blob])
    np.maximum.at(peak, found.blob[pick], found.gray[pick])
    crops = dict(zip(np.flatnonzero(large).tolist(), found.crops))
    for k in np.flatnonzero(colourless & large).tolist():
        _, gray, inside = crops[k]
        peak[k] = gray[inside].max()
    burnt = colourless & (peak >= WHITE_CORE)
    if not burnt.any():
        return
    pick = pick[burnt[found.blob[pick]]]
    pick = pick[np.argsort(found.blob[pick], kind="stable")]
    ends = np.searchsorted(found.blob[pick], np.arange(found.count + 1))
    for k in np.flatnonzero(burnt).tolist():
        x0, y0, w, h = (int(v) for v in found.box[k])
        if large[k]:
            inside = crops[k][2]
        else:
            pixels = pick[ends[k]:ends[k + 1]]
            inside = np.zeros((h, w), bool)
            inside[found.y[pixels] - y0, found.x[pixels] - x0] = True
        hue = halo_hue(frames[int(found.frame[k])], inside, x0, y0, float(peak[k]))
        if hue is not None:
            n_coloured[k], mean_hue[k] = MIN_COLOURED_PIXELS, hue
