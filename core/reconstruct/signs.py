"""Which side of the front's image plane each segment lies on (paper 3.10).

The paper's event matching: in the front take a segment crosses the image plane where its
length comes back to its base length (Fig. 11); the sign of its forward-back angle can only
change there. Between two such crossings, the side take's forward-back coordinate of the
segment's child relative to its axis (Fig. 10), read at the frames the time warp maps to
(sync), says whether the part is in front of the body or behind it (Fig. 12): forward_signs.

In fused mode more evidence decides. Foreshortening (paper 3.9.2) knows a segment's angle out
of the image plane but not whether it points toward the camera or away. The side takes say so
where they read both its lamps; where they do not, a shoulder or hip takes the rigid trunk's
(trunk_signs), a limb whose axis a side take hides takes its child's depth (lone_child_signs),
and over time a sign changes only where the front's foreshortening lets the segment pass
through the plane (consistent_signs), so a few frames of another performance's arm are
outvoted.
"""
from __future__ import annotations

import numpy as np

from .foreshortening import frame_axes, nearer_than_middle, unit
from ..lamps import AXES, CHILDREN, LAMP_INDEX, SEGMENTS, SIDE_VIEW_OF, mirror_name

#: A front crossing is a local minimum of the forward-back angle below this many degrees.
CROSSING_DEGREES = 25.0
#: Side samples taken only where the front says the part is at least this far out of the plane.
SIGN_MIN_DEGREES = 10.0
#: Segments mirrored about a shared axis lamp, each to its partner: the shoulders about the
#: neck, the hips about the waist. They turn with the rigid trunk.
PARTNER: dict[int, int] = {
    s: p for s, seg in enumerate(SEGMENTS) for p, other in enumerate(SEGMENTS)
    if other.axis == seg.axis and other.child == mirror_name(seg.child)}
#: (14,) bool: the shoulders and hips (PARTNER), whose signs the rigid trunk sets (trunk_signs).
TRUNK_SEGMENTS = np.isin(np.arange(len(SEGMENTS)), list(PARTNER))
#: trunk_signs trusts a shoulder's direction from its partner's from this many frames with all
#: four lamps in 3D, no fewer (a side take's few sightings of it may be its elbow's light).
TEMPLATE_FRAMES = 10
#: consistent_signs: a side take's depth reading counts fully for its sign once it puts the
#: child this share of the segment's length off the middle of the two foreshortened meetings
#: (less, in proportion); a frame it does not read counts the sign chosen without it
#: (forward_signs, the trunk, the image plane) with SIGN_PRIOR_WEIGHT.
SIGN_FULL_SHARE = 0.2
SIGN_PRIOR_WEIGHT = 0.1
#: consistent_signs: a segment's sign changes freely where the front's foreshortening puts it
#: within SIGN_FREE_DEGREES of the image plane; further out a change costs SIGN_CHANGE_COST per
#: 10 degrees beyond (a frame's full reading counts 1). Measured on the hard set's different
#: performances (tools/bench_real_takes.py): 20 degrees and 1 as good as 10-25 and 0.3-3, and
#: kept the single-performance takes where they were, as 10 did not (walking: p95 +3 degrees).
SIGN_FREE_DEGREES = 20.0
SIGN_CHANGE_COST = 1.0
#: consistent_signs: a reading whose two lamps no one side take reads together (the left take
#: never sees walking's neck) counts this share: it carries the two takes' depth offset from
#: each other, 0.1-0.25 m on the hard set's walk, of the order of a shoulder's length.
#: Measured (tools/bench_real_takes.py): 0.05-0.15 alike on walk (p95 58.9 -> 53.1), 0.1 best
#: on circles_diff_natural_320; 0 costs twist 0.6.
CROSS_VIEW_WEIGHT = 0.1


def _trunk_axes(points: np.ndarray, s: int) -> np.ndarray:
    """Per frame, the axes (F, 3, 3) of the torso (waist -> neck) and segment s's vector."""
    return frame_axes(points[:, LAMP_INDEX["neck"]] - points[:, LAMP_INDEX["waist"]],
                      points[:, CHILDREN[s]] - points[:, AXES[s]])


