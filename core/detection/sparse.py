"""Lamp detection that works only where the lamps are (the fast path of detect.detect).

detect.detect's full-frame pass converts every pixel to intensity, opens and labels the whole
mask, and then measures each blob in a Python loop. This module gives the SAME detections (the
same components, centroids, areas, hues and splits) for a fraction of the work, for one frame or
several at once (detect_frames_sparse: one OpenCV call per step for all of them):

1. One cheap pass on a lattice: about every STEP-th pixel of every STEP-th row (1/9 of the
   frame for STEP 3, regions.lattice_points); a lattice point is a hit if one of its channels is
   above the threshold (as every pixel of intensity above it is). A component that survives the
   opening (3x3) is a union of 3x3 squares of bright pixels (cut by the frame's edges there),
   and every such square holds a lattice point, so every component that can become a lamp
   leaves lattice hits, within 2 px of each of its pixels; its hits are 8-connected on the
   lattice.
2. Connected components of the lattice mask ("clusters"). A kept component of area A owns at
   least A / 25 hits (each hit accounts for the pixels of the 5x5 box around it), so a cluster
   with fewer than ceil(min_area / 25) hits cannot hold a lamp and is skipped: that drops the
   sensor's speckle before any full-resolution work.
3. Around each remaining cluster, a region of interest (the box of its hits plus REGION_MARGIN
   pixels). All regions (of all the frames) are copied into one small image, the mosaic
   (mosaic.py), where the full-resolution intensity, threshold, opening and labelling of
   threshold.binarise run once. A component is kept only if it is whole (it stays
   REGION_MARGIN - 2 pixels clear of a region edge that is not a frame edge: pixels nearer an
   edge may differ from a full-frame opening), and once (regions may overlap: a component is
   known by its first 2x2 block). Steps 1-3: regions.find_blobs_in.
4. Every kept blob is measured at once, with per-blob sums (np.bincount) over their pixels:
   colour test, intensity-weighted centroid, saturation-weighted circular mean hue, and the
   first level of the hue split (batch_split.first_split_by_hue: which blobs split, into which
   two classes). split.py's own code runs only on the classes of the few blobs that split (each
   class split again by hue if batch_split.may_split_by_hue says it can, or by place) and on
   Otsu near-ties.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

from ..settings import Settings
from ..values import Detection
from .batch_split import first_split_by_hue, may_split_by_hue
from .halo import burnt_out_hues
from .hue import MIN_COLOURED_PIXELS, hsv, hue_gap, mean_hues
from .moments import LARGE_AREA, measure_large
from . import reduced
from .regions import Blobs, find_blobs_in, frame_regions, min_hits
from .split import (MIN_PLACE_PIXELS, MIN_SPLIT_PIXELS, split_by_hue, split_hue_classes,
                    without_slivers)
from .threshold import OPEN_KERNEL


def detect_frames_sparse(frames: Sequence[np.ndarray], settings: Settings,
                         threshold: int, scale: int = 1) -> list[Detection]:
    """detect.detect(frame, settings, threshold) of each of several BGR frames of one size: found
    sparsely, all frames and blobs measured at once.

    scale 2 or 3: found and measured on the frames reduced by that factor (reduced.py: for big
    lamps), in the full frames' pixels; scale 1: at full resolution, the same detections as
    detect's.
    """
    if len(frames) == 0:
        return []
    if scale == 1:
        return _detect_blobs(frames, settings, threshold, None, LARGE_AREA)
    height, width = frames[0].shape[:2]
    step = reduced.lattice_step(scale)
    boxes = frame_regions(frames, threshold, min_hits(settings.min_area(height), step), step)
    dets = _detect_blobs([reduced.Reduced(f, scale) for f in frames], settings, threshold,
                         reduced.reduced_boxes(boxes, height, width, scale), reduced.LARGE_AREA)
    # A block the lamp only partly covers still clears the threshold: a small light gains a rim
    # of whole blocks and may pass min_area reduced; held to it at full resolution, it does not.
    min_area = settings.min_area(height)
    return [d.subset(d.split | (d.area >= min_area))
            for d in (reduced.full_resolution(d, scale) for d in dets)]


def _detect_blobs(frames, settings: Settings, threshold: int, boxes: np.ndarray | None,
                  large_area: float | None) -> list[Detection]:
    """detect_frames_sparse at the frames' own resolution; boxes: their regions of interest
    (regions.find_blobs_in), if found already; blobs of more than large_area pixels are
    measured on their crops (moments.measure_large)."""
    # A coloured pixel has HSV value >= min_hue_value, so intensity >= a third of that.
    bright = int(math.ceil(settings.min_hue_value * 255.0 - 1e-6)) // 3
    min_area = settings.min_area(frames[0].shape[0])
    found = find_blobs_in(frames, threshold, min_area, bright, MIN_COLOURED_PIXELS, large_area,
                          boxes)
    count, blob = found.count, found.blob
    if count == 0:
        return [_detection([], [], [], []) for _ in frames]
    # One row of pixels: OpenCV converts a row with its vector code, one pixel of each of as many
    # rows with its scalar code, six times slower (and a float32 ulp apart on 1% of hues; the
    # full-frame pass converts most pixels of each blob's box with the vector code too).
    hue, sat, value = ((c[0] for c in hsv(found.bgr.reshape(1, -1, 3))) if len(found.bgr)
                       else (np.zeros(0, np.float32),) * 3)   # all blobs large, or none
    coloured = (sat >= settings.min_saturation) & (value >= settings.min_hue_value)
    n_coloured = np.bincount(blob, weights=coloured, minlength=count)
    mean_hue = mean_hues(blob[coloured], hue[coloured], sat[coloured], count)
    splits, tie, high = _first_splits(blob, hue, coloured, n_coloured, mean_hue, settings)
    xy = _centroids(found, threshold, settings)
    pieces = _split_pieces(found, hue, coloured, splits, tie, high, settings)
    _measure_large(found, threshold, settings, xy, n_coloured, mean_hue, pieces)
    burnt_out_hues(frames, found, n_coloured, mean_hue)
    # A lamp shows colour (else: sensor noise, a reflection or a white light).
    lamp = np.flatnonzero(n_coloured >= MIN_COLOURED_PIXELS)
    return _per_frame(len(frames), found.frame[lamp], lamp, xy[lamp],
                      found.area[lamp].astype(float), mean_hue[lamp], pieces, min_area)


def _measure_large(found: Blobs, threshold: int, settings: Settings, xy, n_coloured, mean_hue,
                   pieces: dict) -> None:
    """Fill in, in place, the centroid, coloured pixels, hue and pieces of each large blob
    (listed without its pixels: moments.measure_large measures it on its crop)."""
    if found.large is None or not found.large.any():
        return
    large = np.flatnonzero(found.large)
    centroid, n_coloured[large], mean_hue[large], split = measure_large(
        found.crops, found.box[large, :2], found.area[large], threshold, settings)
    if settings.weighted_centroid:
        xy[large] = centroid
    for i, k in enumerate(large.tolist()):
        if i in split:
            pieces[k] = split[i]


def _first_splits(blob, hue, coloured, n_coloured, mean_hue, settings: Settings):
    """first_split_by_hue of the blobs that may split: (splits, tie, high), as it gives them,
    for all blobs and pixels (blobs that may not split: False, False, -1)."""
    count = len(n_coloured)
    cb, coloured_hue = blob[coloured], hue[coloured]
    # split_by_hue splits blobs of MIN_SPLIT_PIXELS coloured pixels and more, when two of their
    # hues, rounded to whole degrees, lie split_min_hue_gap apart: the rest skip the Otsu test.
    wide = np.zeros(count, bool)
    wide[cb[2.0 * hue_gap(coloured_hue, mean_hue[cb]) + 1.0 + 1e-6
            >= settings.split_min_hue_gap]] = True
    candidate = (n_coloured >= MIN_SPLIT_PIXELS) & wide
    splits, tie = np.zeros(count, bool), np.zeros(count, bool)
    high = np.full(len(blob), -1, np.int8)
    if candidate.any():
        index = np.cumsum(candidate) - 1
        pick = coloured & candidate[blob]
        splits[candidate], tie[candidate], high[pick] = first_split_by_hue(
            hue[pick], index[blob[pick]], int(candidate.sum()), settings)
    return splits, tie, high


def _centroids(found: Blobs, threshold: int, settings: Settings) -> np.ndarray:
    """Each blob's centroid (x, y), (k, 2): weighted by how far above the threshold its pixels
    are if settings.weighted_centroid, else the plain mean."""
    if settings.weighted_centroid:
        blob, count = found.blob, found.count
        weight = found.gray.astype(np.float64) - threshold
        total = np.bincount(blob, weights=weight, minlength=count)
        with np.errstate(invalid="ignore"):        # large blobs list no pixels (0 / 0)
            cx = np.bincount(blob, weights=weight * found.x, minlength=count) / total
            cy = np.bincount(blob, weights=weight * found.y, minlength=count) / total
    else:
        cx, cy = found.centroid[:, 0], found.centroid[:, 1]
    return np.stack([cx, cy], axis=1)


def _split_pieces(found: Blobs, hue, coloured, splits, tie, high, settings: Settings) -> dict:
    """The pieces of the blobs that split: a map from a blob to [(hue, (x, y), area)] per lamp.

    Blobs that split, all at once: each of their two hue classes is one lamp unless it splits
    again, by hue (may_split_by_hue) or by place (its pixels lie in separate groups). Those, and
    near-ties (tie), are split one by one by split.py's own code.
    """
    pieces, again = _class_pieces(found, hue, coloured, splits, high, settings)
    blob = found.blob
    for k in np.flatnonzero((splits & again.any(axis=1)) | tie):
        mine = blob == k
        split = _split_blob(found.box[k], found.area[k], found.x[mine], found.y[mine], hue[mine],
                            coloured[mine], settings, high[mine] if splits[k] else None,
                            again[k])
        if split is not None:
            pieces[k] = split
    return pieces


def _class_pieces(found: Blobs, hue, coloured, splits, high, settings: Settings):
    """(pieces, again): the two hue classes of each blob that splits as its pieces, where neither
    class may split again (a map from a blob to [(hue, (x, y), area)]), and whether each class of
    each blob may split again, by hue or by place, (k, 2) bool."""
    blob, count = found.blob, found.count
    pieces = {}
    split_blobs = np.flatnonzero(splits)
    again = np.zeros((count, 2), bool)
    if not len(split_blobs):
        return pieces, again
    rank = np.cumsum(splits) - 1
    pick = coloured & splits[blob]
    piece = 2 * rank[blob[pick]] + high[pick]
    n_pieces = 2 * len(split_blobs)
    again[split_blobs] = may_split_by_hue(hue[pick], piece, n_pieces, settings).reshape(-1, 2)
    size = np.bincount(piece, minlength=n_pieces)
    box = found.box[split_blobs].repeat(2, axis=0)
    apart = (size >= 2 * MIN_PLACE_PIXELS) & (_place_groups(
        found.x[pick], found.y[pick], piece, box) > 1)
    again[split_blobs] |= apart.reshape(-1, 2)
    rad = np.deg2rad(hue[pick])
    piece_hue = np.rad2deg(np.arctan2(np.bincount(piece, np.sin(rad), n_pieces),
                                      np.bincount(piece, np.cos(rad), n_pieces))) % 360.0
    px = np.bincount(piece, found.x[pick] - box[piece, 0], n_pieces) / size + box[:, 0]
    py = np.bincount(piece, found.y[pick] - box[piece, 1], n_pieces) / size + box[:, 1]
    piece_area = found.area[split_blobs].repeat(2).astype(float) * size / np.bincount(
        piece // 2, minlength=len(split_blobs)).repeat(2)
    for i, k in enumerate(split_blobs.tolist()):
        if not again[k].any():
            pieces[k] = [(float(piece_hue[j]), (px[j], py[j]), float(piece_area[j]))
                         for j in (2 * i, 2 * i + 1)]
    return pieces, again


def _per_frame(count: int, frame: np.ndarray, blob: np.ndarray, xy: np.ndarray,
               area: np.ndarray, hue: np.ndarray, pieces: dict, min_area: float):
    """The Detection of each of count frames from one row per blob (sorted by frame): rows of
    split blobs replaced by their pieces (a map from a blob to [(hue, (x, y), area)]), pieces
    smaller than min_area dropped (split.without_slivers)."""
    ends = np.searchsorted(frame, np.arange(count + 1)).tolist()
    split = np.zeros(len(blob), bool)
    out = [Detection(xy[a:b], area[a:b], hue[a:b], split[a:b]) for a, b in zip(ends, ends[1:])]
    with_pieces = set(frame[np.isin(blob, list(pieces))].tolist()) if pieces else ()
    for f in with_pieces:
        out[f] = without_slivers(
            _with_pieces(out[f], blob[ends[f]:ends[f + 1]], pieces), min_area)
    return out


def _place_groups(xs: np.ndarray, ys: np.ndarray, piece: np.ndarray, box: np.ndarray) -> np.ndarray:
    """How many groups the pixels (xs, ys) of each piece form, as split.split_by_place sees
    them (8-connected after a 3x3 dilation within the piece's box), (len(box),).

    box: each piece's blob box (x0, y0, width, height). The pieces are drawn one under another,
    3 px apart (a dilation cannot join them), in one image: one dilation, one labelling.
    """
    rows = box[:, 3] + 3                        # with a pixel above and below, and one between
    top = 1 + np.cumsum(rows) - rows
    canvas = np.zeros((int(rows.sum()) + 1, int(box[:, 2].max()) + 2), np.uint8)
    cy, cx = top[piece] + ys - box[piece, 1], 1 + xs - box[piece, 0]
    canvas[cy, cx] = 1
    count, labels = cv2.connectedComponents(cv2.dilate(canvas, OPEN_KERNEL),
                                            connectivity=8)
    owner = np.full(count, -1)
    owner[labels[cy, cx]] = piece               # each group lies in one piece's place
    return np.bincount(owner[owner >= 0], minlength=len(box))


def _with_pieces(det: Detection, blob: np.ndarray, pieces: dict) -> Detection:
    """det (one row per blob of the array blob) with the rows of split blobs replaced, in place,
    by their pieces: pieces maps a blob to its [(hue, (x, y), area)]."""
    rows = [[(det.hue[i], det.xy[i], det.area[i], False)] for i in range(len(blob))]
    for i, k in enumerate(blob):
        if k in pieces:
            rows[i] = [(h, xy, a, True) for h, xy, a in pieces[k]]
    hue, xy, area, split = zip(*(row for blob_rows in rows for row in blob_rows))
    return _detection(xy, area, hue, split)


def _split_blob(box, area, xs, ys, hue, coloured, settings: Settings, high=None,
                again=(True, True)):
    """split.split_by_hue of one blob: [(hue, (x, y), area)] per lamp, or None for one lamp.

    high: the hue class of each pixel if the blob is known to split (first_split_by_hue), else
    None (split_by_hue decides); again: whether each class may split again by hue
    (may_split_by_hue).
    """
    x0, y0, w, h = (int(v) for v in box)
    mask = np.zeros((h, w), bool)
    mask[ys[coloured] - y0, xs[coloured] - x0] = True
    if high is None:
        pieces = split_by_hue(hue[coloured], mask, settings)
    else:
        pieces = split_hue_classes(hue[coloured], mask, high[coloured] == 1, settings, 0,
                                   tuple(bool(a) for a in again))
    if pieces is None:
        return None
    out = []
    for mean_hue, piece in pieces:
        py, px = np.nonzero(piece)
        out.append((mean_hue, (px.mean() + x0, py.mean() + y0),
                    float(area) * piece.sum() / mask.sum()))
    return out


def _detection(xy, area, hue, split) -> Detection:
    return Detection(xy=np.asarray(xy, dtype=float).reshape(-1, 2),
                     area=np.asarray(area, dtype=float), hue=np.asarray(hue, dtype=float),
                     split=np.asarray(split, dtype=bool))
