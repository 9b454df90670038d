"""Find lamp candidates in one frame (paper 3.3-3.5), or in a stream of frames.

intensity (HSI's I) -> histogram -> threshold at the point of maximum curvature -> binarise ->
remove noise -> connected components -> drop small ones -> centroid and hue of each -> split a
blob holding two lamps by Otsu's threshold on its hue histogram.

The steps live in threshold.py (intensity, threshold, binarise), hue.py (hues and Otsu's hue
classes) and split.py (merged blobs split by hue and place). detect's full-frame pass below is
the reference; with a threshold, sparse.py finds the same detections working only where the
lamps are, a batch of frames at a time.
"""
from __future__ import annotations

import itertools
from collections.abc import Iterable, Iterator, Sequence

import cv2
import numpy as np

from ..settings import Settings
from ..values import Detection
from .halo import halo_hue
from .hue import MIN_COLOURED_PIXELS, circular_mean_deg, hsv
from .reduced import scale_for
from .sparse import detect_frames_sparse
from .split import MIN_SPLIT_PIXELS, split_by_hue, without_slivers
from .threshold import binarise, curvature_threshold, intensity, intensity_histogram

#: detect_stream detects at most this many frames together...
MAX_BATCH = 64
#: ...and about this many pixels (7 frames of 1920x1080, 1 of 3840x2160, 52 of 640x480, 64 of
#: 320x240): a batch costs numpy calls of its own (at 1080p with 20 px lamps: 2.9 ms), which
#: larger batches share among more frames (1080p: 2.7 ms of CPU a frame in batches of 3, 1.9 in
#: batches of 6-7).
BATCH_PIXELS = 16_000_000


def detect(frame: np.ndarray, settings: Settings, threshold: int | None = None,
           sparse: bool = True) -> Detection:
    """Lamp candidates of one BGR frame.

    threshold is the binarisation level; None computes it from this frame's histogram
    (curvature_threshold). Components smaller than settings.min_lamp_area (scaled to the frame
    height) are noise, and so are components with no clearly coloured pixel. A component whose
    saturated pixels fall into two hue classes at least settings.split_min_hue_gap apart is
    split into two lamps (paper 3.5).
    With a threshold and sparse True, sparse.detect_frames_sparse finds the same detections
    working only where the lamps are; sparse False is this function's full-frame reference
    pass.
    """
    if sparse and threshold is not None:
        return detect_frames_sparse([frame], settings, threshold)[0]
    min_area = settings.min_area(frame.shape[0])
    gray = intensity(frame)
    if threshold is None:
        threshold = curvature_threshold(intensity_histogram(gray))
    mask = binarise(gray, threshold)
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    xy, area, hue, split = [], [], [], []
    for label in range(1, count):
        x0, y0, w, h, n = stats[label]
        if n < min_area:
            continue
        patch_labels = labels[y0:y0 + h, x0:x0 + w] == label
        hues, sat, value = hsv(frame[y0:y0 + h, x0:x0 + w])
        coloured = (patch_labels & (sat >= settings.min_saturation)
                    & (value >= settings.min_hue_value))
        blob_hues = hues[coloured]
        white = None
        if blob_hues.size < MIN_COLOURED_PIXELS:
            # no colour: sensor noise, a reflection or a white light, or a burnt-out lamp
            white = halo_hue(frame, patch_labels, x0, y0,
                             gray[y0:y0 + h, x0:x0 + w][patch_labels].max())
            if white is None:
                continue
        pieces = (split_by_hue(blob_hues, coloured, settings)
                  if blob_hues.size >= MIN_SPLIT_PIXELS else None)
        if pieces is None:
            xy.append(_centroid(gray, patch_labels, x0, y0, threshold, settings)
                      if settings.weighted_centroid else centroids[label])
            area.append(float(n))
            hue.append(white if white is not None else circular_mean_deg(blob_hues,
                                                                         sat[coloured]))
            split.append(False)
            continue
        for mean_hue, piece in pieces:
            ys, xs = np.nonzero(piece)
            xy.append((xs.mean() + x0, ys.mean() + y0))
            area.append(float(n) * piece.sum() / coloured.sum())
            hue.append(mean_hue)
            split.append(True)
    return without_slivers(Detection(
        xy=np.asarray(xy, dtype=float).reshape(-1, 2),
        area=np.asarray(area, dtype=float),
        hue=np.asarray(hue, dtype=float),
        split=np.asarray(split, dtype=bool),
    ), min_area)


def detect_stream(frames: Iterable[np.ndarray], settings: Settings,
                  threshold: int, scale: int = 1) -> Iterator[Detection]:
    """detect(frame, settings, threshold) of each frame of an iterable of frames of one size, in
    order, found a batch of frames at a time (sparse.detect_frames_sparse): per frame it costs
    less than detect one by one. A batch is at most MAX_BATCH frames and about BATCH_PIXELS
    pixels (the frames it holds at once).

    Big lamps are found at a reduced resolution (reduced.py): each batch at the scale that the
    last one's detections call for (reduced.scale_for), the first at `scale` (1: full
    resolution; a stream that goes on from frames detected already: the scale they call for,
    stream_scale); the centroids of lamps of reduced.REDUCE_AREAS pixels and more then stay
    within a few hundredths of a pixel of the full-resolution ones.
    """
    frames = iter(frames)
    for first in frames:
        size = batch_frames(*first.shape[:2])
        dets = detect_frames_sparse([first, *itertools.islice(frames, size - 1)], settings,
                                    threshold, scale)
        scale = scale_for(dets, scale)
        yield from dets


def stream_scale(detections: Sequence[Detection], height: int, width: int) -> int:
    """The scale to go on detecting at after these frames' detections (the last batch's worth
    of them): reduced.scale_for from full resolution."""
    return scale_for(detections[-batch_frames(height, width):], 1)


def batch_frames(height: int, width: int) -> int:
    """Frames of this size that detect_stream detects at once: at most MAX_BATCH and about
    BATCH_PIXELS pixels, at least one."""
    return max(1, min(MAX_BATCH, BATCH_PIXELS // (height * width)))


def queued_frames(height: int, width: int) -> int:
    """Decoded frames of this size that may wait for detect_stream (a decode queue's depth):
    one batch (batch_frames), decoded while detection works on the one before; at least 2."""
    return max(2, batch_frames(height, width))


def _centroid(gray, inside, x0, y0, threshold, settings) -> np.ndarray:
    """Centroid of a blob's pixels weighted by how far above the threshold they are."""
    patch = gray[y0:y0 + inside.shape[0], x0:x0 + inside.shape[1]].astype(np.float64)
    weight = np.where(inside, patch - threshold, 0.0)
    total = weight.sum()
    ys, xs = np.indices(inside.shape)
    return np.array([(weight * xs).sum() / total + x0, (weight * ys).sum() / total + y0])
