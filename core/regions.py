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
#: Frames with at most this many pixels are labelled whole (640x480 and up go sparse).
FULL_FRAME_PIXELS = 320 * 240


class Blob(NamedTuple):
    """One component of the opened mask, as detect's full-frame pass labels it.

    x0, y0 is the top-left of its box in the frame; inside its box's boolean pixels; bgr and
    gray the frame's and the intensity's pixels over the same box; area its pixel count;
    centroid its plain mean (x, y) in frame pixels.
    """

    x0: int
    y0: int
    inside: np.ndarray
    bgr: np.ndarray
    gray: np.ndarray
    area: int
    centroid: tuple[float, float]


def blobs(frame: np.ndarray, threshold: int, min_area: float) -> list[Blob]:
    """Components of detect.binarise(intensity(frame), threshold) with at least min_area pixels.

    The same set, in the same order, as a full-frame cv2.connectedComponentsWithStats
    (8-connected), found sparsely on large frames.
    """
    if frame.shape[0] * frame.shape[1] <= FULL_FRAME_PIXELS:
        return _full_frame_blobs(frame, threshold, min_area)
    found = _sparse_blobs(frame, threshold, min_area)
    found.sort(key=_scan_order)
    return found


def _scan_order(blob: Blob) -> tuple[int, int]:
    """Where OpenCV's block-based labelling (2x2 blocks, row by row) first meets the blob.

    Its labels number the components in the order of the first 2x2 block (aligned to even rows
    and columns) that holds one of their pixels.
    """
    rows = blob.inside[:1] if blob.y0 % 2 else blob.inside[:2]
    first = int(np.flatnonzero(rows.any(axis=0))[0])
    return blob.y0 // 2, (blob.x0 + first) // 2


def _component_blobs(region: np.ndarray, threshold: int, min_area: float, ox: int, oy: int,
                     keep_box=None) -> list[Blob]:
    """Components of one region (a view of the frame at ox, oy), optionally only whole ones."""
    gray = _detect.intensity(region)
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(
        _detect.binarise(gray, threshold), connectivity=8)
    found = []
    for label in np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= min_area) + 1:
        x, y, w, h, n = (int(v) for v in stats[label])
        if keep_box is not None:
            left, top, right, bottom = keep_box
            if x < left or y < top or x + w > right or y + h > bottom:
                continue  # cut by the region's edge: its own region sees it whole
        cx, cy = centroids[label]
        found.append(Blob(ox + x, oy + y, labels[y:y + h, x:x + w] == label,
                          region[y:y + h, x:x + w], gray[y:y + h, x:x + w], n,
                          (float(cx) + ox, float(cy) + oy)))
    return found


def _full_frame_blobs(frame, threshold, min_area) -> list[Blob]:
    return _component_blobs(frame, threshold, min_area, 0, 0)


def lattice_clusters(frame: np.ndarray, threshold: int, min_hits: int) -> np.ndarray:
    """Boxes (x0, y0, x1, y1) in frame pixels of the clusters of lattice hits, (k, 4) int.

    Only clusters of at least min_hits hits; each box spans its hits' lattice points.
    """
    lattice = _detect.intensity(np.ascontiguousarray(frame[::STEP, ::STEP]))
    _, hits = cv2.threshold(lattice, threshold, 1, cv2.THRESH_BINARY)
    count, _, stats, _ = cv2.connectedComponentsWithStats(hits, connectivity=8)
    stats = stats[1:]
    stats = stats[stats[:, cv2.CC_STAT_AREA] >= min_hits]
    x0, y0 = stats[:, 0] * STEP, stats[:, 1] * STEP
    x1 = (stats[:, 0] + stats[:, 2] - 1) * STEP
    y1 = (stats[:, 1] + stats[:, 3] - 1) * STEP
    return np.stack([x0, y0, x1, y1], axis=1).astype(int)


def _sparse_blobs(frame, threshold, min_area) -> list[Blob]:
    height, width = frame.shape[:2]
    min_hits = max(1, math.ceil(min_area / PIXELS_PER_HIT))
    inner = REGION_MARGIN - 2   # a whole component stays this far from an inner region edge
    found, seen = [], set()
    for cx0, cy0, cx1, cy1 in lattice_clusters(frame, threshold, min_hits):
        x0, y0 = max(cx0 - REGION_MARGIN, 0), max(cy0 - REGION_MARGIN, 0)
        x1, y1 = min(cx1 + REGION_MARGIN + 1, width), min(cy1 + REGION_MARGIN + 1, height)
        keep = (0 if x0 == 0 else inner, 0 if y0 == 0 else inner,
                (x1 - x0) - (0 if x1 == width else inner),
                (y1 - y0) - (0 if y1 == height else inner))
        for blob in _component_blobs(frame[y0:y1, x0:x1], threshold, min_area, x0, y0, keep):
            key = (blob.x0, blob.y0, blob.inside.shape, blob.area)
            if key not in seen:
                seen.add(key)
                found.append(blob)
    return found


