"""3D joints from the three takes fused, and from the front take alone.

Fused (the default): after the time warp, each lamp's forward-back position is read directly from
the side take that sees it best (the left take for left-side lamps, the right take for the right
side, both for the centre line), scaled to metres through that view's pinhole model, and fused
with the front take's left-right and height coordinates, through the front camera's pinhole
model, into 3D points. Segments whose lamps a side take does not show at that moment fall back to
foreshortening (paper 3.9.2) through the pinhole: the child on its pixel's ray at the segment's
length from the axis, in front or behind as the side takes say (paper 3.10). The skeleton
keeps constant bone lengths: each segment's direction is taken from the points and its length is
the median of its measured 3D lengths.

Front only (the paper's third open problem): every segment comes from foreshortening; its sign
comes from joint limits and habits (the knee bends the shin backward; arms and thighs move in
front of the body far more than behind it). Flipping the sign where a segment passes through the
image plane was tried and measured worse (noise makes false passes), so the sign holds for the
whole take. Frames where that guess carries a real depth are marked ambiguous.
"""
from __future__ import annotations

import warnings

import numpy as np

from . import perspective, sync
from .angles import AXES, CHILDREN
from .lamps import INTERPOLATED, LAMP_INDEX, LAMPS, MEASURED, SEGMENTS, SIDE_VIEW_OF, SPLIT
from .solve import chain_joints

#: Half-width (front frames) of the moving average that smooths the time warp before it is used
#: at sub-frame precision.
WARP_SMOOTHING = 3
#: Forward/back sign priors for the front-only mode: +1 in front of the body, -1 behind, 0: keep
#: the segment in the image plane. Arms and thighs swing forward far more than back; the knee
#: bends the shin backward; the neck lamp is worn on the throat, so the head's top and the
#: shoulders lie behind it; the hip offsets say more about the belt than about rotation.
FRONT_ONLY_PRIOR: dict[str, float] = {
    "torso": 1.0, "head": -1.0, "shoulder.R": -1.0, "shoulder.L": -1.0,
    "upper_arm.R": 1.0, "upper_arm.L": 1.0, "forearm.R": 1.0, "forearm.L": 1.0,
    "hip.R": 0.0, "hip.L": 0.0, "thigh.R": 1.0, "thigh.L": 1.0, "shin.R": -1.0, "shin.L": -1.0,
}
#: While a lamp is hidden from the front, its sideways velocity fades by this factor per frame.
HIDDEN_VELOCITY_DECAY = 0.9
#: Side-take depth is trusted where the segment's 3D length is within this share of its length.
DEPTH_AGREEMENT = 0.2
#: In front-only mode a frame is ambiguous where a segment's guessed depth exceeds this share of
#: its length.
AMBIGUOUS_DEPTH_SHARE = 0.3


def smooth_warp(path: np.ndarray, half: int = WARP_SMOOTHING) -> np.ndarray:
    """The time warp as a smooth, non-decreasing map to fractional side frames, (F,) float."""
    if len(path) < 3:
        return path.astype(float)
    kernel = np.ones(2 * half + 1) / (2 * half + 1)
    padded = np.pad(path.astype(float), half, mode="edge")
    return np.maximum.accumulate(np.convolve(padded, kernel, mode="valid"))


