"""The blobs of frames' masks, found only where the lamps are (steps 1-3 of the sparse pass; see
sparse.py): a lattice pass finds the regions of interest, which are copied into one mosaic
(mosaic.py) and labelled there at full resolution, giving the components a full-frame
cv2.connectedComponentsWithStats gives, in its order.
"""
from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import NamedTuple

import cv2
import numpy as np

from .mosaic import clear_copied_edges, mosaic
from .runs import run_starts
from .threshold import binarise, intensity

#: Lattice step of the first pass: 3 is the largest that hits every 3x3 square (the opening's).
STEP = 3
#: Border of a region around a cluster: 2 px for the component's own extent beyond its hits,
#: 3 px so the opening (which looks 2 px away) is exact and the inexact rim never touches it.
REGION_MARGIN = 5


def min_hits(min_area: float, step: int = STEP) -> int:
    """The fewest hits of a lattice pass of this step (full-resolution pixels; reduced.
    lattice_step for reduced frames) a cluster holding a lamp of min_area pixels has: each hit
    accounts for the (2 step - 1)^2 pixels within step - 1 px."""
    return max(1, math.ceil(min_area / (2 * step - 1) ** 2))


class Blobs(NamedTuple):
    """The components of frames' opened masks with at least min_area pixels, pixel by pixel.

    Blobs are numbered frame by frame, within a frame in the order detect's full-frame
    cv2.connectedComponentsWithStats labels them; each blob's pixels are in raster order.
    """

    frame: np.ndarray     # (k,) int: the frame of each blob (its index in the frames given)
    box: np.ndarray       # (k, 4) int: x0, y0, width, height in frame pixels
    area: np.ndarray      # (k,) int pixels
    centroid: np.ndarray  # (k, 2) plain mean (x, y)
    blob: np.ndarray      # (N,) int: the blob of each pixel
    x: np.ndarray         # (N,) int frame column
    y: np.ndarray         # (N,) int frame row
    bgr: np.ndarray       # (N, 3) uint8
    gray: np.ndarray      # (N,) uint8 intensity
    large: np.ndarray | None = None   # (k,) bool: a large blob, whose pixels are not listed...
    crops: tuple = ()     # ...but cut out: (bgr, gray, inside) per large blob, in blob order

    @property
    def count(self) -> int:
        """Number of blobs."""
        return len(self.area)


def find_blobs(frame: np.ndarray, threshold: int, min_area: float, bright: int = 0,
               min_bright: int = 0, large_area: float | None = None) -> Blobs:
    """Components of binarise(intensity(frame), threshold) with at least min_area pixels.

    The same components, in the same order, as a full-frame cv2.connectedComponentsWithStats
    (8-connected), found in the regions of interest only (sparse.py's docstring). Components with
    fewer than min_bright pixels of intensity >= bright are left out (a lamp shows clearly
    coloured pixels, which are bright: detect_frames_sparse asks for them). threshold is at least 0.
    large_area: blobs of more pixels than this are large: their pixels are not listed (x, y, bgr,
    gray, blob hold none of them), their crops are given instead (None: no blob is large).
    """
    return find_blobs_in([frame], threshold, min_area, bright, min_bright, large_area)


