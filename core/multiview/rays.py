"""Lamps seen by one camera only: placed on that camera's ray at the depth the skeleton allows.

A lamp's segment (lamps.SEGMENTS) joins it to its parent lamp; its length is the median of the
frames where both lamps were triangulated (its mirror's where it never was). On the ray o + s d the
lamp lies where the distance to its parent equals that length: the two roots of a quadratic. Of the
two, the take's path keeps the smoothest one that starts near the lamp's partner on the other side,
keeps its children that two cameras placed at their segments' lengths and its torso distances
(torso.TORSO_PAIRS) to the lamps two cameras placed, never bends a knee forward and stays out of the
sight of the cameras that missed it (sightlines.visible; smoothest_path); where the ray passes too
far from the parent, the lamp goes to the ray's closest point to its parent. A length never measured
is its mirror's, but at most what the rays show: the farthest the parent lies from them (the bone
seen across the view), which is also the length where the mirror was never measured either. A lamp
no camera sees keeps its bone (interpolate_unseen).
"""
from __future__ import annotations

import numpy as np

from .sightlines import visible
from .torso import TORSO_PAIR_INDEX, pair_distances, partner
from ..lamps import AXES, CHILDREN, LAMP_INDEX, LAMPS, SEGMENT_INDEX, SEGMENTS, mirror_name

#: The weight of a lamp's first distance to its partner against its squared steps
#: (smoothest_path).
PARTNER_WEIGHT = 0.01
#: A segment no two cameras measured is as long as this percentile of its lamp's rays'
#: distances from its parent (the bone seen across the view at its longest).
LENGTH_PERCENTILE = 99.0
#: The weight of an ankle's squared distance in front of its thigh's line (a knee bent the
#: way it cannot) against the squared steps.
HINGE_WEIGHT = 1.0
#: The weight of a candidate's squared misfit (the points' units) to its children's segment
#: lengths, where two cameras placed the child, against the squared steps.
CHILD_WEIGHT = 0.03
#: The cost of a candidate place that a camera which kept no observation of the lamp would see
#: (sightlines.visible), per such camera, in squared torso lengths against the squared steps.
MISSED_WEIGHT = 0.015
#: The weight of a candidate's squared misfit (the points' units) to the torso's distances
#: (torso.TORSO_PAIRS, their medians over the frames two cameras placed both lamps) from the
#: lamps two cameras placed in that frame, against the squared steps.
TORSO_WEIGHT = 1.0


def segment_lengths(points: np.ndarray) -> np.ndarray:
    """(14,) each segment's median length over frames where both its lamps are known (NaN:
    never)."""
    lengths = np.linalg.norm(points[:, CHILDREN] - points[:, AXES], axis=-1)
    with np.errstate(all="ignore"):
        return np.array([np.nanmedian(c) if np.isfinite(c).any() else np.nan
                         for c in lengths.T])


def fill_single_view(points: np.ndarray, cams: list, xy: list[np.ndarray],
                     weights: list[np.ndarray], seen: np.ndarray) -> tuple[np.ndarray, float]:
    """Points (F, 15, 3) with every lamp seen by exactly one camera placed on its ray (parents
    first), and the share of lamp-frames so placed."""
    points = points.copy()
    held = points.copy()                      # the lamps two cameras or more placed
    lengths = segment_lengths(points)
    never = ~np.isfinite(lengths)
    for k, seg in enumerate(SEGMENTS):
        if not np.isfinite(lengths[k]):
            mirror = SEGMENT_INDEX.get(mirror_name(seg.name))
            lengths[k] = lengths[mirror] if mirror is not None else np.nan
    pairs = TORSO_PAIR_INDEX
    distances = pair_distances(held, pairs)
    placed = 0
    for k, seg in enumerate(SEGMENTS):
        child, parent = CHILDREN[k], AXES[k]
        alone = (seen[:, child] == 1) & np.isfinite(points[:, parent]).all(-1)
        if not alone.any():
            continue
        origin = np.full((len(points), 3), np.nan)
        ray = np.full((len(points), 3), np.nan)
        for cam, p, w in zip(cams, xy, weights):
            mine = alone & (w[:, child] > 0) & np.isfinite(p[:, child, 0])
            origin[mine] = cam.position
            ray[mine] = cam.rays(p[mine, child])
        to_parent = points[:, parent] - origin
        b = (ray * to_parent).sum(-1)
        if never[k]:                 # its mirror's length, if the rays allow it
            lengths[k] = np.fmin(lengths[k], _seen_length((to_parent ** 2).sum(-1) - b ** 2))
        disc = b ** 2 - ((to_parent ** 2).sum(-1) - lengths[k] ** 2)
        root = np.sqrt(np.maximum(disc, 0.0))
        near, far = origin + (b - root)[:, None] * ray, origin + (b + root)[:, None] * ray
        candidates = np.stack([near, far], axis=1)                    # (F, 2, 3)
        fixed = np.isfinite(points[:, child]).all(-1)
        candidates[fixed] = points[fixed, child][:, None]
        usable = np.flatnonzero(fixed | (alone & np.isfinite(b)))
        other = partner(LAMPS[child])
        near_partner = points[usable, other] if other is not None else None
        bent = _knee_bent_forward(points, k, candidates)[usable]
        unary = (HINGE_WEIGHT * bent ** 2
                 + CHILD_WEIGHT * _children_misfit(candidates[usable], held[usable], child,
                                                   lengths)
                 + TORSO_WEIGHT * _torso_misfit(candidates[usable], held[usable], child,
                                                pairs, distances))
        if np.isfinite(lengths[0]):
            unary += MISSED_WEIGHT * lengths[0] ** 2 * _shown_to_others(
                cams, weights, child, candidates, points, lengths[0], usable)
        choice = smoothest_path(candidates[usable], near_partner, follow=bool(never[k]),
                                unary=unary)
        pick = alone[usable] & ~fixed[usable]
        points[usable[pick], child] = candidates[usable[pick], choice[pick]]
        placed += int(pick.sum())
    return points, placed / points[..., 0].size


