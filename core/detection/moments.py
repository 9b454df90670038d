"""Large blobs measured on their crops: cost set by the number of lamps, not by their size.

A big, soft lamp (filmed close, at 4K, or defocused with a coloured halo) covers thousands of
pixels. sparse.py measures small blobs pixel by pixel with numpy, all blobs at once; a blob of
more than LARGE_AREA pixels is cut out of the mosaic instead (regions.find_blobs_in) and measured
here with a few OpenCV calls on its crop:

- centroid: the image moments (cv2.moments) of its pixels' weights above the threshold, at
  full resolution: the same weighted centroid as the pixel-by-pixel sums, to rounding;
- area: its pixel count (OpenCV's statistics);
- hue and the split of overlapping lamps (split.split_by_hue on the hues of its coloured
  pixels), found by OpenCV's 8-bit HSV: on a reduced grid of every step-th pixel of every
  step-th row when it has many, step chosen from its area before any conversion, so that
  about SAMPLE_AREA of its pixels or more remain (step 1, every pixel, up to 4 * SAMPLE_AREA).
"""
from __future__ import annotations

import math

import cv2
import numpy as np

from ..settings import Settings
from .batch_split import first_split_by_hue
from .hue import hsv, mean_hues
from .split import MIN_SPLIT_PIXELS, split_by_hue, split_hue_classes

#: A blob of more pixels than this is measured on its crop (measure_large).
LARGE_AREA = 400
#: The reduced grid keeps at least about this many of a large blob's pixels.
SAMPLE_AREA = 1000


def grid_step(count: int) -> int:
    """The reduced grid's step for a blob of this many pixels: at least 1, about
    sqrt(count / SAMPLE_AREA)."""
    return max(1, math.isqrt(int(count) // SAMPLE_AREA))


def measure_large(crops, origins: np.ndarray, areas: np.ndarray, threshold: int,
                  settings: Settings):
    """(centroids (k, 2), coloured pixels (k,), mean hues (k,), pieces) of k large blobs.

    crops: (bgr, gray, inside) of each blob's box, whose top-left pixel is origins[i] (x, y) in
    the frame; inside: its pixels; areas: their pixel counts. A centroid is weighted by
    intensity above the threshold if settings.weighted_centroid (NaN otherwise: the caller
    keeps the plain mean). Coloured pixels: those of the reduced grid times step squared (0: no
    colour, its hue NaN). pieces maps a blob that splits (its index in crops) to [(hue, (x, y),
    area)] per lamp, as sparse.py's split blobs. The hues of all blobs are converted, averaged
    and tested for a split at once (batch_split.first_split_by_hue); split.py's own code runs
    only on the blobs that split, and on Otsu near-ties.
    """
    count = len(crops)
    xy = np.full((count, 2), np.nan)
    low = (0, int(255 * settings.min_saturation) - 1, int(255 * settings.min_hue_value) - 1)
    steps, grids, samples = np.ones(count, np.int64), [], []
    for i, (bgr, gray, inside) in enumerate(crops):
        inside8 = inside.view(np.uint8)
        if settings.weighted_centroid:
            weight = np.zeros_like(gray)            # above the threshold everywhere inside
            cv2.subtract(gray, threshold, dst=weight, mask=inside8)
            m = cv2.moments(weight)
            xy[i] = (m["m10"] / m["m00"], m["m01"] / m["m00"])
        steps[i] = step = grid_step(areas[i])
        if step > 1:
            bgr, inside8 = bgr[::step, ::step], inside8[::step, ::step]
        # OpenCV's 8-bit HSV (V the largest channel, S rounded) finds the pixels that may be
        # coloured; hue.hsv's exact test runs on those only, all blobs' in one row.
        maybe = cv2.bitwise_and(cv2.inRange(cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV), low,
                                            (255, 255, 255)), inside8).view(bool)
        grids.append(maybe)
        samples.append(bgr[maybe])                  # raster order
    xy += origins
    sizes = np.array([len(p) for p in samples], np.int64)
    pieces: dict = {}
    if not sizes.sum():
        return xy, np.zeros(count), np.full(count, np.nan), pieces
    hue, sat, value = (c[0] for c in hsv(np.concatenate(samples).reshape(1, -1, 3)))
    blob = np.repeat(np.arange(count), sizes)
    chosen = (sat >= settings.min_saturation) & (value >= settings.min_hue_value)
    blob, hue, sat = blob[chosen], hue[chosen], sat[chosen]
    n = np.bincount(blob, minlength=count)
    mean_hue = mean_hues(blob, hue, sat, count)
    mean_hue[n == 0] = np.nan
    candidate = n >= MIN_SPLIT_PIXELS
    splits, tie = np.zeros(count, bool), np.zeros(count, bool)
    high = np.full(len(hue), -1, np.int8)
    if candidate.any():
        index = np.cumsum(candidate) - 1
        pick = candidate[blob]
        splits[candidate], tie[candidate], high[pick] = first_split_by_hue(
            hue[pick], index[blob[pick]], int(candidate.sum()), settings)
    chosen_ends = np.cumsum(sizes)
    hue_ends = np.cumsum(n)
    for i in np.flatnonzero(splits | tie).tolist():
        a, b = hue_ends[i] - n[i], hue_ends[i]
        coloured = np.zeros(grids[i].shape, bool)
        coloured[grids[i]] = chosen[chosen_ends[i] - sizes[i]:chosen_ends[i]]
        found = (split_hue_classes(hue[a:b], coloured, high[a:b] == 1, settings, 0)
                 if splits[i] else split_by_hue(hue[a:b], coloured, settings))
        if found is not None:
            step, (x0, y0), share = steps[i], origins[i], float(areas[i]) / (b - a)
            out = []
            for piece_hue, piece in found:
                py, px = np.nonzero(piece)
                out.append((piece_hue, (step * px.mean() + x0, step * py.mean() + y0),
                            share * piece.sum()))
            pieces[i] = out
    return xy, n * steps ** 2, mean_hue, pieces