def sample(xy: np.ndarray, state: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Lamp positions (F, 15, 2) at fractional frames `at`, linear between the two frames around.

    Only seen or interpolated positions are used; NaN where either neighbour is unknown.
    """
    good = np.isin(state, (MEASURED, SPLIT, INTERPOLATED))
    known = np.where(good[..., None], xy, np.nan)
    at = np.clip(at, 0, len(xy) - 1)
    low = np.floor(at).astype(int)
    high = np.minimum(low + 1, len(xy) - 1)
    w = (at - low)[:, None, None]
    return (1 - w) * known[low] + w * known[high]


def side_positions(front_world: np.ndarray, sides: dict, views: dict,
                   maps: dict) -> tuple[np.ndarray, np.ndarray]:
    """World Y and Z of every lamp per front frame read from the side takes, (F, 15) each.

    NaN where unseen. Limb lamps come from the side their lamp is on; centre-line lamps average
    both sides. front_world gives each lamp's lateral X, which sets its distance to a side camera.
    """
    forward = np.full(front_world.shape[:2], np.nan)
    height = np.full(front_world.shape[:2], np.nan)
    per_view = {}
    for view in ("left", "right"):
        xy = sample(sides[view].xy, sides[view].state, maps[view])
        lateral = front_world[..., 0]
        per_view[view] = (perspective.side_forward(views[view], view, xy, lateral),
                          perspective.side_height(views[view], xy, lateral, view))
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a centre lamp neither side sees
        for i, name in enumerate(LAMPS):
            if name.endswith((".L", ".R")):
                forward[:, i], height[:, i] = (a[:, i] for a in per_view[SIDE_VIEW_OF[name]])
            else:
                forward[:, i] = np.nanmean([per_view[v][0][:, i] for v in per_view], axis=0)
                height[:, i] = np.nanmean([per_view[v][1][:, i] for v in per_view], axis=0)
    return forward, height


def place_hidden(points: np.ndarray, hidden: np.ndarray, forward: np.ndarray,
                 height: np.ndarray, lengths: np.ndarray, front_world: np.ndarray) -> np.ndarray:
    """3D points for lamps the front take cannot see but a side take can, in place of NaN.

    Parents before children: the side take gives the hidden lamp's Y and Z; its X follows from
    its segment's length, on whichever side of its axis continues the lamp's own motion across
    the image (so a shoulder that turns away behind the body may cross over). points
    (F, 15, 3) is returned with those lamps filled where possible.
    """
    points = points.copy()
    for s, (axis, child) in enumerate(zip(AXES, CHILDREN)):
        todo = hidden[:, child] & np.isfinite(points[:, axis]).all(-1) \
            & np.isfinite(forward[:, child]) & np.isfinite(height[:, child])
        if not todo.any():
            continue
        dy = forward[:, child] - points[:, axis, 1]
        dz = height[:, child] - points[:, axis, 2]
        across = np.sqrt(np.maximum(lengths[s] ** 2 - dy ** 2 - dz ** 2, 0.0))
        default = 1.0 if LAMPS[child].endswith(".L") else -1.0
        x = _continue_across(front_world[:, child, 0], hidden[:, child], todo,
                             points[:, axis, 0], across, default)
        points[todo, child] = np.stack([x, forward[:, child], height[:, child]], -1)[todo]
    return points


def _continue_across(seen_x: np.ndarray, hidden: np.ndarray, todo: np.ndarray,
                     axis_x: np.ndarray, across: np.ndarray, default: float) -> np.ndarray:
    """X of a lamp per frame: where seen, the front's; where placed (todo), the one of
    axis_x +- across nearest to the lamp's motion continued (its velocity fading by
    HIDDEN_VELOCITY_DECAY per frame)."""
    x = np.where(hidden, np.nan, seen_x)
    last, velocity = np.nan, 0.0
    for k in range(len(x)):
        if not hidden[k] and np.isfinite(x[k]):
            velocity = x[k] - last if np.isfinite(last) else 0.0
            last = x[k]
            continue
        if not todo[k]:
            continue
        expected = last + velocity if np.isfinite(last) else axis_x[k] + default * across[k]
        options = axis_x[k] + np.array([across[k], -across[k]])
        x[k] = options[np.argmin(np.abs(options - expected))]
        velocity = HIDDEN_VELOCITY_DECAY * (x[k] - last if np.isfinite(last) else 0.0)
        last = x[k]
    return x


def robust_lengths(points: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Median 3D length of each segment over the frames where both its lamps are known, (14,)."""
    lengths = np.linalg.norm(points[:, CHILDREN] - points[:, AXES], axis=-1)
    median = np.nanmedian(np.where(np.isfinite(lengths), lengths, np.nan), axis=0) \
        if np.isfinite(lengths).any() else fallback
    return np.where(np.isfinite(median), median, fallback)


