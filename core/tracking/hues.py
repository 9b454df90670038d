"""A take's lamp hues as its opening shows them: what the tracker then looks for."""
from __future__ import annotations

import numpy as np

from ..lamps import LAMPS
from .identify import calibrated_hues
from .opening import Opening


def opening_hues(opening: Opening, palette: dict[str, float]) -> np.ndarray:
    """Each lamp's hue as the take shows it, (15,) degrees: for a lamp identified in the
    opening's frame, the circular median of its hue there and wherever else the opening's
    frames identify it (Opening.hints); else the palette's (identify.calibrated_hues). One frame
    may show a lamp's light mixed with a neighbour's or the lamp may be called on another's
    light there (an ankle lost in its own glow on the floor, called the far knee): the tracker
    would then look for it in that colour all take long."""
    det = opening.detections[opening.frame]
    hues = calibrated_hues(det, opening.chosen, palette)
    chosen = opening.chosen >= 0
    if not chosen.any():
        return hues
    rows = [hues]
    for k, hint in enumerate(opening.hints):
        if hint is None or k == opening.frame:
            continue
        seen = chosen & (hint >= 0)
        row = np.full(len(LAMPS), np.nan)
        if seen.any():
            row[seen] = opening.detections[k].hue[hint[seen]]
        rows.append(row)
    return circular_median(np.array(rows), hues)


def circular_median(samples: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Per column of samples (k, 15) degrees (NaN: none), the median of its finite samples
    measured as signed offsets from centre (15,), which a column without samples keeps."""
    offset = (samples - centre[None, :] + 180.0) % 360.0 - 180.0
    out = np.array(centre, dtype=float)
    finite = np.isfinite(offset)
    for lamp in np.flatnonzero(finite.any(axis=0)):
        out[lamp] = (centre[lamp] + np.median(offset[finite[:, lamp], lamp])) % 360.0
    return out
