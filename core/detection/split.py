"""Split a blob holding two or more lamps into one piece per lamp (paper 3.5), and drop split
pieces too small to be a lamp.

A blob's coloured hues fall into two classes by Otsu's threshold (hue.otsu_hue_classes); the
blob holds two lamps if both classes peak far enough apart (split_by_hue). Each class is split
again the same way, else by place (split_by_place: its pixels lie in separate groups), else it
is one lamp (split_hue_classes).
"""
from __future__ import annotations

import cv2
import numpy as np

from ..settings import Settings
from ..values import Detection
from .hue import circular_mean_deg, hue_distance, hue_span, otsu_hue_classes
from .threshold import OPEN_KERNEL

#: How many times a blob's pieces may be split again (2: up to four lamps in one blob).
MAX_SPLIT_DEPTH = 2
#: A hue class of a split blob that lies in separate places is split by place into groups of
#: at least this many coloured pixels (see split_by_place).
MIN_PLACE_PIXELS = 8
#: ...which together hold at least this share of the class's pixels (the rest are scraps).
PLACE_SHARE = 0.8
#: Both hue classes of a blob must peak this high, relative to each other, to split it.
SPLIT_PEAK_RATIO = 0.25
#: A blob (or a hue class of one) is split by hue only if it has this many coloured pixels.
MIN_SPLIT_PIXELS = 8


def split_by_hue(blob_hues: np.ndarray, coloured: np.ndarray, settings: Settings,
                 depth: int = 0):
    """(hue, pixel mask) per lamp if the blob holds two or more lamps of distinct hue, else None.

    Otsu always finds a threshold; the blob holds two lamps only if both classes peak (the
    weaker class's most frequent hue, counted within 5 degrees, has at least SPLIT_PEAK_RATIO of
    the stronger's count) and the peaks lie at least settings.split_min_hue_gap apart. A single
    lamp's hue has one peak with a tail (where its white core shades into colour). Each piece is
    split again the same way (up to MAX_SPLIT_DEPTH times), so three lamps merged into one blob
    (a hand passing the hip and the waist in a side view) come apart too.
    """
    if hue_span(blob_hues) < settings.split_min_hue_gap - 2:
        return None  # two modes that far apart lie within a degree of two of these hues
    _, mode_low, mode_high, is_high = otsu_hue_classes(blob_hues)
    if not np.isfinite(mode_low) or not np.isfinite(mode_high):
        return None
    if hue_distance(mode_low, mode_high) < settings.split_min_hue_gap:
        return None
    peak_low = np.count_nonzero(hue_distance(blob_hues[~is_high], mode_low) <= 5.0)
    peak_high = np.count_nonzero(hue_distance(blob_hues[is_high], mode_high) <= 5.0)
    if min(peak_low, peak_high) < SPLIT_PEAK_RATIO * max(peak_low, peak_high):
        return None
    return split_hue_classes(blob_hues, coloured, is_high, settings, depth)


def split_hue_classes(blob_hues: np.ndarray, coloured: np.ndarray, is_high: np.ndarray,
                      settings: Settings, depth: int,
                      may_split: tuple[bool, bool] = (True, True)):
    """(hue, pixel mask) per lamp of a blob split into two hue classes (is_high per hue).

    Each class is split again by hue (split_by_hue, up to MAX_SPLIT_DEPTH), else by place
    (split_by_place), else it is one lamp. may_split False for a class says it cannot split by
    hue (its hues were tested already), which skips that test.
    """
    pieces = []
    for selected, again_ok in zip((~is_high, is_high), may_split):
        piece = np.zeros_like(coloured)
        piece[coloured] = selected
        hues = blob_hues[selected]
        deeper = again_ok and depth + 1 < MAX_SPLIT_DEPTH and hues.size >= MIN_SPLIT_PIXELS
        again = split_by_hue(hues, piece, settings, depth + 1) if deeper else None
        pieces.extend(again or split_by_place(hues, piece)
                      or [(circular_mean_deg(hues), piece)])
    return pieces


def split_by_place(hues: np.ndarray, piece: np.ndarray):
    """(hue, pixel mask) per lamp if one hue class of a split blob lies in separate places.

    Three lamps joined by faint bridges of light (a head, an elbow and a wrist passing it) split
    by hue into two classes; when two of them are near in hue (0 and 315), their class fails the
    hue test, but its coloured pixels form two groups apart from each other. Each group of at
    least MIN_PLACE_PIXELS (after closing gaps of a pixel: a lamp's coloured ring around its
    white core) is a lamp; None if fewer than two are, or if they hold less than PLACE_SHARE of
    the pixels.
    """
    if piece.ndim != 2 or hues.size < 2 * MIN_PLACE_PIXELS:
        return None
    grown = cv2.dilate(piece.astype(np.uint8), OPEN_KERNEL)
    count, labels = cv2.connectedComponents(grown, connectivity=8)
    if count <= 2:
        return None
    group = labels[piece]                     # raster order, the same as hues
    sizes = np.bincount(group, minlength=count)
    big = np.flatnonzero(sizes >= MIN_PLACE_PIXELS)
    big = big[big > 0]
    if big.size < 2 or sizes[big].sum() < PLACE_SHARE * hues.size:
        return None                           # scraps apart: no second lamp
    out = []
    for g in big:
        mask = np.zeros_like(piece)
        mask[piece] = group == g
        out.append((circular_mean_deg(hues[group == g]), mask))
    return out


def without_slivers(det: Detection, min_area: float) -> Detection:
    """det without split pieces smaller than a lamp can be (min_area pixels).

    Where two lamps' light overlaps, their colours add: cyan and violet make blue. The hue split
    can then cut that seam out as a piece of its own, a few pixels of a third colour that is some
    other lamp's (the neck and shoulder.L blend into the hue of elbow.L and hip.R). A piece that
    small is no lamp; its lamps keep their own pieces.
    """
    keep = ~det.split | (det.area >= min_area)
    if keep.all():
        return det
    return det.subset(keep)
