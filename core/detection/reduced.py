"""Big lamps found and measured at half resolution (issue 15: detection's cost must not grow with
a lamp's size).

A lamp of thousands of pixels (filmed close, defocused with a halo, at 4K) needs no full
resolution for a sub-pixel centroid: averaging each 2x2 block of pixels (cv2.resize's
INTER_AREA) keeps the image's first moments, so a blob's centroid in the reduced image, mapped
back (2 x + 0.5), is the full-resolution one to a small fraction of a pixel, while every step
after the lattice pass (the mosaic, its intensity, opening and labelling, the blobs' moments
and hues) reads a quarter of the pixels.

Only the regions of interest are reduced, not whole frames (reducing a 1080p frame costs about
a quarter of a detection): the lattice pass runs on the full frames (regions.frame_regions),
and its boxes, halved and grown by MARGIN, pick what Reduced frames give the mosaic.
detect.detect_stream chooses the scale from the lamps' size (scale_for).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

from ..values import Detection

#: Detections of this median area (full-resolution pixels) or more are found at half
#: resolution; back to full resolution below half of it (scale_for). At half resolution such a
#: blob still covers 375 pixels or more, a disc of 11 px radius.
REDUCE_AREA = 1500
#: The lattice pass's step on the full frames: every 6x6 square holds a lattice point, and a
#: component that survives the opening of the reduced image holds 3x3 reduced pixels, a 6x6
#: square of the full frame (bright on average, so bright at its lattice point but for a dim
#: edge of a lamp)...
LATTICE_STEP = 6
#: ...so its pixels lie within 5 px of its hits: a hit accounts for the 11x11 box around it.
PIXELS_PER_HIT = 121
#: Reduced pixels added around each halved region: a component must stay regions.REGION_MARGIN
#: - 2 = 3 pixels clear of an inner region edge, and halving the lattice pass's 5-pixel margin
#: (for pixels within 2 px of a hit, here 5) leaves 2.5.
MARGIN = 4


#: A reduced blob of more pixels than this is measured on its crop (moments.measure_large; at
#: full resolution, sparse.LARGE_AREA): below it, measuring blobs pixel by pixel, all at once,
#: costs less than a few OpenCV calls per blob.
LARGE_AREA = 2000


class Reduced:
    """A BGR frame reduced by 2 (each 2x2 block of pixels averaged, a last odd row or column
    dropped), computed only where it is sliced: frame[b:d, a:c] as numpy slicing gives it."""

    def __init__(self, frame: np.ndarray):
        self.frame = frame
        self.shape = (frame.shape[0] // 2, frame.shape[1] // 2) + frame.shape[2:]

    def __getitem__(self, key) -> np.ndarray:
        rows, cols = key
        y0, y1, _ = rows.indices(self.shape[0])
        x0, x1, _ = cols.indices(self.shape[1])
        h, w = max(0, y1 - y0), max(0, x1 - x0)
        if h == 0 or w == 0:
            return np.zeros((h, w) + self.shape[2:], self.frame.dtype)
        out = cv2.resize(self.frame[2 * y0:2 * y1, 2 * x0:2 * x1], (w, h),
                         interpolation=cv2.INTER_AREA)
        return out.reshape((h, w) + self.shape[2:])


def reduced_boxes(boxes: np.ndarray, height: int, width: int) -> np.ndarray:
    """Regions (frame, x0, y0, x1, y1) of full-resolution frames height x width as regions of
    their Reduced frames: halved outwards, grown by MARGIN, cut at the reduced frame's edges."""
    f, x0, y0, x1, y1 = boxes.T
    out = np.stack([f, x0 // 2 - MARGIN, y0 // 2 - MARGIN,
                    -(-x1 // 2) + MARGIN, -(-y1 // 2) + MARGIN], axis=1)
    return np.clip(out, 0, [np.iinfo(np.int64).max, width // 2, height // 2, width // 2,
                            height // 2])


def min_hits(min_area: float) -> int:
    """The fewest hits of the LATTICE_STEP lattice a cluster holding a lamp of min_area pixels
    (full resolution) has."""
    return max(1, math.ceil(min_area / PIXELS_PER_HIT))


def full_resolution(det: Detection) -> Detection:
    """A Detection of a Reduced frame in the full frame's pixels: centroids 2 x + 0.5 (a reduced
    pixel's centre is its 2x2 block's), areas 4x."""
    return Detection(xy=2.0 * det.xy + 0.5, area=4.0 * det.area, hue=det.hue, split=det.split)


def scale_for(detections: Sequence[Detection], scale: int) -> int:
    """The scale (1: full resolution, 2: halved) to detect the next frames at, from the last
    ones' detections (found at `scale`): 2 when their median area is at least REDUCE_AREA, 1
    below half of it, else unchanged (a lamp's area wavers from frame to frame)."""
    area = np.concatenate([d.area for d in detections]) if detections else np.zeros(0)
    if len(area) == 0:
        return scale
    median = float(np.median(area))
    if median >= REDUCE_AREA:
        return 2
    if median < 0.5 * REDUCE_AREA:
        return 1
    return scale

