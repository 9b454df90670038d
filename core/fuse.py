"""3D joints from the three takes fused, and from the front take alone.

Fused (the default): after the time warp, each lamp's forward-back position is read directly from
the side take that sees it best (the left take for left-side lamps, the right take for the right
side, both for the centre line), scaled to metres through that view's pinhole model, and fused
with the front take's left-right and height coordinates, through the front camera's pinhole
model, into 3D points. Segments whose lamps a side take does not show at that moment fall back to
foreshortening (paper 3.9.2) with the sign read from the side takes (paper 3.10). The skeleton
keeps constant bone lengths: each segment's direction is taken from the points and its length is
the median of its measured 3D lengths.

Front only (the paper's third open problem): every segment comes from foreshortening; its sign
comes from joint limits and habits (the knee bends the shin backward; arms and thighs move in
front of the body far more than behind it). Flipping the sign where a segment passes through the
image plane was tried and measured worse (noise makes false passes), so the sign holds for the
whole take. Frames where that guess carries a real depth are marked ambiguous.
"""
from __future__ import annotations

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


def side_forward_positions(front_world: np.ndarray, sides: dict, views: dict,
                           maps: dict) -> np.ndarray:
    """World Y of every lamp per front frame read from the side takes, NaN where unseen, (F, 15).

    Limb lamps come from the side their lamp is on; centre-line lamps average both sides.
    """
    forward = np.full(front_world.shape[:2], np.nan)
    per_view = {}
    for view in ("left", "right"):
        xy = sample(sides[view].xy, sides[view].state, maps[view])
        per_view[view] = perspective.side_forward(views[view], view, xy, front_world[..., 0])
    for i, name in enumerate(LAMPS):
        if name.endswith((".L", ".R")):
            forward[:, i] = per_view[SIDE_VIEW_OF[name]][:, i]
        else:
            forward[:, i] = np.nanmean(np.stack([per_view["left"][:, i], per_view["right"][:, i]]),
                                       axis=0)
    return forward


def robust_lengths(points: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Median 3D length of each segment over the frames where both its lamps are known, (14,)."""
    lengths = np.linalg.norm(points[:, CHILDREN] - points[:, AXES], axis=-1)
    median = np.nanmedian(np.where(np.isfinite(lengths), lengths, np.nan), axis=0) \
        if np.isfinite(lengths).any() else fallback
    return np.where(np.isfinite(median), median, fallback)


def foreshortened(front_xy: np.ndarray, view: perspective.View, axis_forward: np.ndarray,
                  lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per segment: in-plane vector (F, 14, 3) at the axis' depth, depth size (F, 14), angle.

    The in-plane vector is the child's pixel back-projected to the axis' depth minus the axis;
    the forward-back size is sqrt(L^2 - in-plane^2) (paper 3.9.2 with perspective); the angle
    is its forward-back angle in degrees.
    """
    axis_points = perspective.front_to_world(view, front_xy[:, AXES], axis_forward)
    child_points = perspective.front_to_world(view, front_xy[:, CHILDREN], axis_forward)
    in_plane = child_points - axis_points
    in_plane[..., 1] = 0.0
    size2 = (in_plane ** 2).sum(-1)
    out = np.sqrt(np.maximum(lengths ** 2 - size2, 0.0))
    angle = np.degrees(np.arccos(np.clip(np.sqrt(size2) / np.maximum(lengths, 1e-9), 0, 1)))
    return in_plane, out, angle


def directions_with_fallback(points: np.ndarray, in_plane: np.ndarray, out: np.ndarray,
                             signs: np.ndarray, lengths: np.ndarray
                             ) -> tuple[np.ndarray, np.ndarray]:
    """Unit direction of every segment, and where it came from the side takes' depth.

    A segment takes its direction from the 3D points where both its lamps have depth and the
    points keep the segment's length (within DEPTH_AGREEMENT of it: a side take that lost or
    swapped a lamp breaks the bone). Elsewhere it comes from foreshortening, with the side
    take's sign where its depth is known and `signs` otherwise. Returns (directions (F, 14, 3),
    measured (F, 14)).
    """
    measured_vec = points[:, CHILDREN] - points[:, AXES]
    known = np.isfinite(measured_vec).all(-1)
    length = np.linalg.norm(np.nan_to_num(measured_vec), axis=-1)
    side_reach = np.abs(np.nan_to_num(measured_vec[..., 1]))
    measured = known & (np.abs(length - lengths) <= DEPTH_AGREEMENT * lengths)
    side_sign = np.where(known & (side_reach > 0), -np.sign(np.nan_to_num(measured_vec[..., 1])),
                         signs)
    guessed = in_plane.copy()
    guessed[..., 1] = -side_sign * out
    vec = np.where(measured[..., None], measured_vec, guessed)
    norm = np.linalg.norm(vec, axis=-1, keepdims=True)
    return vec / np.where(norm > 0, norm, 1.0), measured


def front_only_signs(angle: np.ndarray) -> np.ndarray:
    """Front-only forward/back sign per frame and segment: each segment's prior, (F, 14)."""
    prior = np.array([FRONT_ONLY_PRIOR[s.name] for s in SEGMENTS])
    return np.broadcast_to(prior, angle.shape).copy()


def solve(front_xy: np.ndarray, sides: dict | None, views: dict, maps: dict | None,
          subject_height: float, base_frame: int = 0) -> dict:
    """3D joints per front frame, fused with the side takes (sides given) or from the front alone.

    Returns a dict with joints (F, 15, 3), lengths (14,), measured (F, 14) bool (segment from
    side-view depth), ambiguous (F,) bool (front-only guesses carrying real depth) and signs.
    """
    front = views["front"]
    flat = perspective.front_to_world(front, front_xy, np.zeros(front_xy.shape[:2]))
    base_lengths = np.linalg.norm(flat[base_frame, CHILDREN] - flat[base_frame, AXES], axis=-1)
    if sides is not None:
        forward = side_forward_positions(flat, sides, views, maps)
        # Depth changes each lamp's ray distance; one more pass with the better lateral X.
        first = perspective.front_to_world(front, front_xy, np.nan_to_num(forward))
        forward = side_forward_positions(first, sides, views, maps)
        points = perspective.front_to_world(front, front_xy, forward)
        points[np.isnan(forward)] = np.nan
        lengths = robust_lengths(points, np.maximum(base_lengths, longest_lengths(flat)))
    else:
        forward = np.full(front_xy.shape[:2], np.nan)
        points = np.full(front_xy.shape[:2] + (3,), np.nan)
        lengths = longest_lengths(flat)
    waist = LAMP_INDEX["waist"]
    root_forward = np.nan_to_num(_fill(forward[:, waist]))
    axis_forward = np.where(np.isfinite(forward[:, AXES]), forward[:, AXES], root_forward[:, None])
    in_plane, out, angle = foreshortened(front_xy, front, axis_forward, lengths)
    if sides is not None:
        offsets = {v: sync.forward_offsets(sides[v].xy, v) for v in ("left", "right")}
        signs = sync.forward_signs(angle, offsets, {v: np.round(maps[v]).astype(int)
                                                    for v in ("left", "right")})
    else:
        signs = front_only_signs(angle)
    directions, measured = directions_with_fallback(points, in_plane, out, signs, lengths)
    root = perspective.front_to_world(front, front_xy[:, waist], root_forward)
    joints = chain_joints(root, directions, lengths)
    ambiguous = np.zeros(len(front_xy), bool) if sides is not None else \
        ((out > AMBIGUOUS_DEPTH_SHARE * lengths) & (signs != 0)).any(axis=1)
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