def trunk_template(seen: np.ndarray, s: int, least: int = 1) -> np.ndarray | None:
    """The direction (3,) of segment s (a shoulder or hip) in the axes of the torso and its
    partner (the other shoulder or hip): the median over the frames of `seen` (3D points from
    the front and a side, NaN elsewhere) that show all four lamps; None where fewer than
    `least` do."""
    vectors = seen[:, CHILDREN[s]] - seen[:, AXES[s]]
    with np.errstate(invalid="ignore", divide="ignore"):
        coords = np.einsum("fij,fj->fi", _trunk_axes(seen, PARTNER[s]), vectors) \
            / np.linalg.norm(vectors, axis=-1, keepdims=True)
    usable = np.isfinite(coords).all(-1)
    return np.median(coords[usable], axis=0) if usable.sum() >= max(least, 1) else None


def lateral_template(seen: np.ndarray, s: int) -> np.ndarray | None:
    """The direction (3,) of segment s (a shoulder or hip) in the axes of the torso and world
    X: the median over the frames of `seen` showing it with the torso, its partner's mirrored
    across the body's centre plane among them; None where none does."""
    axes = _lateral_axes(seen)
    coords = []
    for k, mirror in ((s, 1.0), (PARTNER[s], -1.0)):
        with np.errstate(invalid="ignore"):
            c = np.einsum("fij,fj->fi", axes, unit(seen[:, CHILDREN[k]] - seen[:, AXES[k]]))
        coords.append(c[np.isfinite(c).all(-1)] * [1.0, mirror, 1.0])
    coords = np.concatenate(coords)
    return unit(np.median(coords, axis=0)) if len(coords) else None


def _lateral_axes(points: np.ndarray) -> np.ndarray:
    """Per frame, the axes (F, 3, 3) of the torso (waist -> neck) and world X."""
    torso = points[:, LAMP_INDEX["neck"]] - points[:, LAMP_INDEX["waist"]]
    return frame_axes(torso, np.broadcast_to([1.0, 0.0, 0.0], torso.shape))


def trunk_expectation(seen: np.ndarray, points: np.ndarray, s: int, length: float,
                      least: int = 1) -> np.ndarray:
    """Where the rigid trunk puts the child of segment s (a shoulder or hip), (F, 3).

    Its direction is held constant in the axes of the torso and its partner (trunk_template
    over `seen`), applied to `points`. NaN where the partner or the torso is unknown.
    """
    template = trunk_template(seen, s, least)
    if template is None:
        return np.full(points.shape[:1] + (3,), np.nan)
    return points[:, AXES[s]] + length * np.einsum("fij,i->fj", _trunk_axes(points, PARTNER[s]),
                                                   template)


def trunk_signs(points: np.ndarray, near: np.ndarray, far: np.ndarray, lengths: np.ndarray,
                signs: np.ndarray, evidence: np.ndarray) -> np.ndarray:
    """signs (F, 14) with each shoulder's and hip's, where no side take gives evidence of it
    (sign_evidence False: a far shoulder behind the trunk, a near one behind its raised arm),
    that of the meeting (near, far) nearer where the rigid trunk puts its child
    (trunk_expectation over points, (F, 15, 3)), else nearer its usual direction from the
    torso (lateral_template): the shoulders sit behind the neck lamp on the throat."""
    signs = signs.copy()
    axes = _lateral_axes(points)
    for s in PARTNER:
        expected = trunk_expectation(points, points, s, lengths[s], TEMPLATE_FRAMES)[:, 1] \
            - points[:, AXES[s], 1]
        usual = lateral_template(points, s)
        if usual is not None:
            lateral = lengths[s] * np.einsum("fij,i->fj", axes, usual)[:, 1]
            expected = np.where(np.isfinite(expected), expected, lateral)
        nearer = np.abs(near[:, s, 1] - expected) <= np.abs(far[:, s, 1] - expected)
        todo = np.isfinite(expected) & ~evidence[:, s]
        signs[todo, s] = np.where(nearer, 1.0, -1.0)[todo]
    return signs


def lone_child_signs(points: np.ndarray, near: np.ndarray, far: np.ndarray,
                     axis_forward: np.ndarray, signs: np.ndarray,
                     evidence: np.ndarray) -> np.ndarray:
    """signs (F, 14) with each segment's, where no side take gives evidence of it (evidence
    False) but one reads its child's depth and not its axis' (a shoulder behind its raised arm,
    the elbow seen), that of the meeting (near, far, from the axis at axis_forward (F, 14))
    nearer the child's depth (points (F, 15, 3), NaN where a lamp has no side depth)."""
    child = points[:, CHILDREN, 1]
    lone = ~evidence & np.isfinite(child) & ~np.isfinite(points[:, AXES, 1])
    with np.errstate(invalid="ignore"):
        nearer = np.abs(axis_forward + near[..., 1] - child) \
            <= np.abs(axis_forward + far[..., 1] - child)
    return np.where(lone, np.where(nearer, 1.0, -1.0), signs)


