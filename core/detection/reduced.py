"""Big lamps found and measured at a reduced resolution (issue 15: detection's cost must not grow
with a lamp's size).

A lamp of thousands of pixels (filmed close, defocused with a halo, at 4K) needs no full
resolution for a sub-pixel centroid: averaging each f x f block of pixels (cv2.resize's
INTER_AREA) keeps the image's first moments, so a blob's centroid in the reduced image, mapped
back (f x + (f - 1) / 2), is the full-resolution one to a small fraction of a pixel, while every
step after the lattice pass (the mosaic, its intensity, opening and labelling, the blobs'
moments and hues) reads 1 / f^2 of the pixels.

Only the regions of interest are reduced, not whole frames (reducing a 1080p frame by 2 costs
about a quarter of a detection): the lattice pass runs on the full frames (regions.frame_regions)
with a step of 3 f, and its boxes, divided by f and grown by MARGIN, pick what Reduced frames
give the mosaic. detect.detect_stream chooses the factor from the lamps' size (scale_for).
"""
from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from . import regions
from ..values import Detection

#: Each reduction factor and the median detection area (full-resolution pixels) from which
#: frames are reduced by it: a lamp keeps 250-375 reduced pixels or more, a disc of 9-11 px
#: radius. Below half of its area a factor gives way to a smaller one (scale_for).
REDUCE_AREAS = {2: 1500, 3: 2250}
#: Reduced pixels added around each region: a component must stay regions.REGION_MARGIN - 2 = 3
#: reduced pixels clear of an inner region edge. The lattice pass (step 3 f) hits every 3 f x 3 f
#: square, which a component that survives the opening of the reduced image covers (bright on
#: average there, so bright at its lattice point but for a dim rim), so its pixels lie within
#: 3 f - 1 px of its hits, beyond the lattice pass's own 5-pixel margin by at most 3 f - 3 px:
#: one reduced pixel and a half at most.
MARGIN = 5
#: A reduced blob of more pixels than this is measured on its crop (moments.measure_large; at
#: full resolution, sparse.LARGE_AREA): below it, measuring blobs pixel by pixel, all at once,
#: costs less than a few OpenCV calls per blob.
LARGE_AREA = 2000


class Reduced:
    """A BGR frame reduced by a factor (each factor x factor block of pixels averaged, the last
    rows and columns that make no whole block dropped), computed only where it is sliced:
    frame[b:d, a:c] as numpy slicing gives it."""

    def __init__(self, frame: np.ndarray, factor: int):
        self.frame, self.factor = frame, factor
        self.shape = (frame.shape[0] // factor, frame.shape[1] // factor) + frame.shape[2:]

    def __getitem__(self, key) -> np.ndarray:
        rows, cols = key
        y0, y1, _ = rows.indices(self.shape[0])
        x0, x1, _ = cols.indices(self.shape[1])
        h, w = max(0, y1 - y0), max(0, x1 - x0)
        if h == 0 or w == 0:
            return np.zeros((h, w) + self.shape[2:], self.frame.dtype)
        f = self.factor
        out = cv2.resize(self.frame[f * y0:f * y1, f * x0:f * x1], (w, h),
                         interpolation=cv2.INTER_AREA)
        return out.reshape((h, w) + self.shape[2:])


def lattice_step(factor: int) -> int:
    """The lattice pass's step, full-resolution pixels, for frames reduced by this factor."""
    return regions.STEP * factor


def reduced_boxes(boxes: np.ndarray, height: int, width: int, factor: int) -> np.ndarray:
    """Regions (frame, x0, y0, x1, y1) of full-resolution frames height x width as regions of
    their Reduced frames: divided outwards, grown by MARGIN, cut at the reduced frame's edges."""
    frame, x0, y0, x1, y1 = boxes.T
    f = factor
    out = np.stack([frame, x0 // f - MARGIN, y0 // f - MARGIN,
                    -(-x1 // f) + MARGIN, -(-y1 // f) + MARGIN], axis=1)
    return np.clip(out, 0, [np.iinfo(np.int64).max, width // f, height // f, width // f,
                            height // f])


#: A blob found reduced by f has a rim of blocks its light only partly covers: its radius comes
#: out about RIM_PX * (f - 1) full-resolution pixels too long (discs of 6 and 30 px on black,
#: reduced by 2 and 3: 0.39-0.41 px a step).
RIM_PX = 0.4


def full_resolution(det: Detection, factor: int) -> Detection:
    """A Detection of a Reduced frame in the full frame's pixels: centroids f x + (f - 1) / 2 (a
    reduced pixel's centre is its block's), areas f^2 times less the rim (RIM_PX), as a disc's."""
    f = float(factor)
    radius = np.sqrt(f * f * det.area / np.pi) - RIM_PX * (f - 1.0)
    return Detection(xy=f * det.xy + 0.5 * (f - 1.0), area=np.pi * np.maximum(radius, 0.0) ** 2,
                     hue=det.hue, split=det.split)


def scale_for(detections: Sequence[Detection], scale: int) -> int:
    """The reduction factor (1: full resolution) to detect the next frames at, from the last
    ones' detections (found at `scale`), by their median area: up to the largest factor whose
    REDUCE_AREAS it reaches; down only to the largest whose half it reaches (a lamp's area
    wavers from frame to frame)."""
    area = np.concatenate([d.area for d in detections]) if detections else np.zeros(0)
    if len(area) == 0:
        return scale
    median = float(np.median(area))
    up = max([1] + [f for f, a in REDUCE_AREAS.items() if median >= a])
    keep = max([1] + [f for f, a in REDUCE_AREAS.items() if median >= 0.5 * a])
    return up if up >= scale else min(scale, keep)