def find_blobs_in(frames: Sequence[np.ndarray], threshold: int, min_area: float,
                  bright: int = 0, min_bright: int = 0, large_area: float | None = None,
                  boxes: np.ndarray | None = None) -> Blobs:
    """find_blobs of several BGR frames of one size at once: one mosaic, one labelling.

    boxes: the regions of interest (frame_regions's), if found already; then frames need only
    give their shape and slices frame[y0:y1, x0:x1] of those regions (reduced.Reduced frames).
    """
    height, width = frames[0].shape[:2]
    if boxes is None:
        boxes = frame_regions(frames, threshold, min_hits(min_area))
    if len(boxes) == 0:
        return _no_blobs()
    canvas, top, left, shelf, slot = mosaic(frames, boxes)
    gray = intensity(canvas)
    mask = binarise(gray, threshold)
    clear_copied_edges(mask, boxes, top, left, width, height)
    _, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    region = _component_regions(stats, shelf, slot, canvas.shape[1])
    dx, dy = boxes[region, 1] - left[region], boxes[region, 2] - top[region]
    x, y = stats[:, 0] + dx, stats[:, 1] + dy
    w, h, area = stats[:, 2], stats[:, 3], stats[:, 4]
    _, x0, y0, x1, y1 = boxes[region].T
    inner = REGION_MARGIN - 2   # a whole component stays this far from an inner edge
    keep = ((area >= min_area)
            & ((x0 == 0) | (x >= x0 + inner)) & ((y0 == 0) | (y >= y0 + inner))
            & ((x1 == width) | (x + w <= x1 - inner)) & ((y1 == height) | (y + h <= y1 - inner)))
    keep[0] = False                                       # the background
    if not keep.any():
        return _no_blobs()
    large = keep & (area > (np.inf if large_area is None else large_area))
    first_x = np.full(len(keep), width)
    n_bright = np.zeros(len(keep), np.int64)
    crops = _cut_out(canvas, gray, mask, labels, stats, large)
    for k, (_, crop_gray, inside) in crops.items():
        first_x[k] = x[k] + int(np.argmax(inside[:(y[k] + 1) % 2 + 1].any(axis=0)))
        n_bright[k] = np.count_nonzero(crop_gray[inside] >= bright)
    points = cv2.findNonZero(mask)
    cx, cy = (np.zeros((2, 0), np.int64) if points is None
              else points.reshape(-1, 2).T.astype(np.int64))   # raster order
    index = cy * canvas.shape[1] + cx
    label = labels.ravel()[index]
    px, py = cx + dx[label], cy + dy[label]
    # OpenCV's block-based labelling (2x2 blocks aligned to even rows and columns, row by row)
    # numbers components in the order of the first block that holds one of their pixels; no
    # two components share a block, so it also tells a component seen in two regions.
    frame = boxes[region, 0]
    in_first_rows = py < np.where(keep, y // 2 * 2 + 2, -1)[label]   # its first block row
    np.minimum.at(first_x, label[in_first_rows], px[in_first_rows])
    first = (frame * (height // 2 + 1) + y // 2) * (width // 2 + 1) + first_x // 2
    kept = np.flatnonzero(keep)
    _, once = np.unique(first[kept], return_index=True)   # sorted: frame, then OpenCV's order
    keep[:] = False
    keep[kept[once]] = True
    pixel_gray = gray.ravel()[index]
    if min_bright > 0:
        keep &= (np.bincount(label[pixel_gray >= bright], minlength=len(keep))
                 + n_bright) >= min_bright
    inside = keep[label]
    index, label, px, py, pixel_gray = (a[inside] for a in (index, label, px, py, pixel_gray))
    order = np.flatnonzero(keep)
    order = order[np.argsort(first[order])]
    rank = np.zeros(len(keep), np.int64)
    rank[order] = np.arange(len(order))
    box = np.stack([x, y, w, h], axis=1)[order].astype(np.int64)
    centroid = centroids[order] + np.stack([dx, dy], axis=1)[order]
    return Blobs(frame[order].astype(np.int64), box, area[order].astype(np.int64), centroid,
                 rank[label], px, py, canvas.reshape(-1, canvas.shape[2]).take(index, axis=0),
                 pixel_gray, large[order], tuple(crops[k] for k in order.tolist() if large[k]))


def _cut_out(canvas, gray, mask, labels, stats, large) -> dict:
    """The crops (bgr, gray, inside) of a mosaic's large components, by label, their pixels
    cleared from the mask (so that they are not listed one by one)."""
    crops = {}
    for k in np.flatnonzero(large).tolist():
        x, y, w, h = stats[k, :4].tolist()
        inside = labels[y:y + h, x:x + w] == k
        mask[y:y + h, x:x + w][inside] = 0
        crops[k] = (canvas[y:y + h, x:x + w], gray[y:y + h, x:x + w], inside)
    return crops


def _component_regions(stats: np.ndarray, shelf: np.ndarray, slot: np.ndarray,
                       canvas_width: int) -> np.ndarray:
    """The region (box) of each component of a mosaic's labelling (stats: OpenCV's, (c, 5)):
    the one whose place in the mosaic (its shelf, then its column) holds the component's box's
    top-left corner, (c,)."""
    shelves = np.unique(shelf)
    place = np.searchsorted(shelves, shelf) * canvas_width + slot
    by_place = np.argsort(place)
    corner = ((np.searchsorted(shelves, stats[:, 1], side="right") - 1) * canvas_width
              + stats[:, 0])
    return by_place[np.searchsorted(place[by_place], corner, side="right") - 1]


def _no_blobs() -> Blobs:
    empty = np.zeros(0, np.int64)
    return Blobs(empty, np.zeros((0, 4), np.int64), empty, np.zeros((0, 2)), empty, empty, empty,
                 np.zeros((0, 3), np.uint8), np.zeros(0, np.uint8))


def lattice(frame: np.ndarray, step: int = STEP) -> np.ndarray:
    """frame[lattice_points(h, step)][:, lattice_points(w, step)] of an h x w frame, by one
    cv2.resize."""
    height, width = frame.shape[:2]
    grid = cv2.resize(frame, (-(-width // step), -(-height // step)),
                      interpolation=cv2.INTER_NEAREST_EXACT)
    return grid.reshape(grid.shape[:2] + frame.shape[2:])


@functools.lru_cache(maxsize=16)
def lattice_points(length: int, step: int = STEP) -> np.ndarray:
    """The rows (or columns) of a frame of this many that the lattice samples, ceil(length / 3)
    (for another step: at most step apart, ceil(length / step) of them).

    cv2.resize's INTER_NEAREST_EXACT to ceil(length / STEP) samples picks pixels at most STEP
    apart, the first at most 1 from the start and the last at most 1 from the end: every square
    of 3 x 3 pixels, and every one of 2 x 3 or 2 x 2 cut by the frame's edges (where the opening
    counts pixels beyond the edge as foreground), holds a lattice point.
    """
    ramp = np.arange(length, dtype=np.uint16).reshape(1, -1)
    points = cv2.resize(ramp, (-(-length // step), 1), interpolation=cv2.INTER_NEAREST_EXACT)
    points = points.ravel().astype(np.int64)
    points.flags.writeable = False  # cached: the same array for every caller and thread
    return points


def regions_of_interest(frame: np.ndarray, threshold: int, min_hits: int) -> np.ndarray:
    """Boxes (x0, y0, x1, y1), ends excluded, where full-resolution labelling must look, (k, 4).

    8-connected clusters of lattice hits (a channel above the threshold: sparse.py's docstring) with
    at least min_hits hits; each one's box of hits, grown by REGION_MARGIN (and cut at the
    frame's edges). frame is BGR.
    """
    return frame_regions([frame], threshold, min_hits)[:, 1:]


def frame_regions(frames: Sequence[np.ndarray], threshold: int, min_hits: int,
                  step: int = STEP) -> np.ndarray:
    """regions_of_interest of several BGR frames of one size, (k, 5): frame, x0, y0, x1, y1.

    step: the lattice's (reduced.py's coarser one finds the regions of big lamps)."""
    height, width = frames[0].shape[:2]
    grid_height = -(-height // step)
    rows = grid_height + 1              # lattices one under another, a zero row apart
    hits = np.empty((len(frames) * rows - 1, -(-width // step)), np.uint8)
    hits[grid_height::rows] = 0
    for k, frame in enumerate(frames):
        # A hit where any channel is above the threshold: every point whose intensity (the mean
        # of the channels, rounded) is above it, and a few more (that only adds regions), for a
        # quarter of the cost of the intensity. Frame by frame, while its lattice is in cache.
        grid = lattice(frame, step)
        cv2.threshold(grid, threshold, 255, cv2.THRESH_BINARY, dst=grid)
        cv2.cvtColor(grid, cv2.COLOR_BGR2GRAY, dst=hits[k * rows:k * rows + grid_height])
    y, x = nonzero_points(hits)
    if len(y) == 0:
        return np.zeros((0, 5), np.int64)
    # Labels without OpenCV's statistics (which cost more than the labelling itself): each
    # cluster's hits, in raster order, give its size and box. Grana's block-based labelling is
    # OpenCV's fastest on these sparse masks (only which hits share a cluster matters here).
    _, labels = cv2.connectedComponentsWithAlgorithm(hits, 8, cv2.CV_32S, cv2.CCL_GRANA)
    cluster = labels[y, x]
    order = np.argsort(cluster, kind="stable")
    x, y = x[order], y[order]
    starts = run_starts(cluster[order])
    ends = np.append(starts[1:], len(order))
    big = ends - starts >= min_hits
    x0, x1 = np.minimum.reduceat(x, starts)[big], np.maximum.reduceat(x, starts)[big]
    frame, y0 = np.divmod(y[starts][big], rows)
    y1 = y[ends - 1][big] - frame * rows
    xs, ys = lattice_points(width, step), lattice_points(height, step)
    box = np.stack([frame, xs[x0] - REGION_MARGIN, ys[y0] - REGION_MARGIN,
                    xs[x1] + 1 + REGION_MARGIN, ys[y1] + 1 + REGION_MARGIN], axis=1)
    return np.clip(box, 0, [len(frames), width, height, width, height])


def nonzero_points(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns (int64) of the nonzero pixels of a uint8 image, in raster order.

    cv2.findNonZero tests every pixel; a sparse mask is read 8 pixels at a time first, and
    only the nonzero words are looked into: twice as fast on the lattice of a 1080p frame.
    """
    flat = image.reshape(-1)
    whole = len(flat) // 8 * 8
    words = np.flatnonzero(flat[:whole].view(np.uint64))
    word, byte = np.nonzero(flat[:whole].reshape(-1, 8)[words])
    index = np.concatenate([words[word] * 8 + byte, whole + np.flatnonzero(flat[whole:])])
    return np.divmod(index, image.shape[1])