def _shown_to_others(cams: list, weights: list[np.ndarray], lamp: int, candidates: np.ndarray,
                     points: np.ndarray, torso: float, frames: np.ndarray) -> np.ndarray:
    """(len(frames), 2) per candidate place (F, 2, 3) of `lamp` in `frames`, how many cameras
    that kept no observation of it there would see it (sightlines.visible, the body the lamps placed
    so far). A camera misses a lamp mostly where the body hides it: jacks3_320's wrist.L on
    the front's ray, hidden from both side cameras behind its own arm, took the root in front
    of its elbow's plane in 61 of 99 frames where the truth lies 3 cm or more off it, 18 with
    this."""
    out = np.zeros((len(frames), 2))
    others = np.ones(points.shape[1], bool)
    others[lamp] = False
    whole = np.isfinite(points[frames][:, others]).all((-1, -2))
    for cam, w in zip(cams, weights):
        missed = np.flatnonzero((w[frames, lamp] <= 0) & whole)
        for c in range(2):
            f = frames[missed]
            out[missed, c] += visible(cam, lamp, candidates[f, c], points[f], torso)
    return out


def _children_misfit(candidates: np.ndarray, held: np.ndarray, lamp: int,
                     lengths: np.ndarray) -> np.ndarray:
    """(F, 2) the summed squared misfit of each candidate place (F, 2, 3) of `lamp` to its
    children's segment lengths, over the children two cameras placed in that frame (held
    (F, 15, 3), NaN elsewhere). Of the lamp's two places on its ray, one each side of its
    parent's, a child seen twice tells which where the motion cannot (where the roots meet,
    both branches leave as smoothly): twist3_1080's neck on the front's ray, placed on the
    wrong side in 37 of its 137 frames about 3 cm or more off its parent's plane without it, 1
    with it."""
    out = np.zeros(candidates.shape[:2])
    for j in np.flatnonzero(AXES == lamp):
        if np.isfinite(lengths[j]):
            child = held[:, CHILDREN[j], None]
            miss = np.linalg.norm(candidates - child, axis=-1) - lengths[j]
            out += np.nan_to_num(miss, nan=0.0) ** 2
    return out


def _torso_misfit(candidates: np.ndarray, held: np.ndarray, lamp: int,
                  pairs: list[tuple[int, int]], distances: np.ndarray) -> np.ndarray:
    """(F, 2) the summed squared misfit of each candidate place (F, 2, 3) of `lamp` to its
    torso distances (pairs, at `distances`), over the pair's other lamps two cameras placed in
    that frame (held (F, 15, 3), NaN elsewhere). A shoulder on the front's ray with its arm
    swinging across the view has two places about as smooth; the torso's shape tells which:
    jacks3_320's shoulders, on a wrong root after the fit in 44 frames, left its arms 4 deg
    and more out in most of them (bone p95 15.2 -> 8.8 deg)."""
    out = np.zeros(candidates.shape[:2])
    for (i, j), distance in zip(pairs, distances):
        if lamp not in (i, j) or not np.isfinite(distance):
            continue
        other = held[:, j if lamp == i else i, None]
        miss = np.linalg.norm(candidates - other, axis=-1) - distance
        out += np.nan_to_num(miss, nan=0.0) ** 2
    return out


