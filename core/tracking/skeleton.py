"""Identities the skeleton vouches for: two lamps of one colour that trade their lights.

Where two lamps' colours cannot tell them apart (a side view's near wrist and the waist, both
magenta once white balance and compression have moved their hues), a wrist that swings up past
the waist may leave its track on the waist's light and the waist's on the wrist's. Motion alone
cannot undo that; the skeleton can: the waist now lies twice its reach from the hip. untangle
looks at each such pair matched in a frame and trades their candidates back where that puts
clearly fewer segments beyond their reach (body.segment_reach).
"""
from __future__ import annotations

import numpy as np

from ..lamps import AXES, CHILDREN, LAMP_INDEX, LAMPS
from .identify import ABOVE

#: A trade must cut the strain (segments' excess beyond their reach, in reaches) by this much.
MIN_GAIN = 0.3
#: Strain of each pair of lamps out of the height order any upright pose keeps (identify.ABOVE:
#: the head above the waist...): a trade never puts the head below the waist to mend a neck
#: that is on a wrong light.
ORDER_STRAIN = 1.0
_UPPER = np.array([LAMP_INDEX[upper] for upper, _ in ABOVE])
_LOWER = np.array([LAMP_INDEX[lower] for _, lower in ABOVE])
#: Each pair of lamps once, (15, 15) bool: a before b.
_PAIRS = np.triu(np.ones((len(LAMPS), len(LAMPS)), bool), 1)


def reach_excess(xy: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """How far each segment's length goes beyond its reach, in reaches, (14,): 0 within it or
    where an end is unknown (NaN)."""
    return _excess(xy, _known(reach))


def _known(reach: np.ndarray) -> np.ndarray:
    """The reaches, NaN where 0 (not known yet), as an unknown end's length is."""
    return np.where(reach > 0, reach, np.nan)


def _excess(xy: np.ndarray, known: np.ndarray) -> np.ndarray:
    """reach_excess, of the reaches _known gives."""
    offset = xy[CHILDREN] - xy[AXES]
    length = np.sqrt(np.add.reduce(offset * offset, axis=1))
    return np.fmax(length / known - 1.0, 0.0)     # fmax: 0 for NaN


def strain(xy: np.ndarray, reach: np.ndarray) -> float:
    """How much lamps at xy (15, 2; NaN: unknown) break the skeleton: the segments' summed
    reach_excess and ORDER_STRAIN per pair of lamps out of height order."""
    return _strain(xy, _known(reach))


def _strain(xy: np.ndarray, known: np.ndarray) -> float:
    """strain, of the reaches _known gives."""
    order = np.add.reduce(xy[_UPPER, 1] >= xy[_LOWER, 1])
    return float(np.add.reduce(_excess(xy, known)) + ORDER_STRAIN * order)


def untangle(chosen: np.ndarray, xy: np.ndarray, swappable: np.ndarray,
             reach: np.ndarray) -> list[tuple[int, int]]:
    """The pairs of lamps whose candidates should be traded, in the order traded.

    chosen (15,): each lamp's candidate this frame (-1: none); xy (n, 2): the candidates;
    swappable (15, 15) bool: lamp a may take lamp b's candidate and b a's (their colours);
    reach (14,) px. A pair is traded when that lowers the strain by at least MIN_GAIN; the
    best trade first, then the next on the traded frame.
    """
    matched = chosen >= 0
    first, second = (swappable & matched[:, None] & matched[None, :] & _PAIRS).nonzero()
    if not first.size:
        return []
    where = np.where(matched[:, None], xy[np.maximum(chosen, 0)], np.nan)
    known = _known(reach)
    base = _strain(where, known)
    if base < MIN_GAIN:     # no trade can gain more than the strain there is
        return []
    pairs = np.stack([first, second], axis=1)
    traded = []
    for _ in range(len(pairs)):
        gains = []
        for a, b in pairs:
            trial = where.copy()
            trial[[a, b]] = trial[[b, a]]
            gains.append(base - _strain(trial, known))
        best = int(np.argmax(gains))
        if gains[best] < MIN_GAIN:
            break
        a, b = pairs[best]
        where[[a, b]] = where[[b, a]]
        base -= gains[best]
        traded.append((int(a), int(b)))
        pairs = np.delete(pairs, best, axis=0)
        if not len(pairs) or base < MIN_GAIN:
            break
    return traded
