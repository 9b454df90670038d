"""The torso's distances that the pose hardly changes: shared by the one-ray fill (rays) and
the depth fit (depths)."""
from __future__ import annotations

import numpy as np

from ..lamps import LAMPS, mirror_name

#: Pairs of torso lamps whose distance stays about the same in any pose (not the segments:
#: those are held by their own terms): across the shoulders and the hips, each shoulder to the
#: waist and the same side's hip, each hip to the neck.
TORSO_PAIRS: tuple[tuple[str, str], ...] = (
    ("shoulder.R", "shoulder.L"), ("hip.R", "hip.L"),
    ("shoulder.R", "waist"), ("shoulder.L", "waist"),
    ("shoulder.R", "hip.R"), ("shoulder.L", "hip.L"),
    ("hip.R", "neck"), ("hip.L", "neck"),
)
#: TORSO_PAIRS as lamp indices.
TORSO_PAIR_INDEX: list[tuple[int, int]] = [(LAMPS.index(a), LAMPS.index(b)) for a, b in TORSO_PAIRS]


def pair_distances(points: np.ndarray, pairs: list[tuple[int, int]]) -> np.ndarray:
    """Each pair's median distance over the frames where both its lamps are known (points
    (F, 15, 3)), its mirror pair's where it never was (NaN if neither was)."""
    def median(i, j):
        d = np.linalg.norm(points[:, i] - points[:, j], axis=-1)
        return np.nanmedian(d) if np.isfinite(d).any() else np.nan

    def mirror(i):
        other = partner(LAMPS[i])
        return i if other is None else other

    out = np.array([median(i, j) for i, j in pairs])
    for k, (i, j) in enumerate(pairs):
        if not np.isfinite(out[k]):
            out[k] = median(mirror(i), mirror(j))
    return out


def partner(name: str) -> int | None:
    """The index of a side lamp's partner on the other side (None for the centre lamps)."""
    other = mirror_name(name)
    return None if other is None else LAMPS.index(other)
