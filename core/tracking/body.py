"""What the body's shape tells the tracker: how far each segment's child may lie from its axis
joint (segment_reach, within_reach), the nearest known joint up a lamp's chain (anchors),
segment-length consistency (length_cost) and the whole body's common motion (body_shift)."""
from __future__ import annotations

import numpy as np

from ..lamps import (AXES, CHILDREN, LAMP_INDEX, LAMPS, SEGMENT_INDEX, SEGMENT_SHARE, SEGMENTS,
                     TRUNK_LAMPS)
from ..values import Detection
from .colours import MAX_HUE_GATE

#: A lamp is looked for again within this many times its segment's length of its axis joint.
REACH_MARGIN = 1.25
#: Weight of segment-length consistency against distance to the prediction in a window match.
LENGTH_WEIGHT = 1.0


def _parents() -> dict[int, tuple[int, int]]:
    """lamp -> (axis lamp, segment index); the waist hangs from the neck along the torso."""
    parents = {LAMP_INDEX[s.child]: (LAMP_INDEX[s.axis], k) for k, s in enumerate(SEGMENTS)}
    parents[LAMP_INDEX["waist"]] = (LAMP_INDEX["neck"], SEGMENT_INDEX["torso"])
    return parents


#: lamp -> (axis lamp, segment index) of every lamp but the neck.
PARENTS = _parents()
#: Both directions of every segment, in segment order: (lamp, its other end, segment), (28,).
_PAIR_LAMP = np.stack([CHILDREN, AXES], axis=1).ravel()
_PAIR_OTHER = np.stack([AXES, CHILDREN], axis=1).ravel()
_PAIR_SEGMENT = np.repeat(np.arange(len(SEGMENTS)), 2)


