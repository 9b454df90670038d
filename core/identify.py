"""First-frame identification (paper 3.6): which candidate is which lamp, by colour and position.

The first frame of every take shows the subject standing. Each lamp has a hue (the palette) and a
place in a standing body: its height as a fraction of the body's height in the image and, in the
front view, its side (right-side lamps appear on the image's left). The candidates are assigned
to lamps all at once by a minimum-cost matching over hue distance and these position priors.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import linear_sum_assignment

from .detect import hue_distance
from .errors import LampsNotFoundError
from .lamps import EXPECTED_VISIBLE, LAMPS, SHARED_WITH_FRONT
from .settings import Settings
from .types import Detection


class StandingPrior(NamedTuple):
    """Where a lamp lies in a standing body: height range from the head (0) to the ankles (1)."""

    low: float
    high: float


#: Heights allow arms hanging down, held out in a T or raised a little.
STANDING: dict[str, StandingPrior] = {
    "head": StandingPrior(0.0, 0.05),
    "neck": StandingPrior(0.08, 0.18),
    "shoulder.R": StandingPrior(0.12, 0.24), "shoulder.L": StandingPrior(0.12, 0.24),
    "elbow.R": StandingPrior(0.05, 0.45), "elbow.L": StandingPrior(0.05, 0.45),
    "wrist.R": StandingPrior(0.0, 0.62), "wrist.L": StandingPrior(0.0, 0.62),
    "waist": StandingPrior(0.35, 0.52),
    "hip.R": StandingPrior(0.42, 0.60), "hip.L": StandingPrior(0.42, 0.60),
    "knee.R": StandingPrior(0.62, 0.82), "knee.L": StandingPrior(0.62, 0.82),
    "ankle.R": StandingPrior(0.88, 1.0), "ankle.L": StandingPrior(0.88, 1.0),
}

#: Cost weights: a hue error of HUE_SCALE degrees costs 1, and so does being HEIGHT_SCALE of the
#: body height outside a lamp's height range, or SIDE_SCALE on the wrong side of the centre line.
HUE_SCALE = 20.0
HEIGHT_SCALE = 0.05
SIDE_SCALE = 0.03
#: Extra cost of calling a candidate a far-side lamp in a side view: those are usually hidden, so
#: a near-side lamp of the same hue takes the candidate first.
FAR_SIDE_COST = 3.0
#: A pairing that costs more than this is no match: the lamp counts as not found.
MAX_COST = 9.0


def _side_sign(name: str, view: str) -> int:
    """Expected sign of (x - centre) in the image: right-side lamps are on the image's left."""
    if view != "front":
        return 0
    return -1 if name.endswith(".R") else (1 if name.endswith(".L") else 0)


def assignment_cost(det: Detection, view: str, palette: dict[str, float]) -> np.ndarray:
    """Cost of calling candidate j lamp i, shape (15, n)."""
    xy = det.xy
    top, bottom = xy[:, 1].min(), xy[:, 1].max()
    span = max(bottom - top, 1.0)
    height = (xy[:, 1] - top) / span
    centre = np.median(xy[:, 0])
    across = (xy[:, 0] - centre) / span
    cost = np.empty((len(LAMPS), len(xy)))
    for i, name in enumerate(LAMPS):
        hue_cost = (np.nan_to_num(hue_distance(det.hue, palette[name]), nan=180.0) / HUE_SCALE) ** 2
        prior = STANDING[name]
        outside = np.maximum(prior.low - height, 0) + np.maximum(height - prior.high, 0)
        side = _side_sign(name, view)
        wrong_side = np.maximum(-side * across, 0) if side else 0.0
        far = FAR_SIDE_COST if view != "front" and name not in SHARED_WITH_FRONT[view] else 0.0
        cost[i] = hue_cost + outside / HEIGHT_SCALE + wrong_side / SIDE_SCALE + far
    return cost


def identify_first_frame(det: Detection, view: str, settings: Settings,
                         source: str = "") -> np.ndarray:
    """Index of the candidate that is each lamp in the first frame (-1: not seen), shape (15,).

    Every lamp in EXPECTED_VISIBLE[view] must be found; otherwise LampsNotFoundError names the
    missing ones. source names the take in messages.
    """
    label = source or view
    expected = EXPECTED_VISIBLE[view]
    if len(det.xy) == 0:
        raise LampsNotFoundError(
            f"{label}: found no lamps in frame 0; is the room dark and are the lamps lit?")
    cost = assignment_cost(det, view, settings.palette)
    rows, cols = linear_sum_assignment(np.minimum(cost, MAX_COST * 10))
    chosen = np.full(len(LAMPS), -1)
    for i, j in zip(rows, cols):
        if cost[i, j] <= MAX_COST:
            chosen[i] = j
    missing = [n for n in expected if chosen[LAMPS.index(n)] < 0]
    if missing:
        found = len(expected) - len(missing)
        raise LampsNotFoundError(
            f"{label}: found {found} of {len(expected)} lamps in frame 0; missing: "
            + ", ".join(missing)
            + " (check they are lit, in the frame, and that their colours match the palette)")
    return chosen
