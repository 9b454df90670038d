"""Lamps seen by one camera only: placed on that camera's ray at the depth the skeleton allows.

A lamp's segment (lamps.SEGMENTS) joins it to its parent lamp; its length is the median of the
frames where both lamps were triangulated (its mirror's where it never was). On the ray o + s d
the lamp lies where the distance to its parent equals that length: the two roots of a
quadratic. Of the two, the take's path keeps the smoothest one that starts near the lamp's
partner on the other side (smoothest_path); where the ray passes too far from the parent, or
the length was never measured, the lamp goes to the ray's closest point to its parent.
"""
from __future__ import annotations

import numpy as np

from ..lamps import AXES, CHILDREN, LAMPS, SEGMENTS

#: The weight of a lamp's first distance to its partner against its squared steps
#: (smoothest_path).
PARTNER_WEIGHT = 0.01


def segment_lengths(points: np.ndarray) -> np.ndarray:
    """(14,) each segment's median length over frames where both its lamps are known (NaN:
    never)."""
    lengths = np.linalg.norm(points[:, CHILDREN] - points[:, AXES], axis=-1)
    with np.errstate(all="ignore"):
        return np.array([np.nanmedian(c) if np.isfinite(c).any() else np.nan
                         for c in lengths.T])


def _partner(name: str) -> int | None:
    """The index of a side lamp's partner on the other side (None for the centre lamps)."""
    if name.endswith(".R") or name.endswith(".L"):
        return LAMPS.index(name[:-1] + ("L" if name.endswith(".R") else "R"))
    return None


def fill_single_view(points: np.ndarray, cams: list, xy: list[np.ndarray],
                     weights: list[np.ndarray], seen: np.ndarray) -> tuple[np.ndarray, float]:
    """Points (F, 15, 3) with every lamp seen by exactly one camera placed on its ray (parents
    first), and the share of lamp-frames so placed."""
    points = points.copy()
    lengths = segment_lengths(points)
    never = ~np.isfinite(lengths)
    for k, seg in enumerate(SEGMENTS):
        if not np.isfinite(lengths[k]):
            mirror = [j for j, s in enumerate(SEGMENTS)
                      if s.name == seg.name[:-1] + ("L" if seg.name.endswith("R") else "R")]
            lengths[k] = lengths[mirror[0]] if mirror else np.nan
    # Never triangulated, nor its mirror (a neck no side camera sees): length 0 puts the lamp
    # at its ray's closest point to the parent, across the view as a standing body's torso is.
    lengths = np.nan_to_num(lengths, nan=0.0)
    placed = 0
    for k, seg in enumerate(SEGMENTS):
        child, parent = CHILDREN[k], AXES[k]
        alone = (seen[:, child] == 1) & np.isfinite(points[:, parent]).all(-1)
        if not alone.any() or not np.isfinite(lengths[k]):
            continue
        origin = np.full((len(points), 3), np.nan)
        ray = np.full((len(points), 3), np.nan)
        for cam, p, w in zip(cams, xy, weights):
            mine = alone & (w[:, child] > 0) & np.isfinite(p[:, child, 0])
            origin[mine] = cam.position
            ray[mine] = cam.rays(p[mine, child])
        to_parent = points[:, parent] - origin
        b = (ray * to_parent).sum(-1)
        disc = b ** 2 - ((to_parent ** 2).sum(-1) - lengths[k] ** 2)
        root = np.sqrt(np.maximum(disc, 0.0))
        near, far = origin + (b - root)[:, None] * ray, origin + (b + root)[:, None] * ray
        candidates = np.stack([near, far], axis=1)                    # (F, 2, 3)
        fixed = np.isfinite(points[:, child]).all(-1)
        candidates[fixed] = points[fixed, child][:, None]
        usable = np.flatnonzero(fixed | (alone & np.isfinite(b)))
        partner = _partner(LAMPS[child])
        near_partner = points[usable, partner] if partner is not None else None
        choice = smoothest_path(candidates[usable], near_partner, follow=bool(never[k]))
        pick = alone[usable] & ~fixed[usable]
        points[usable[pick], child] = candidates[usable[pick], choice[pick]]
        placed += int(pick.sum())
    return points, placed / points[..., 0].size


def smoothest_path(candidates: np.ndarray, partner: np.ndarray | None = None,
                   follow: bool = False) -> np.ndarray:
    """(N,) the choice of one of two candidate positions per frame (N, 2, 3) minimising the
    summed squared steps between consecutive frames (Viterbi) plus, in the first frame where
    the lamp's partner on the other side is known (partner (N, 3), NaN elsewhere),
    PARTNER_WEIGHT times the squared distance to it: a body's two sides start at about the
    same depth, which decides between roots the motion alone leaves open (a whole take on the
    wrong one). Later frames follow the motion, where the sides move on their own; with
    `follow` (a lamp no two cameras ever saw, which the motion cannot keep on its root) every
    frame where the partner is known counts."""
    n = len(candidates)
    if n == 0:
        return np.zeros(0, int)
    unary = np.zeros((n, 2))
    known = [] if partner is None else np.flatnonzero(np.isfinite(partner).all(-1))
    for f in known if follow else known[:1]:
        unary[f] = PARTNER_WEIGHT * np.linalg.norm(candidates[f] - partner[f], axis=-1) ** 2
    cost = unary[0]
    back = np.zeros((n, 2), int)
    for f in range(1, n):
        step = np.linalg.norm(candidates[f][None] - candidates[f - 1][:, None], axis=-1) ** 2
        total = cost[:, None] + step                             # (from, to)
        back[f] = np.argmin(total, axis=0)
        cost = total[back[f], [0, 1]] + unary[f]
    choice = np.zeros(n, int)
    choice[-1] = int(np.argmin(cost))
    for f in range(n - 1, 0, -1):
        choice[f - 1] = back[f, choice[f]]
    return choice


def interpolate_unseen(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Points with every still unknown lamp-frame interpolated in time (held past the ends),
    and the share of lamp-frames so filled. A lamp never known stays NaN."""
    points = points.copy()
    frames = np.arange(len(points))
    unknown = ~np.isfinite(points).all(-1)
    for i in range(points.shape[1]):
        known = ~unknown[:, i]
        if known.any() and not known.all():
            for axis in range(3):
                points[~known, i, axis] = np.interp(frames[~known], frames[known],
                                                    points[known, i, axis])
    return points, float(unknown.mean())
