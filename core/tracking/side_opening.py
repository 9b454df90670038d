"""Where a side take's identification starts once the front's heights are known (paper 3.6).

The first pass starts a side take from the opening's frame that shows the most of its lamps
(opening.best_frame). Where the performer moves, that frame may show them all only by naming
one lamp on another's light: a side view's arm swinging past the trunk at full length had its
hidden shoulder named on the elbow's light and the elbow on the neck's, while the still frames
before showed every lamp but the hidden shoulder. Tracked again with the front's heights
(heights.height_prior), a side take starts from the opening's frame whose identification the
heights bear out best: each lamp counts where its light lies within its height tolerance, the
tolerance tight where the body holds still and wide where it moves (a moving frame's lamps
vouch for less).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..values import Detection
from .heights import OPENING_HEIGHT_GATE, height_checked, height_offsets
from .opening import Opening, frame_score


def height_fit(chosen: np.ndarray, det: Detection, height: np.ndarray) -> np.ndarray:
    """chosen (15,: each lamp's candidate in det, -1 none) kept for the lamps whose candidate
    lies within OPENING_HEIGHT_GATE of its tolerances of its expected height, or that have no
    expected height (height (15, 3), as height_prior's per frame); -1 for the others."""
    out = np.array(chosen, copy=True)
    lamps = np.flatnonzero(out >= 0)
    if not lamps.size:
        return out
    z = height_offsets(det.xy[out[lamps], 1], height)[lamps, np.arange(lamps.size)]
    out[lamps[z > OPENING_HEIGHT_GATE]] = -1
    return out


def height_opening(opening: Opening, heights: np.ndarray, view: str,
                   palette: np.ndarray) -> Opening:
    """The opening of a side take tracked again with the front's heights ((frames, 15, 3),
    heights.height_prior; palette (15,) degrees): its identification checked by the heights
    (heights.height_checked), started from the frame among the opening's own and those its
    steady identifications cover (Opening.hints) whose identification the heights bear out
    for the most lamps (height_fit, opening.frame_score; the earliest of equals)."""
    frames = [k for k, hint in enumerate(opening.hints)
              if hint is not None and k < len(heights)]
    candidates = {k: opening.hints[k] for k in frames}
    candidates[opening.frame] = opening.chosen
    best, best_score, best_chosen = opening.frame, None, opening.chosen
    for k in sorted(candidates):
        det = opening.detections[k]
        if not len(det.xy):
            continue
        checked = height_checked(candidates[k], det, heights[k], palette)
        trunk, shown = frame_score(height_fit(checked, det, heights[k]), view)
        score = (shown, trunk)
        if best_score is None or score > best_score:
            best, best_score, best_chosen = k, score, checked
    return dataclasses.replace(opening, frame=best, chosen=best_chosen)