def _seen_length(across: np.ndarray) -> float:
    """A segment's length never triangulated, from its lamp's rays: across (F,), the squared
    distance of the parent from each frame's ray, the length's projection across it, which
    reaches the whole length where the bone lies across the view (a standing torso, arms out
    to the side); its LENGTH_PERCENTILE over the take. A mirror's length longer than that
    (jacks2_640's shoulder.R from shoulder.L, 10% longer than the truth) would force the
    lamp out of its parent's plane in every frame, on one side or the other."""
    across = across[np.isfinite(across)]
    if not across.size:
        return 0.0
    return float(np.sqrt(max(np.percentile(across, LENGTH_PERCENTILE), 0.0)))


def _knee_bent_forward(points: np.ndarray, k: int, candidates: np.ndarray) -> np.ndarray:
    """(F, 2) how far (the points' units) each candidate ankle of segment k lies in front of
    its thigh's line, which a knee cannot bend: 0 for segments other than the shins, for a
    candidate behind the line, and where the hip, knee or trunk is unknown. Front is where
    the body faces, from its trunk lamps (across from right to left, crossed with up)."""
    name = SEGMENTS[k].name
    out = np.zeros(candidates.shape[:2])
    if not name.startswith("shin."):
        return out
    knee, hip = AXES[k], LAMP_INDEX["hip" + name[-2:]]
    across = sum(points[:, LAMP_INDEX[f"{p}.L"]] - points[:, LAMP_INDEX[f"{p}.R"]]
                 for p in ("hip", "shoulder"))
    up = points[:, LAMP_INDEX["neck"]] - points[:, LAMP_INDEX["waist"]]
    front = np.cross(across, up)
    front /= np.linalg.norm(front, axis=-1, keepdims=True)
    thigh = points[:, knee] - points[:, hip]
    thigh /= np.linalg.norm(thigh, axis=-1, keepdims=True)
    off = candidates - points[:, knee, None]
    off -= (off * thigh[:, None]).sum(-1, keepdims=True) * thigh[:, None]   # off the line
    ahead = (off * front[:, None]).sum(-1)
    return np.nan_to_num(np.maximum(ahead, 0.0), nan=0.0)


def smoothest_path(candidates: np.ndarray, partner: np.ndarray | None = None,
                   follow: bool = False, unary: np.ndarray | None = None) -> np.ndarray:
    """(N,) the choice of one of two candidate positions per frame (N, 2, 3) minimising the
    summed squared steps between consecutive frames (Viterbi) plus, in the first frame where
    the lamp's partner on the other side is known (partner (N, 3), NaN elsewhere),
    PARTNER_WEIGHT times the squared distance to it: a body's two sides start at about the
    same depth, which decides between roots the motion alone leaves open (a whole take on the
    wrong one). Later frames follow the motion, where the sides move on their own; with
    `follow` (a lamp no two cameras ever saw, which the motion cannot keep on its root) every
    frame where the partner is known counts. unary: (N, 2) a further cost per candidate."""
    n = len(candidates)
    if n == 0:
        return np.zeros(0, int)
    unary = np.zeros((n, 2)) if unary is None else np.array(unary, float)
    known = [] if partner is None else np.flatnonzero(np.isfinite(partner).all(-1))
    for f in known if follow else known[:1]:
        unary[f] += PARTNER_WEIGHT * np.linalg.norm(candidates[f] - partner[f], axis=-1) ** 2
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
    and the share of lamp-frames so filled. A lamp with a parent (lamps.SEGMENTS, parents
    first) keeps its bone: the direction from its parent is interpolated and the lamp put at
    the bone's length along it, so a limb swinging while hidden turns, not shortens; the root
    (the waist) is interpolated in place. A lamp never known stays NaN."""
    points = points.copy()
    frames = np.arange(len(points))
    unknown = ~np.isfinite(points).all(-1)

    def interpolated(values, known):
        out = values.copy()
        for axis in range(values.shape[1]):
            out[~known, axis] = np.interp(frames[~known], frames[known], values[known, axis])
        return out

    parent_of = dict(zip(CHILDREN.tolist(), AXES.tolist()))
    order = [i for i in range(points.shape[1]) if i not in parent_of] + CHILDREN.tolist()
    for i in order:
        known = ~unknown[:, i]
        if not known.any() or known.all():
            continue
        parent = parent_of.get(i)
        if parent is None:
            points[:, i] = interpolated(points[:, i], known)
            continue
        bone = points[:, i] - points[:, parent]
        known &= np.isfinite(bone).all(-1)
        if not known.any():
            continue
        length = np.linalg.norm(bone, axis=-1)
        direction = interpolated(bone / np.where(known, length, 1.0)[:, None], known)
        direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
        fill = unknown[:, i] & np.isfinite(points[:, parent]).all(-1)
        points[fill, i] = (points[fill, parent]
                           + np.median(length[known]) * direction[fill])
    return points, float(unknown.mean())
