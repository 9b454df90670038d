"""Lamp detection that works only where the lamps are (the fast path of detect.detect).

detect.detect's full-frame pass converts every pixel to intensity, opens and labels the whole
mask, and then measures each blob in a Python loop. This module gives the SAME detections (the
same components, centroids, areas, hues and splits) for a fraction of the work:

1. One cheap intensity pass on a lattice: every STEP-th pixel of every STEP-th row (1/9 of the
   frame for STEP 3). A component that survives the opening (3x3) is a union of 3x3 squares of
   bright pixels, and every 3x3 square holds exactly one lattice point, so every component that
   can become a lamp leaves lattice hits; its hits are 8-connected on the lattice.
2. Connected components of the small lattice mask ("clusters"). A kept component of area A owns
   at least A / 25 hits (each hit accounts for the pixels of the 5x5 box around it), so a cluster
   with fewer than ceil(min_area / 25) hits cannot hold a lamp and is skipped: that drops the
   sensor's speckle before any full-resolution work.
3. Around each remaining cluster, a region of interest (its box plus REGION_MARGIN pixels): the
   full-resolution intensity, threshold, opening and labelling of detect.binarise run there only.
   A component is kept only if it is whole (it stays REGION_MARGIN - 2 pixels clear of a region
   edge that is not a frame edge: pixels nearer an edge may differ from a full-frame opening),
   and once (regions may overlap).
4. Every kept blob is measured at once, with per-blob sums (np.add.reduceat) over their pixels:
   colour test, intensity-weighted centroid, saturation-weighted circular mean hue. Only a blob
   whose coloured hues span at least settings.split_min_hue_gap degrees can hold two lamps (the
   Otsu split compares two hues of the blob); those few go through detect's own hue split.

Small frames (at most FULL_FRAME_PIXELS) skip steps 1-3: one full-frame labelling costs less
than many small regions there; step 4 is shared.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import cv2
import numpy as np

from . import detect as _detect
from .settings import Settings
from .types import Detection

#: Lattice step of the first pass: 3 is the largest that hits every 3x3 square (the opening's).
STEP = 3
#: Pixels of the 5x5 box around a lattice hit that the hit accounts for (see the module doc).
PIXELS_PER_HIT = 25
#: Border of a region around a cluster: 2 px for the component's own extent beyond its hits,
#: 3 px so the opening (which looks 2 px away) is exact and the inexact rim never touches it.
REGION_MARGIN = 5
#: Lattice points per side of a tile, the unit of the clusters (9x9 pixels for STEP 3).
TILE = 3
#: Frames with at most this many pixels are labelled whole (640x480 and up go sparse).
FULL_FRAME_PIXELS = 320 * 240


class Blobs(NamedTuple):
    """The components of one frame's opened mask with at least min_area pixels, pixel by pixel.

    Blobs are numbered in the order detect's full-frame cv2.connectedComponentsWithStats
    labels them; each blob's pixels are in raster order.
    """

    box: np.ndarray       # (k, 4) int: x0, y0, width, height in frame pixels
    area: np.ndarray      # (k,) int pixels
    centroid: np.ndarray  # (k, 2) plain mean (x, y)
    blob: np.ndarray      # (N,) int: the blob of each pixel
    x: np.ndarray         # (N,) int frame column
    y: np.ndarray         # (N,) int frame row
    bgr: np.ndarray       # (N, 3) uint8
    gray: np.ndarray      # (N,) uint8 intensity

    @property
    def count(self) -> int:
        """Number of blobs."""
        return len(self.area)


def find_blobs(frame: np.ndarray, threshold: int, min_area: float, bright: int = 0,
               min_bright: int = 0) -> Blobs:
    """Components of detect.binarise(intensity(frame), threshold) with at least min_area pixels.

    The same components, in the same order, as a full-frame cv2.connectedComponentsWithStats
    (8-connected); found sparsely (module docstring) on frames larger than FULL_FRAME_PIXELS.
    Components with fewer than min_bright pixels of intensity >= bright are left out (a lamp
    shows clearly coloured pixels, which are bright: detect_sparse asks for them).
    """
    height, width = frame.shape[:2]
    if height * width <= FULL_FRAME_PIXELS:
        boxes = np.array([[0, 0, width, height]])
        inner = 0
    else:
        boxes = regions_of_interest(frame, threshold,
                                    max(1, math.ceil(min_area / PIXELS_PER_HIT)))
        inner = REGION_MARGIN - 2   # a whole component stays this far from an inner edge
    parts, stats, seen = [], [], set()
    for x0, y0, x1, y1 in boxes:
        region = frame[y0:y1, x0:x1]
        gray = _detect.intensity(region)
        _, labels, st, centroids = cv2.connectedComponentsWithStats(
            _detect.binarise(gray, threshold), connectivity=8)
        big = np.flatnonzero(st[1:, cv2.CC_STAT_AREA] >= min_area) + 1
        if min_bright > 0 and len(big):
            lit = np.bincount(labels[gray >= bright], minlength=len(st))
            big = big[lit[big] >= min_bright]
        left = 0 if x0 == 0 else inner
        top = 0 if y0 == 0 else inner
        right = (x1 - x0) - (0 if x1 == width else inner)
        bottom = (y1 - y0) - (0 if y1 == height else inner)
        for label in big:
            x, y, w, h, n = (int(v) for v in st[label])
            if x < left or y < top or x + w > right or y + h > bottom:
                continue  # cut by the region's edge: a region of its own sees it whole
            key = (x + x0, y + y0, w, h, n)
            if key in seen:
                continue  # regions may overlap
            seen.add(key)
            ys, xs = np.nonzero(labels[y:y + h, x:x + w] == label)
            ys += y
            xs += x
            parts.append((np.full(len(ys), len(stats)), xs + x0, ys + y0, region[ys, xs],
                          gray[ys, xs]))
            stats.append((x + x0, y + y0, w, h, n, centroids[label, 0] + x0,
                          centroids[label, 1] + y0))
    if not stats:
        empty = np.zeros(0, np.int64)
        return Blobs(np.zeros((0, 4), np.int64), empty, np.zeros((0, 2)), empty, empty, empty,
                     np.zeros((0, 3), np.uint8), np.zeros(0, np.uint8))
    stats = np.array(stats)
    box = stats[:, :4].astype(np.int64)
    # OpenCV's block-based labelling (2x2 blocks aligned to even rows and columns, row by row)
    # numbers components in the order of the first block that holds one of their pixels.
    block_row = box[:, 1] // 2
    first_x = np.array([xs[ys < 2 * r + 2].min() for (_, xs, ys, _, _), r in zip(parts, block_row)])
    order = np.lexsort((first_x // 2, block_row))
    parts = [parts[k] for k in order]
    rank = np.arange(len(order))
    blob = np.concatenate([np.full(len(p[0]), r) for p, r in zip(parts, rank)])
    xs, ys, bgr, gray = (np.concatenate(c) for c in list(zip(*parts))[1:])
    return Blobs(box[order], stats[order, 4].astype(np.int64), stats[order, 5:7], blob, xs, ys,
                 bgr, gray)


def lattice(frame: np.ndarray) -> np.ndarray:
    """frame[::STEP, ::STEP] as a contiguous array, sampled by cv2.resize (nearest) where it can."""
    height, width = frame.shape[:2]
    h3, w3 = height // STEP * STEP, width // STEP * STEP
    if h3 == 0 or w3 == 0:
        return np.ascontiguousarray(frame[::STEP, ::STEP])
    # Nearest-neighbour resize by an exact integer factor samples pixels 0, STEP, 2 STEP, ...
    grid = cv2.resize(frame[:h3, :w3], (w3 // STEP, h3 // STEP), interpolation=cv2.INTER_NEAREST)
    if grid.ndim < frame.ndim:
        grid = grid.reshape(grid.shape + (1,))
    if w3 < width:      # one more lattice column (at w3) beyond the resized part
        grid = np.concatenate([grid, frame[:h3:STEP, w3:w3 + 1]], axis=1)
    if h3 < height:     # and one more lattice row (at h3)
        grid = np.concatenate([grid, frame[h3:h3 + 1, ::STEP]], axis=0)
    return grid.reshape((grid.shape[0], grid.shape[1]) + frame.shape[2:])


def regions_of_interest(frame: np.ndarray, threshold: int, min_hits: int) -> np.ndarray:
    """Boxes (x0, y0, x1, y1), ends excluded, where full-resolution labelling must look, (k, 4).

    Lattice hits are counted per tile of TILE x TILE lattice points; 8-connected occupied tiles
    form clusters (each a union of the hits' own clusters, so no lamp is lost), clusters with
    fewer than min_hits hits are dropped, and the box of each other one, grown by
    REGION_MARGIN, is a region; overlapping regions are merged.
    """
    height, width = frame.shape[:2]
    _, hits = cv2.threshold(_detect.intensity(lattice(frame)), threshold, 255,
                            cv2.THRESH_BINARY)
    rows, cols = -(-hits.shape[0] // TILE), -(-hits.shape[1] // TILE)
    hits = cv2.copyMakeBorder(hits, 0, rows * TILE - hits.shape[0], 0,
                              cols * TILE - hits.shape[1], cv2.BORDER_CONSTANT, value=0)
    # An exact integer shrink with INTER_AREA is the mean of each tile: 255 * hits / TILE^2.
    mean = cv2.resize(hits, (cols, rows), interpolation=cv2.INTER_AREA)
    per_tile = np.rint(mean * (TILE * TILE / 255.0)).astype(np.int64)
    count, tiles, stats, _ = cv2.connectedComponentsWithStats(
        (per_tile > 0).astype(np.uint8), connectivity=8)
    enough = np.bincount(tiles.ravel(), weights=per_tile.ravel(), minlength=count) >= min_hits
    enough[0] = False
    x, y, w, h = (stats[enough, k].astype(int) * (STEP * TILE) for k in range(4))
    return merge_boxes(np.stack([np.maximum(x - REGION_MARGIN, 0), np.maximum(y - REGION_MARGIN, 0),
                                 np.minimum(x + w + REGION_MARGIN, width),
                                 np.minimum(y + h + REGION_MARGIN, height)], axis=1))


def merge_boxes(boxes: np.ndarray) -> np.ndarray:
    """Overlapping boxes (x0, y0, x1, y1; ends excluded) replaced by the box around them, (k, 4).

    Fewer regions means fewer OpenCV calls; each component is still labelled whole once.
    """
    merged = [list(b) for b in boxes]
    changed = True
    while changed:
        changed = False
        out = []
        for box in merged:
            for other in out:
                if (box[0] < other[2] and other[0] < box[2]
                        and box[1] < other[3] and other[1] < box[3]):
                    other[:] = [min(box[0], other[0]), min(box[1], other[1]),
                                max(box[2], other[2]), max(box[3], other[3])]
                    changed = True
                    break
            else:
                out.append(box)
        merged = out
    return np.array(merged, dtype=int).reshape(-1, 4)


def detect_sparse(frame: np.ndarray, settings: Settings, threshold: int) -> Detection:
    """detect.detect(frame, settings, threshold), found sparsely and measured all blobs at once."""
    scale = settings.scale(frame.shape[0])
    # A coloured pixel has HSV value >= min_hue_value, so intensity >= a third of that.
    bright = int(math.ceil(settings.min_hue_value * 255.0 - 1e-6)) // 3
    found = find_blobs(frame, threshold, settings.min_lamp_area * scale * scale, bright,
                       _detect.MIN_COLOURED_PIXELS)
    count, blob = found.count, found.blob
    if count == 0:
        return _detection([], [], [], [])
    hue, sat, value = (c[:, 0] for c in _detect._hsv(found.bgr.reshape(-1, 1, 3)))
    coloured = (sat >= settings.min_saturation) & (value >= settings.min_hue_value)
    n_coloured = np.bincount(blob, weights=coloured, minlength=count)
    # Saturation-weighted circular mean of the coloured hues (detect.circular_mean_deg).
    cb, ch, cw = blob[coloured], np.deg2rad(hue[coloured]), sat[coloured]
    mean_hue = np.rad2deg(np.arctan2(np.bincount(cb, weights=cw * np.sin(ch), minlength=count),
                                     np.bincount(cb, weights=cw * np.cos(ch), minlength=count)))
    mean_hue %= 360.0
    # Only a blob whose coloured hues span the split gap can split (the split compares two of
    # its hues, rounded to whole degrees): the rest skip the Otsu test.
    spread = np.zeros(count)
    np.maximum.at(spread, cb, _detect.hue_distance(hue[coloured], mean_hue[cb]))
    candidate = (n_coloured >= 8) & (2.0 * spread + 1.0 + 1e-6 >= settings.split_min_hue_gap)
    may_split = np.zeros(count, bool)
    if candidate.any():
        index = np.cumsum(candidate) - 1
        pick = coloured & candidate[blob]
        may_split[candidate] = may_split_by_hue(hue[pick], index[blob[pick]],
                                                int(candidate.sum()), settings)
    if settings.weighted_centroid:
        weight = found.gray.astype(np.float64) - threshold
        total = np.bincount(blob, weights=weight, minlength=count)
        cx = np.bincount(blob, weights=weight * found.x, minlength=count) / total
        cy = np.bincount(blob, weights=weight * found.y, minlength=count) / total
    else:
        cx, cy = found.centroid[:, 0], found.centroid[:, 1]
    starts = np.searchsorted(blob, np.arange(count + 1))
    out_xy, out_area, out_hue, out_split = [], [], [], []
    for k in range(count):
        if n_coloured[k] < _detect.MIN_COLOURED_PIXELS:
            continue  # no colour: sensor noise, a reflection or a white light, not a lamp
        pieces = None
        if may_split[k]:
            span = slice(starts[k], starts[k + 1])
            pieces = _split(found.box[k], found.area[k], found.x[span], found.y[span],
                            hue[span], coloured[span], settings)
        if pieces is None:
            out_xy.append((cx[k], cy[k]))
            out_area.append(float(found.area[k]))
            out_hue.append(float(mean_hue[k]))
            out_split.append(False)
            continue
        for piece_hue, piece_xy, piece_area in pieces:
            out_xy.append(piece_xy)
            out_area.append(piece_area)
            out_hue.append(piece_hue)
            out_split.append(True)
    return _detection(out_xy, out_area, out_hue, out_split)


def _split(box, area, xs, ys, hue, coloured, settings: Settings):
    """detect's hue split of one blob: [(hue, (x, y), area)] per lamp, or None for one lamp."""
    x0, y0, w, h = (int(v) for v in box)
    mask = np.zeros((h, w), bool)
    mask[ys[coloured] - y0, xs[coloured] - x0] = True
    pieces = _detect._split_by_hue(hue[coloured], mask, settings)
    if pieces is None:
        return None
    out = []
    for mean_hue, piece in pieces:
        py, px = np.nonzero(piece)
        out.append((mean_hue, (px.mean() + x0, py.mean() + y0),
                    float(area) * piece.sum() / mask.sum()))
    return out


def may_split_by_hue(hue: np.ndarray, blob: np.ndarray, count: int,
                     settings: Settings) -> np.ndarray:
    """Which blobs detect._split_by_hue would split at its first level, all blobs at once, (count,).

    hue (float32 degrees) and blob (index) of each coloured pixel. The same steps as
    detect.split_hues_otsu and detect._split_by_hue on each blob's coloured hues: rotate the
    widest empty stretch of the circle to 0, Otsu's threshold on the rotated hues as 0-255
    levels, each class's most frequent whole degree, then the gap and peak-ratio tests. Blobs
    this says True for go through detect's own split, which decides.
    """
    h = hue.astype(np.float32)
    b = blob
    bins = 360
    counts = np.bincount(b * bins + np.round(h).astype(int) % bins,
                         minlength=count * bins).reshape(count, bins)
    # Origin: the middle of the first longest run of empty bins, on the doubled circle.
    empty = np.concatenate([counts == 0, counts == 0], axis=1)
    index = np.arange(2 * bins)
    last_full = np.maximum.accumulate(np.where(empty, -1, index[None, :]), axis=1)
    run = np.where(empty, index[None, :] - last_full, 0)          # run length ending here
    ends = empty & ~np.concatenate([empty[:, 1:], np.zeros((count, 1), bool)], axis=1)
    run_at_end = np.where(ends, run, 0)
    best_end = np.argmax(run_at_end, axis=1)
    length = run_at_end[np.arange(count), best_end]
    start = best_end - length + 1
    origin = np.where(empty.any(axis=1), (start + length // 2) % bins, 0)
    rotated = (h - origin[b].astype(np.float32)) % np.float32(360.0)
    levels = np.round(rotated * np.float32(255.0 / 360.0)).astype(np.uint8)
    threshold = _otsu_levels(levels, b, count)
    high = levels > threshold[b]
    binned = np.round(rotated).astype(int) % bins
    per_class = np.bincount((2 * b + high) * bins + binned, minlength=2 * count * bins)
    per_class = per_class.reshape(count, 2, bins)
    present = per_class.any(axis=2)
    modes = (np.argmax(per_class, axis=2) + origin[:, None]) % bins       # (count, 2)
    gap_ok = _detect.hue_distance(modes[:, 0], modes[:, 1]) >= settings.split_min_hue_gap
    near = _detect.hue_distance(h, modes[b, high.astype(int)]) <= 5.0
    peaks = np.bincount(2 * b + high, weights=near, minlength=2 * count).reshape(count, 2)
    ratio_ok = peaks.min(axis=1) >= _detect.SPLIT_PEAK_RATIO * peaks.max(axis=1)
    return present.all(axis=1) & gap_ok & ratio_ok


def _otsu_levels(levels: np.ndarray, blob: np.ndarray, count: int) -> np.ndarray:
    """Otsu's threshold of each blob's uint8 levels, as cv2.threshold(THRESH_OTSU) finds it."""
    hist = np.bincount(blob * 256 + levels, minlength=count * 256).reshape(count, 256)
    hist = hist.astype(np.float64)
    total = np.maximum(hist.sum(axis=1, keepdims=True), 1.0)
    p = hist / total
    i = np.arange(256, dtype=np.float64)
    q1 = np.cumsum(p, axis=1)
    q2 = 1.0 - q1
    mu = (p * i).sum(axis=1, keepdims=True)
    cum_mu = np.cumsum(p * i, axis=1)
    eps = np.finfo(np.float32).eps
    valid = (np.minimum(q1, q2) >= eps) & (np.maximum(q1, q2) <= 1.0 - eps)
    with np.errstate(divide="ignore", invalid="ignore"):
        mu1 = cum_mu / q1
        mu2 = (mu - cum_mu) / q2
        sigma = np.where(valid, q1 * q2 * (mu1 - mu2) ** 2, -1.0)
    best = np.argmax(sigma, axis=1)
    # All levels invalid (one level only): OpenCV keeps threshold 0.
    return np.where(sigma.max(axis=1) > 0, best, 0)


def _detection(xy, area, hue, split) -> Detection:
    return Detection(xy=np.asarray(xy, dtype=float).reshape(-1, 2),
                     area=np.asarray(area, dtype=float), hue=np.asarray(hue, dtype=float),
                     split=np.asarray(split, dtype=bool))