def foreshortened(front_xy: np.ndarray, view: perspective.View, axis_forward: np.ndarray,
                  lengths: np.ndarray, pinhole: bool = True
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per segment, the child on its pixel's ray at the segment's length from the axis.

    Paper 3.9.2 in 3D: the axis lamp sits at axis_forward (world Y) on its own ray; the child's
    ray meets the sphere of radius L around it twice, nearer the camera (the part in front)
    and farther (behind); where it passes farther than L, both are its point nearest the axis.
    pinhole: the camera's own rays (the axis' depth is known: fused mode); else rays parallel
    to the view axis through the child at the axis' depth, the paper's orthographic reading
    (front only: the pinhole's lopsided meetings would turn an error in the guessed depth or
    length into a lean). Returns the vectors from the axis to the nearer and the farther
    meeting, (F, 14, 3) each, and the forward-back angle in degrees (F, 14).
    """
    axis_points = perspective.front_to_world(view, front_xy[:, AXES], axis_forward)
    if pinhole:
        origin, ray = perspective.front_ray(view, front_xy[:, CHILDREN])
    else:
        origin = perspective.front_to_world(view, front_xy[:, CHILDREN], axis_forward)
        ray = np.broadcast_to([0.0, 1.0, 0.0], origin.shape)
    offset = origin - axis_points
    a = (ray * ray).sum(-1)
    middle = -(ray * offset).sum(-1) / a
    miss2 = ((offset + middle[..., None] * ray) ** 2).sum(-1)
    half = np.sqrt(np.maximum(lengths ** 2 - miss2, 0.0) / a)
    near, far = (offset + (middle + side)[..., None] * ray for side in (-half, half))
    angle = np.degrees(np.arcsin(np.clip(half * np.sqrt(a) / np.maximum(lengths, 1e-9), 0, 1)))
    return near, far, angle


def directions_with_fallback(points: np.ndarray, near: np.ndarray, far: np.ndarray,
                             signs: np.ndarray, lengths: np.ndarray
                             ) -> tuple[np.ndarray, np.ndarray]:
    """Unit direction of every segment, and where it came from the side takes' depth.

    A segment takes its direction from the 3D points where both its lamps have depth and the
    points keep the segment's length (within DEPTH_AGREEMENT of it: a side take that lost or
    swapped a lamp breaks the bone). Elsewhere it comes from foreshortening (near, far: see
    foreshortened): the meeting whose depth is nearer the side take's where that is known,
    else by `signs` (+1 in front: the nearer meeting, -1 the farther, 0 midway). Returns
    (directions (F, 14, 3), measured (F, 14)).
    """
    measured_vec = points[:, CHILDREN] - points[:, AXES]
    known = np.isfinite(measured_vec).all(-1)
    length = np.linalg.norm(np.nan_to_num(measured_vec), axis=-1)
    measured = known & (np.abs(length - lengths) <= DEPTH_AGREEMENT * lengths)
    side_depth = measured_vec[..., 1]
    nearer = np.abs(near[..., 1] - side_depth) <= np.abs(far[..., 1] - side_depth)
    by_sign = np.where((signs > 0)[..., None], near,
                       np.where((signs < 0)[..., None], far, 0.5 * (near + far)))
    guessed = np.where(known[..., None], np.where(nearer[..., None], near, far), by_sign)
    vec = np.where(measured[..., None], measured_vec, guessed)
    norm = np.linalg.norm(vec, axis=-1, keepdims=True)
    return vec / np.where(norm > 0, norm, 1.0), measured


def front_only_signs(angle: np.ndarray) -> np.ndarray:
    """Front-only forward/back sign per frame and segment: each segment's prior, (F, 14)."""
    prior = np.array([FRONT_ONLY_PRIOR[s.name] for s in SEGMENTS])
    return np.broadcast_to(prior, angle.shape).copy()


