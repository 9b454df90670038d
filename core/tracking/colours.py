"""What the lamps' colours tell the tracker: each lamp's hue over the opening (steady_hues), how
far off its hue each lamp accepts a candidate (hue_gates), which colours two lamps' light makes
where it overlaps (blends, adjacent_hues), and each lamp's running hue (follow_hue)."""
from __future__ import annotations

import numpy as np

from ..detection.hue import hue_distance, hue_offset

#: A lamp's hue is calibrated over the opening's frames that identify it steadily (hints): a
#: small moving lamp's hue scatters frame to frame (motion blur and chroma subsampling: 6-13
#: degrees SD on the hard set's walk), one frame's may lie 20 off its usual hue; at least this
#: many frames, else the start frame's own.
MIN_HUE_FRAMES = 3
#: A lamp's light reads at most this far (degrees) from its palette hue (LEDs, white balance and
#: compression: about 25 on the hard set, identify.MAX_HUE_OFF); farther, over the opening, it is
#: mixed with a neighbour's: a side view's shoulder.R (palette 90) half hidden by the neck lamp
#: (180) in the calibration pose read 116-127 in 5 of its 18 frames, 71-115 in the others; at
#: 110, its median, it never took its own 85 light back once the arm swung clear of it.
PALETTE_SLACK = 25.0
#: Hue gate: a candidate is never taken by a lamp whose hue differs by more than this share of
#: the gap to the nearest distinctly coloured lamp's hue...
HUE_GATE_SHARE = 0.6
#: ...within these bounds (degrees).
MIN_HUE_GATE, MAX_HUE_GATE = 15.0, 40.0
#: Lamps whose calibrated hues are closer than this (degrees) count as the same colour.
SAME_HUE = 10.0
#: A candidate whose hue lies between two nearby lamps' hues, at least this share of their gap
#: from each (within BLEND_SLACK degrees of the arc between them), may be their light added.
BLEND_SHARE = 0.25
BLEND_SLACK = 6.0
#: Weight of the newest measured hue in each lamp's running hue (colour drifts frame to frame)...
HUE_FOLLOW = 0.1
#: ...which never strays more than this (degrees) from the hue calibrated in the first frame.
HUE_DRIFT_LIMIT = 12.0


def hue_gates(hues: np.ndarray) -> np.ndarray:
    """Largest hue error (degrees) each lamp accepts, (15,), from the calibrated hues.

    HUE_GATE_SHARE of the gap to the nearest lamp of a distinct colour (same-colour lamps, such as
    the default palette's head and waist, are told apart by position), within
    [MIN_HUE_GATE, MAX_HUE_GATE].
    """
    gap = hue_distance(hues[:, None], hues[None, :])
    gap = np.where(np.isfinite(gap) & (gap > SAME_HUE), gap, np.inf).min(axis=1)
    return np.clip(HUE_GATE_SHARE * gap, MIN_HUE_GATE, MAX_HUE_GATE)


def blends(hue_error: np.ndarray, hues: np.ndarray, near: np.ndarray) -> np.ndarray:
    """Which candidates may be two lamps' light added together, (n,) bool.

    Candidate j (hue_error[:, j]: its hue's distance from each lamp's hue, hues, in degrees;
    NaN if it has no hue) is a blend when two lamps near it (near, (15, n): j in their windows)
    have hues more than 2 SAME_HUE apart and j's hue lies between them on the shorter arc, at
    least BLEND_SHARE of their gap from each: the colour of their overlap, not a lamp's.
    """
    return between(hue_error, hues, near).any(axis=(0, 1))


def between(hue_error: np.ndarray, hues: np.ndarray, near: np.ndarray) -> np.ndarray:
    """(15, 15, n) bool: candidate j may be lamps a and b's light added together (see blends)."""
    gap = hue_distance(hues[:, None], hues[None, :])[:, :, None]
    a, b = hue_error[:, None, :], hue_error[None, :, :]
    return ((a + b <= gap + BLEND_SLACK) & (np.minimum(a, b) >= BLEND_SHARE * gap)
            & (gap > 2 * SAME_HUE) & near[:, None, :] & near[None, :, :])


def adjacent_hues(hues: np.ndarray) -> np.ndarray:
    """(15, 15) bool: lamps a and b have adjacent colours, more than 2 SAME_HUE apart with no
    third lamp's hue between theirs on the shorter arc (more than SAME_HUE from both): a hue
    between theirs can be their light added, not a third lamp's."""
    gap = hue_distance(hues[:, None], hues[None, :])
    to_a, to_b = gap[:, None, :], gap[None, :, :]
    third = ((to_a + to_b <= gap[:, :, None] + BLEND_SLACK)
             & (np.minimum(to_a, to_b) > SAME_HUE)).any(axis=2)
    return (gap > 2 * SAME_HUE) & ~third


def follow_hue(current: np.ndarray, measured: np.ndarray, calibrated: np.ndarray) -> np.ndarray:
    """Running hues moved HUE_FOLLOW toward measurements, kept near the calibrated hues."""
    step = hue_offset(measured, current)
    moved = current + HUE_FOLLOW * step
    drift = hue_offset(moved, calibrated)
    return (calibrated + np.minimum(np.maximum(drift, -HUE_DRIFT_LIMIT), HUE_DRIFT_LIMIT)) % 360.0


def steady_hues(hues: np.ndarray, detections, hints, chosen: np.ndarray,
                palette: np.ndarray | None = None) -> np.ndarray:
    """The hues (15,) degrees measured where identification starts (identify.calibrated_hues),
    each lamp identified there (chosen (15,) >= 0) moved to the circular median of its hue over
    the frames whose steady identification (hints: per frame of detections, each lamp's
    candidate or -1, or None; opening.steady_hints) finds it on a candidate with a hue (a split
    piece's too: a lamp merged with its glow on the floor or a neighbour's light shows there
    as its own hue class), when at least MIN_HUE_FRAMES do; a copy. With palette (15,)
    degrees, only the frames within PALETTE_SLACK of the lamp's palette hue count where at least
    MIN_HUE_FRAMES are: the others show its light mixed with a neighbour's."""
    hues = np.array(hues, dtype=float)
    seen: list[list[float]] = [[] for _ in hues]
    for det, hint in zip(detections, hints):
        if hint is None:
            continue
        for lamp in np.flatnonzero((hint >= 0) & (chosen >= 0)):
            if np.isfinite(det.hue[hint[lamp]]):
                seen[lamp].append(float(det.hue[hint[lamp]]))
    if palette is not None:
        for lamp, measured in enumerate(seen):
            off = hue_distance(np.array(measured), palette[lamp]) if measured else np.zeros(0)
            if np.count_nonzero(off <= PALETTE_SLACK) >= MIN_HUE_FRAMES:
                seen[lamp] = [m for m, o in zip(measured, off) if o <= PALETTE_SLACK]
    for lamp, measured in enumerate(seen):
        if chosen[lamp] >= 0 and len(measured) >= MIN_HUE_FRAMES:
            offset = hue_offset(np.array(measured), hues[lamp])
            hues[lamp] = (hues[lamp] + np.median(offset)) % 360.0
    return hues