def consistent_signs(points: np.ndarray, near: np.ndarray, far: np.ndarray,
                     angle: np.ndarray, lengths: np.ndarray, signs: np.ndarray,
                     one_view: np.ndarray | None = None) -> np.ndarray:
    """Each segment's forward/back sign per front frame (F, 14), consistent over time.

    A side take's depth (points, (F, 15, 3), NaN where a lamp has none) shows its own
    performance: frame by frame it may put a part on the other side of the image plane than
    the front's, at a moment the front's foreshortening (angle, degrees, (F, 14); near, far:
    foreshortening.foreshortened) shows the part well out of the plane, where it cannot have
    crossed. Per segment, the sign sequence that agrees best with the side readings (each
    weighted by how far off the image plane it puts the child: SIGN_FULL_SHARE; the frames it
    does not read by `signs`, SIGN_PRIOR_WEIGHT; where one_view (F, 14) is given, a reading no
    single side take makes of both lamps by CROSS_VIEW_WEIGHT) less the cost of its changes
    (SIGN_CHANGE_COST beyond SIGN_FREE_DEGREES of the front's angle), by dynamic programming."""
    known = np.isfinite(points[:, CHILDREN] - points[:, AXES]).all(-1)
    off = np.nan_to_num(nearer_than_middle(points, near, far))
    reading = np.sign(off) * np.minimum(np.abs(off) / (SIGN_FULL_SHARE * lengths), 1.0)
    if one_view is not None:
        reading = np.where(one_view, reading, CROSS_VIEW_WEIGHT * reading)
    votes = np.where(known, reading, SIGN_PRIOR_WEIGHT * np.sign(signs))
    costs = SIGN_CHANGE_COST * np.maximum(np.nan_to_num(angle) - SIGN_FREE_DEGREES, 0.0) / 10.0
    return np.stack([_best_signs(votes[:, s], costs[:, s]) for s in range(votes.shape[1])], -1)


def _best_signs(votes: np.ndarray, costs: np.ndarray) -> np.ndarray:
    """The +1/-1 sequence maximising sum(sign * votes) less costs[k] at each change into frame
    k (Viterbi over two states; a tie keeps the sign, and +1 wins at the start)."""
    frames = len(votes)
    score = np.array([votes[0], -votes[0]])                 # states +1, -1
    came_from = np.zeros((frames, 2), int)
    for k in range(1, frames):
        switched = score[::-1] - costs[k]
        came_from[k] = np.where(score >= switched, [0, 1], [1, 0])
        score = np.maximum(score, switched) + np.array([votes[k], -votes[k]])
    state = int(np.argmax(score))
    out = np.empty(frames)
    for k in range(frames - 1, -1, -1):
        out[k] = 1.0 if state == 0 else -1.0
        state = came_from[k, state]
    return out


def crossings(fb_degrees: np.ndarray) -> list[np.ndarray]:
    """Front frames where each segment crosses the image plane (Fig. 11's reference points)."""
    events = []
    for s in range(fb_degrees.shape[1]):
        a = fb_degrees[:, s]
        interior = (a[1:-1] < a[:-2]) & (a[1:-1] <= a[2:]) & (a[1:-1] < CROSSING_DEGREES)
        events.append(np.flatnonzero(interior) + 1)
    return events


def forward_signs(fb_degrees: np.ndarray, side_offsets: dict[str, np.ndarray],
                  maps: dict[str, np.ndarray]) -> np.ndarray:
    """+1 (in front of the body) or -1 (behind) per front frame and segment, (F, 14).

    Between two crossings of a segment, the sign is that of the median forward offset the side
    take that sees the segment's child shows over the mapped frames. An interval the side take
    says nothing about keeps the sign before it (in front, at the start).
    """
    frames = fb_degrees.shape[0]
    signs = np.ones((frames, len(SEGMENTS)))
    for s, (segment, events) in enumerate(zip(SEGMENTS, crossings(fb_degrees))):
        view = SIDE_VIEW_OF[segment.child]
        offsets = side_offsets[view][maps[view], s]
        bounds = np.concatenate([[0], events, [frames]])
        sign = 1.0
        for a, b in zip(bounds[:-1], bounds[1:]):
            span = slice(a, b)
            usable = np.isfinite(offsets[span]) & (fb_degrees[span, s] >= SIGN_MIN_DEGREES)
            if usable.any():
                median = np.median(offsets[span][usable])
                if median != 0:
                    sign = float(np.sign(median))
            signs[span, s] = sign
    return signs