def _slots() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each lamp's segments in segment order, padded to 4: the other end's lamp, the segment,
    and whether the slot is real, (15, 4) each."""
    other, segment = np.zeros((len(LAMPS), 4), int), np.zeros((len(LAMPS), 4), int)
    real = np.zeros((len(LAMPS), 4), bool)
    for lamp in range(len(LAMPS)):
        mine = np.flatnonzero(_PAIR_LAMP == lamp)
        other[lamp, :mine.size] = _PAIR_OTHER[mine]
        segment[lamp, :mine.size] = _PAIR_SEGMENT[mine]
        real[lamp, :mine.size] = True
    return other, segment, real


_SLOT_OTHER, _SLOT_SEGMENT, _SLOT_REAL = _slots()
_LAMP_RANGE = np.arange(len(LAMPS))
#: The lamps of the rigid trunk (head, neck, shoulders, waist, hips): not the limbs'.
_TRUNK = np.isin(LAMPS, TRUNK_LAMPS)


def _chains() -> tuple[np.ndarray, np.ndarray]:
    """The joints up the skeleton from each lamp, nearest first, and the segment crossed to
    reach each, (15, 15) each (the waist's chain goes up the torso to the neck and back)."""
    n = len(LAMPS)
    nodes, segments = np.zeros((n, n), int), np.zeros((n, n), int)
    for lamp in range(n):
        node = lamp
        for step in range(n):
            node, segments[lamp, step] = PARENTS[node]
            nodes[lamp, step] = node
    return nodes, segments


_CHAIN_NODES, _CHAIN_SEGMENTS = _chains()


def offsets(xy: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x, y offsets and distances (px) from each of points (k, 2) to each of xy (n, 2), (k, n)
    each (NaN where a point is unknown)."""
    dx = xy[:, 0] - points[:, 0, None]
    dy = xy[:, 1] - points[:, 1, None]
    return dx, dy, np.sqrt(dx * dx + dy * dy)


def segment_reach(first_xy: np.ndarray) -> np.ndarray:
    """How far (px) each segment's child may lie from its axis joint, (14,), from the first frame.

    The larger of the segment's length in the first frame and its typical share of the body's
    head-to-ankles span (a side view foreshortens limbs held in the frontal plane), with a margin.
    """
    head = first_xy[LAMP_INDEX["head"]]
    ankles = first_xy[[LAMP_INDEX["ankle.R"], LAMP_INDEX["ankle.L"]]]
    span = np.nanmax(ankles[:, 1]) - head[1] if np.isfinite(ankles[:, 1]).any() else np.nan
    reach = []
    for segment, share in zip(SEGMENTS, SEGMENT_SHARE):
        length = np.linalg.norm(first_xy[LAMP_INDEX[segment.child]]
                                - first_xy[LAMP_INDEX[segment.axis]])
        reach.append(REACH_MARGIN * np.nanmax([length, share * span, 0.0]))
    return np.array(reach)


def segment_lengths(xy: np.ndarray) -> np.ndarray:
    """Length (px) of each segment between two lamps with positions, (14,), NaN otherwise."""
    offset = xy[CHILDREN] - xy[AXES]
    return np.sqrt((offset * offset).sum(axis=1))


def length_cost(xy: np.ndarray, lamps: np.ndarray, predicted: np.ndarray, lengths: np.ndarray,
                windows: np.ndarray) -> np.ndarray:
    """Segment-length consistency of lamps[k] taking the candidate at xy[k] (k pairs), (k,).

    The lamps have predictions. For every segment of the lamp whose other end has a prediction
    and whose length was known last frame (lengths, (14,) px, NaN if not): (change of that
    length / the lamp's window)^2, averaged over those segments, times LENGTH_WEIGHT. A wrist
    passing a knee of the same colour keeps to its forearm's length, the knee to its thigh's.
    """
    other = predicted[_SLOT_OTHER[lamps]]
    length = lengths[_SLOT_SEGMENT[lamps]]
    use = _SLOT_REAL[lamps] & np.isfinite(length) & np.isfinite(other[..., 0])
    offset = xy[:, None, :] - other
    change = np.sqrt(np.add.reduce(offset * offset, axis=-1)) - length
    terms = np.where(use, (change / windows[lamps][:, None]) ** 2, 0.0)
    # Summed slot by slot, in segment order.
    return (LENGTH_WEIGHT * np.add.accumulate(terms, axis=1)[:, -1]
            / np.maximum(np.add.reduce(use, axis=1), 1))


def within_reach(predicted: np.ndarray, unseen: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """Predictions of unseen lamps pulled back within their segment's reach of their axis joint.

    A hidden wrist keeps moving along its last velocity, but a child never lies farther from its
    parent than the segment's reach: (15, 2) px, a copy; parents are placed first (SEGMENTS is
    ordered parents before children), lamps seen the frame before are left where they are.
    """
    pulled = unseen[CHILDREN] & np.isfinite(predicted[CHILDREN, 0]) & np.isfinite(reach)
    out = predicted.copy()
    if not pulled.any():
        return out
    for child, axis, limit in zip(CHILDREN[pulled], AXES[pulled], reach[pulled]):
        if not np.isfinite(out[axis, 0]):
            continue
        offset = out[child] - out[axis]
        distance = float(np.hypot(*offset))
        if distance > limit:
            out[child] = out[axis] + offset * (limit / distance)
    return out


def near_neighbours(xy: np.ndarray, predicted: np.ndarray, lost: np.ndarray,
                    reach: np.ndarray) -> np.ndarray:
    """(15, k) bool: whether each lamp taking each of the candidates at xy (k, 2) lies, if it is
    a trunk lamp (_TRUNK), within its segment's reach of every neighbour (the other end of each
    of its segments) seen the frame before (lost False, with a prediction, (15, 2) px). A neck
    lost behind crossed arms is not found again on a wrist's light below the head."""
    other = predicted[_SLOT_OTHER]                                    # (15, 4, 2)
    use = _SLOT_REAL & ~lost[_SLOT_OTHER] & np.isfinite(other[..., 0]) & _TRUNK[:, None]
    d = np.hypot(xy[:, 0] - other[..., 0, None], xy[:, 1] - other[..., 1, None])  # (15, 4, k)
    limit = reach[_SLOT_SEGMENT][..., None]
    with np.errstate(invalid="ignore"):
        return (~use[..., None] | (d <= limit)).all(axis=1)


def anchors(predicted: np.ndarray, reach: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each lamp, the expected position of its nearest known joint up the skeleton, how far
    from it the lamp can be, and how many segments away it is: ((15, 2) px, NaN where no joint
    up the chain is known; (15,) px; (15,) int).

    Up the chain from a lamp, the first joint with a prediction; the reach is the sum of the
    segment reaches on the way (the waist's chain goes up the torso to the neck).
    """
    known = np.isfinite(predicted[_CHAIN_NODES, 0])
    found = known.any(axis=1)
    step = known.argmax(axis=1)
    where = np.where(found[:, None], predicted[_CHAIN_NODES[_LAMP_RANGE, step]], np.nan)
    far = np.where(found, np.cumsum(reach[_CHAIN_SEGMENTS], axis=1)[_LAMP_RANGE, step], np.nan)
    return where, far, np.where(found, step + 1, 0)


def near_anchor(xy: np.ndarray, predicted: np.ndarray, reach: np.ndarray,
                max_hops: int) -> np.ndarray:
    """(15, n) True where candidate xy (n, 2) lies within a lamp's reach of its nearest known
    joint up the chain (anchors), that joint at most max_hops segments away."""
    where, far, hops = anchors(predicted, reach)
    limit = np.where(np.isfinite(far) & (hops <= max_hops), far, -1.0)[:, None]
    return offsets(xy, where)[2] <= limit          # NaN (no joint up the chain): never


def body_shift(det: Detection, predicted: np.ndarray, hue_error: np.ndarray,
               reach_px: float) -> np.ndarray:
    """The whole body's motion left unexplained by the lamps' own predictions, (2,) px.

    For each tracked lamp, the offset from its prediction to the nearest candidate of its hue
    (hue_error (15, n) within MAX_HUE_GATE, see costs.match_costs) within reach_px; the median
    over the lamps. When the performer jumps or steps, every lamp changes velocity at once;
    moving all predictions by this shift keeps the windows on them. Zero when fewer than three
    lamps vote.
    """
    if len(det.xy) == 0:
        return np.zeros(2)
    # Lamps without a prediction have NaN distances, which never vote.
    shift = det.xy.T[:, None, :] - predicted.T[:, :, None]        # x, y offsets, (2, 15, n)
    dx, dy = shift[0], shift[1]
    distance = np.where(hue_error <= MAX_HUE_GATE, np.sqrt(dx * dx + dy * dy), np.inf)
    nearest = distance.argmin(axis=1)
    ok = (distance[_LAMP_RANGE, nearest] <= reach_px).nonzero()[0]
    if ok.size < 3:
        return np.zeros(2)
    # The median of the votes, per axis (np.median's, without its overhead).
    votes = shift[:, ok, nearest[ok]]
    votes.sort(axis=1)
    middle = ok.size // 2
    return votes[:, middle] if ok.size % 2 else (votes[:, middle - 1] + votes[:, middle]) / 2


#: A neck lies near the line through the head and the waist: the hard set's true necks lie
#: within 0.21 of the head-waist distance from it in every view (bending over; 0.13 otherwise).
MAX_SPINE_OFFSET = 0.3
#: ...and between these shares of the way from the head to the waist along it: the hard set's true
#: necks lie at 0.33-0.39 (0.56 squatting, the head bowed); a side view's far wrist showing past
#: the back at the waist's height (1.0), of a hue between its own and the neck's, is not it.
NECK_ALONG = (0.0, 0.75)
#: ...where the head and the waist are at least this share of their typical distance apart
#: (a head tracked on a light by the waist draws no line).
MIN_SPINE_SHARE = 0.5
_HEAD, _NECK, _WAIST = LAMP_INDEX["head"], LAMP_INDEX["neck"], LAMP_INDEX["waist"]
_SPINE = [SEGMENT_INDEX["torso"], SEGMENT_INDEX["head"]]


def neck_off_spine(cost: np.ndarray, xy: np.ndarray, points: np.ndarray, never: float,
                   reach: np.ndarray) -> np.ndarray:
    """The neck never takes a candidate (xy (n, 2)) farther than MAX_SPINE_OFFSET of the
    head-waist distance from the line through the head and the waist of points (15, 2), where
    both are known and MIN_SPINE_SHARE of the torso's and head's typical lengths (reach (14,),
    px, segment_reach, over REACH_MARGIN; both must be known) apart, nor one outside NECK_ALONG
    of the way from the head to the waist: its cost (15, n) there is set to `never`, in place,
    and those candidates are returned ((n,) bool, all False where the rule does not apply). A side view's far wrist passes at the hidden
    neck's height, of its colour, well in front of or behind it, or shows past the back at the
    waist's height."""
    head, waist = points[_HEAD], points[_WAIST]
    along = waist - head
    length = float(np.hypot(*along))
    if (not len(xy) or not reach[_SPINE].all()
            or not length >= MIN_SPINE_SHARE * reach[_SPINE].sum() / REACH_MARGIN):
        return np.zeros(len(xy), bool)
    across = np.abs(along[0] * (xy[:, 1] - head[1]) - along[1] * (xy[:, 0] - head[0])) / length
    down = ((xy[:, 0] - head[0]) * along[0] + (xy[:, 1] - head[1]) * along[1]) / length ** 2
    lowest, highest = NECK_ALONG
    off = (across > MAX_SPINE_OFFSET * length) | (down < lowest) | (down > highest)
    cost[_NECK, off] = never
    return off