def solve(front_xy: np.ndarray, sides: dict | None, views: dict, maps: dict | None,
          subject_height: float, base_frame: int = 0,
          front_seen: np.ndarray | None = None) -> dict:
    """3D joints per front frame, fused with the side takes (sides given) or from the front alone.

    front_seen (F, 15) marks the front positions that were seen (not predicted or held): a lamp
    the front take does not see is placed from its side take (place_hidden) where it can be.

    Returns a dict with joints (F, 15, 3), lengths (14,), measured (F, 14) bool (segment from
    side-view depth), ambiguous (F,) bool (front-only guesses carrying real depth) and signs.
    """
    front = views["front"]
    flat = perspective.front_to_world(front, front_xy, np.zeros(front_xy.shape[:2]))
    base_lengths = np.linalg.norm(flat[base_frame, CHILDREN] - flat[base_frame, AXES], axis=-1)
    if sides is not None:
        forward, _ = side_positions(flat, sides, views, maps)
        # Depth changes each lamp's ray distance; one more pass with the better lateral X.
        first = perspective.front_to_world(front, front_xy, np.nan_to_num(forward))
        forward, height = side_positions(first, sides, views, maps)
        points = perspective.front_to_world(front, front_xy, forward)
        hidden = np.zeros(front_xy.shape[:2], bool) if front_seen is None else ~front_seen
        points[np.isnan(forward) | hidden] = np.nan
        lengths = robust_lengths(points, np.maximum(base_lengths, longest_lengths(flat)))
        points = place_hidden(points, hidden, forward, height, lengths, first)
    else:
        forward = np.full(front_xy.shape[:2], np.nan)
        points = np.full(front_xy.shape[:2] + (3,), np.nan)
        lengths = longest_lengths(flat)
    waist = LAMP_INDEX["waist"]
    root_forward = np.nan_to_num(_fill(forward[:, waist]))
    axis_forward = np.where(np.isfinite(forward[:, AXES]), forward[:, AXES], root_forward[:, None])
    near, far, angle = foreshortened(front_xy, front, axis_forward, lengths,
                                     pinhole=sides is not None)
    if sides is not None:
        offsets = {v: sync.forward_offsets(sides[v].xy, v) for v in ("left", "right")}
        signs = sync.forward_signs(angle, offsets, {v: np.round(maps[v]).astype(int)
                                                    for v in ("left", "right")})
    else:
        signs = front_only_signs(angle)
    directions, measured = directions_with_fallback(points, near, far, signs, lengths)
    root = perspective.front_to_world(front, front_xy[:, waist], root_forward)
    joints = chain_joints(root, directions, lengths)
    ambiguous = np.zeros(len(front_xy), bool) if sides is not None else \
        ((np.sin(np.radians(angle)) > AMBIGUOUS_DEPTH_SHARE) & (signs != 0)).any(axis=1)
    return {"joints": joints, "lengths": lengths, "measured": measured, "ambiguous": ambiguous,
            "signs": signs, "forward_back_degrees": angle * signs}


def longest_lengths(flat: np.ndarray, percentile: float = 98.0) -> np.ndarray:
    """Robust base sizes: a high percentile of each segment's projected length over the take.

    A segment is seen at its full length whenever it lies in the image plane, so the longest
    projected lengths (not the first frame's) are its base size; a high percentile rather than
    the maximum ignores single-frame glitches.
    """
    lengths = np.linalg.norm(flat[:, CHILDREN] - flat[:, AXES], axis=-1)
    return np.nanpercentile(lengths, percentile, axis=0)


def _fill(values: np.ndarray) -> np.ndarray:
    """Unknown entries of a 1-D series filled by linear interpolation (held at the ends)."""
    known = np.isfinite(values)
    if not known.any():
        return values
    frames = np.arange(len(values))
    return np.interp(frames, frames[known], values[known])