def detect_sparse(frame: np.ndarray, settings: Settings, threshold: int) -> Detection:
    """detect.detect(frame, settings, threshold), measured sparsely and all blobs at once."""
    scale = settings.scale(frame.shape[0])
    found = blobs(frame, threshold, settings.min_lamp_area * scale * scale)
    if not found:
        return _detection([], [], [], [])
    ys, xs, bgr, gray, starts = [], [], [], [], []
    start = 0
    for blob in found:
        y, x = np.nonzero(blob.inside)
        ys.append(y + blob.y0)
        xs.append(x + blob.x0)
        bgr.append(blob.bgr[y, x])
        gray.append(blob.gray[y, x])
        starts.append(start)
        start += len(y)
    ys, xs = np.concatenate(ys), np.concatenate(xs)
    bgr, gray = np.concatenate(bgr), np.concatenate(gray)
    starts = np.asarray(starts)
    hue, sat, value = _detect._hsv(bgr.reshape(-1, 1, 3))
    hue, sat, value = hue[:, 0], sat[:, 0], value[:, 0]
    coloured = (sat >= settings.min_saturation) & (value >= settings.min_hue_value)
    n_coloured = np.add.reduceat(coloured.astype(np.int64), starts)
    # Saturation-weighted circular mean of the coloured hues (detect.circular_mean_deg).
    w = np.where(coloured, sat, 0.0).astype(np.float64)
    rad = np.deg2rad(hue.astype(np.float64))
    mean_hue = np.rad2deg(np.arctan2(np.add.reduceat(w * np.sin(rad), starts),
                                     np.add.reduceat(w * np.cos(rad), starts))) % 360.0
    may_split = may_split_by_hue(hue, coloured, np.repeat(np.arange(len(found)), np.diff(
        np.append(starts, len(hue)))), len(found), settings) & (n_coloured >= 8)
    if settings.weighted_centroid:
        weight = gray.astype(np.float64) - threshold
        total = np.add.reduceat(weight, starts)
        cx = np.add.reduceat(weight * xs, starts) / total
        cy = np.add.reduceat(weight * ys, starts) / total
    else:
        cx = np.array([b.centroid[0] for b in found])
        cy = np.array([b.centroid[1] for b in found])
    out_xy, out_area, out_hue, out_split = [], [], [], []
    for k, blob in enumerate(found):
        if n_coloured[k] < _detect.MIN_COLOURED_PIXELS:
            continue  # no colour: sensor noise, a reflection or a white light, not a lamp
        pieces = _split(blob, settings) if may_split[k] else None
        if pieces is None:
            out_xy.append((cx[k], cy[k]))
            out_area.append(float(blob.area))
            out_hue.append(float(mean_hue[k]))
            out_split.append(False)
            continue
        for piece_hue, piece_xy, piece_area in pieces:
            out_xy.append(piece_xy)
            out_area.append(piece_area)
            out_hue.append(piece_hue)
            out_split.append(True)
    return _detection(out_xy, out_area, out_hue, out_split)


def may_split_by_hue(hue: np.ndarray, coloured: np.ndarray, blob: np.ndarray, count: int,
                     settings: Settings) -> np.ndarray:
    """Which blobs detect._split_by_hue would split at its first level, all blobs at once, (count,).

    hue (float32 degrees), coloured (bool) and blob (index) per pixel. The same steps as
    detect.split_hues_otsu and detect._split_by_hue on each blob's coloured hues: rotate the
    widest empty stretch of the circle to 0, Otsu's threshold on the rotated hues as 0-255
    levels, each class's most frequent whole degree, then the gap and peak-ratio tests. Blobs
    this says True for go through detect's own split, which decides.
    """
    h = hue[coloured].astype(np.float32)
    b = blob[coloured]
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


def _split(blob: Blob, settings: Settings):
    """detect's hue split of one blob: [(hue, (x, y), area)] per lamp, or None for one lamp."""
    hues, sat, value = _detect._hsv(blob.bgr)
    coloured = blob.inside & (sat >= settings.min_saturation) & (value >= settings.min_hue_value)
    blob_hues = hues[coloured]
    pieces = _detect._split_by_hue(blob_hues, coloured, settings)
    if pieces is None:
        return None
    out = []
    for mean_hue, piece in pieces:
        ys, xs = np.nonzero(piece)
        out.append((mean_hue, (xs.mean() + blob.x0, ys.mean() + blob.y0),
                    float(blob.area) * piece.sum() / coloured.sum()))
    return out


def _detection(xy, area, hue, split) -> Detection:
    return Detection(xy=np.asarray(xy, dtype=float).reshape(-1, 2),
                     area=np.asarray(area, dtype=float), hue=np.asarray(hue, dtype=float),
                     split=np.asarray(split, dtype=bool))
