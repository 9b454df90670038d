"""A lamp a take does not show, carried by a lamp it does show on the same rigid part.

Where a take hides a lamp (a side take's waist behind the near hip, its neck behind the near
shoulder), a partner on the same rigid part of the body is often seen: the hidden lamp is put
where it last stood beside that partner (the nearest frame showing both, before or after),
moved as the partner moved since. Used to fit a take's camera to a base frame that hides a lamp
(modes), and to read a side take's hidden centre-line lamps (fused).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..lamps import INTERPOLATED, LAMP_INDEX, LAMPS, MEASURED, SPLIT, TRUNK_LAMPS
from ..values import Track

#: Each lamp's partners, best first: lamps on the same rigid part, or the nearest joint.
PARTNERS: dict[str, tuple[str, ...]] = {
    "head": ("neck", "shoulder.R", "shoulder.L"),
    "neck": ("shoulder.R", "shoulder.L", "head"),
    "shoulder.R": ("neck", "shoulder.L"), "shoulder.L": ("neck", "shoulder.R"),
    "waist": ("hip.R", "hip.L", "neck"),
    "hip.R": ("waist", "hip.L"), "hip.L": ("waist", "hip.R"),
    "elbow.R": ("shoulder.R",), "elbow.L": ("shoulder.L",),
    "wrist.R": ("elbow.R",), "wrist.L": ("elbow.L",),
    "knee.R": ("hip.R",), "knee.L": ("hip.L",),
    "ankle.R": ("ankle.L", "knee.R"), "ankle.L": ("ankle.R", "knee.L"),
}


def nearest_frames(usable: np.ndarray) -> np.ndarray:
    """For each frame, the nearest frame (before or after) where `usable` (F,) holds, (F,) int;
    -1 everywhere when it never holds."""
    frames = np.arange(len(usable))
    known = np.flatnonzero(usable)
    if known.size == 0:
        return np.full(len(usable), -1)
    right = np.clip(np.searchsorted(known, frames), 0, known.size - 1)
    left = np.clip(right - 1, 0, known.size - 1)
    pick = np.where(np.abs(known[left] - frames) <= np.abs(known[right] - frames), left, right)
    return known[pick]


def carried(xy: np.ndarray, seen: np.ndarray, lamp: int, partner: int
            ) -> tuple[np.ndarray, np.ndarray]:
    """Lamp `lamp` per frame as `partner` carries it: its position in the nearest frame showing
    both, plus the partner's move since (NaN where the partner is unseen). xy (F, 15, 2), seen
    (F, 15) bool. Returns (positions (F, 2), frames from that nearest frame (F,), inf where
    none)."""
    k = nearest_frames(seen[:, lamp] & seen[:, partner])
    if k[0] < 0:
        return np.full((len(xy), 2), np.nan), np.full(len(xy), np.inf)
    moved = xy[:, partner] - xy[k, partner]
    ok = seen[:, partner]
    gap = np.where(ok, np.abs(k - np.arange(len(xy))), np.inf)
    return np.where(ok[:, None], xy[k, lamp] + moved, np.nan), gap.astype(float)


def carry_hidden(xy: np.ndarray, seen: np.ndarray, lamps: tuple[str, ...] = tuple(LAMPS),
                 max_gap: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """xy (F, 15, 2) with the unseen positions of `lamps` carried by their partners (PARTNERS):
    per frame the partner that saw both nearest in time, within max_gap frames. Returns (the
    filled copy, (F, 15) bool where filled)."""
    out = xy.copy()
    filled = np.zeros(seen.shape, bool)
    for name in lamps:
        i = LAMP_INDEX[name]
        best_gap = np.full(len(xy), np.inf)
        for partner in PARTNERS[name]:
            position, gap = carried(xy, seen, i, LAMP_INDEX[partner])
            better = ~seen[:, i] & (gap < best_gap) & (gap <= max_gap)
            out[better, i] = position[better]
            best_gap = np.where(better, gap, best_gap)
        filled[:, i] = np.isfinite(best_gap)
    return out, filled


#: The lamps perspective.fit_view fits a view to, in groups of which it needs one: the waist
#: (the view's origin), the head and the ankles (its distance, from their span).
FITTED = (("waist",), ("head",), ("ankle.R", "ankle.L"))


def frame_with_hidden(xy: np.ndarray, seen: np.ndarray, index: int, max_gap: float,
                      later: bool = False, carried: tuple | None = None) -> np.ndarray:
    """The lamps (15, 2) at frame `index`: seen ones as they are; a hidden trunk lamp (TRUNK_LAMPS)
    carried by a partner that saw it within max_gap frames (carry_hidden); any other at its
    last sighting before `index`; the waist, which fixes a view's origin, at its first
    sighting after when none of these is known; else NaN. later: the head and the ankles too
    (FITTED: they fix the view's distance), where none of a group is known so (a take that
    starts black or fades in shows nothing in its first frame). carried: carry_hidden(xy,
    seen, TRUNK_LAMPS, max_gap) where the caller has it already (the same for every index)."""
    filled, done = carried if carried is not None else carry_hidden(xy, seen, TRUNK_LAMPS,
                                                                     max_gap)
    at = filled[index].copy()
    for i in np.flatnonzero(~seen[index] & ~done[index]):
        before = np.flatnonzero(seen[:index + 1, i])
        at[i] = xy[before[-1], i] if before.size else np.nan
    for group in FITTED if later else FITTED[:1]:
        lamps = [LAMP_INDEX[n] for n in group]
        if np.isnan(at[lamps, 0]).all():
            for i in lamps:
                after = np.flatnonzero(seen[index:, i]) + index
                if after.size:
                    at[i] = xy[after[0], i]
    return at


def carried_track(track: Track, lamps: tuple[str, ...], max_gap: float) -> Track:
    """The track with the hidden positions of `lamps` carried by their partners within max_gap
    frames (carry_hidden), marked INTERPOLATED."""
    seen = np.isin(track.state, (MEASURED, SPLIT, INTERPOLATED))
    xy, filled = carry_hidden(track.xy, seen, lamps, max_gap)
    new = filled & ~seen
    return replace(track, xy=np.where(new[..., None], xy, track.xy),
                   state=np.where(new, INTERPOLATED, track.state).astype(track.state.dtype))
