"""Synchronise the side takes with the front take and read forward/back from them (paper 3.10).

The three takes are three performances: they start at different times and run at slightly
different speeds. Two steps:

1. A monotone time map from every front frame to a side frame, found by dynamic time warping
   over what all views share: the height of each lamp in the image, as a fraction of the body's
   height in that take (body_scale: over the whole take, not one frame), how far each segment
   reaches out of the front's image plane (foreshortening in the front, seen directly in the
   side view), each matched as a shape (normalised: performances differ in size), and whether
   the body moves at all (motion_feature: still lead-ins meet). What differs between views by a
   constant (a camera higher than another) is taken off after a first warp, and the warp
   searched again.
2. The paper's event matching, through that map: which side of the image plane each segment
   lies on between its crossings (signs.forward_signs).
"""
from __future__ import annotations

import warnings

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy.ndimage import uniform_filter1d

from ..lamps import AXES, CHILDREN, LAMP_INDEX, SEGMENTS, SHARED_WITH_FRONT

#: Cost added to a warp step that holds the side take still or skips a frame, as a fraction of
#: the mean frame-to-frame cost: the warp prefers equal speeds unless the poses say otherwise.
STEP_PENALTY = 0.5
#: Front frames per block when costs are computed (memory: block x side frames x features).
COST_BLOCK = 64
#: Frame pairs up to which the time warp searches the whole cost matrix (int8 steps: 4 MB).
FULL_WARP_PAIRS = 4_000_000
#: What a feature counts where either frame lacks it.
MISSING_COST = 0.05
#: A feature's frame-to-frame change counts up to this much in motion_feature.
MOTION_CAP = 0.05
#: Frames over which motion_feature averages.
MOTION_WINDOW = 5
#: The mean change per frame (fraction of body height) motion_feature counts as fully moving.
MOTION_SCALE = 0.003
#: What motion_feature gives a moving frame (a still one: 0).
MOTION_HEIGHT = 0.15
#: motion_feature counts as this many features in the cost.
MOTION_FEATURES = 4.0
#: A reach out of the image plane counts as this share of a height in the cost: read from the
#: front's foreshortening (near a segment's longest length a pixel of length is a large change
#: of reach) and from lamps off the joints, it pulled the warp off on footage (issue 13).
DEPTH_WEIGHT = 0.55
#: Lamps whose height below the head's sets a take's scale, best first: both ankles, else both
#: knees, hips, the waist (a take that never shows its ankles still syncs).
SCALE_LAMPS = (("ankle.R", "ankle.L"), ("knee.R", "knee.L"), ("hip.R", "hip.L"), ("waist",))
#: Each SCALE_LAMPS entry's height below the head lamp, as a fraction of the head-to-ankles span.
SCALE_FRACTION = {SCALE_LAMPS[0]: 1.0, SCALE_LAMPS[1]: 0.69, SCALE_LAMPS[2]: 0.41,
                  SCALE_LAMPS[3]: 0.34}
#: A take's body scale: this percentile of its frames' spans (standing, not squatting).
SCALE_PERCENTILE = 90
#: Scale lamps used only if every take shows one of them in at least this fraction of frames.
SCALE_SEEN = 0.3
#: A take's image scale per frame (local_scale): the median of its frames' spans within this
#: many seconds of each (a performer walking towards or away from a camera grows or shrinks in
#: its image: one scale per take reads that as the body moving up or down).
LOCAL_SCALE_S = 1.0
#: A frame's window needs this many frames showing the scale lamps; else interpolated.
LOCAL_SCALE_MIN = 3
#: Takes are matched at each frame's scale too where either's scale varies by more than this
#: factor over the take (a squat's or a jump's own change stays below)...
LOCAL_SCALE_RANGE = 1.1
#: ...and that match is taken where it leaves at most this share of the disagreement.
LOCAL_SCALE_GAIN = 0.95
#: normalised: a feature's spread counts as at least this (fraction of the body height) ...
SPREAD_FLOOR = 0.05
#: ... and becomes this.
SPREAD_UNIT = 0.2


def body_scale(xy: np.ndarray, lamps: tuple[str, ...] = SCALE_LAMPS[0]) -> tuple[float, float]:
    """(origin, span) of a take's heights, pixels: the head lamp's median image y over the take,
    and the body's standing height in the image as a multiple of the head-to-ankles span.

    The span is the SCALE_PERCENTILE of the frames' head-to-`lamps` spans (their mean height),
    divided by those lamps' SCALE_LAMPS fraction of it; NaN where the take never shows them. No
    single frame decides: a natural first pose, a lamp hidden at the start or a squat do not.
    """
    y = xy[:, :, 1]
    head = y[:, LAMP_INDEX["head"]]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # a lamp the take never shows
        low = np.nanmean(y[:, [LAMP_INDEX[n] for n in lamps]], axis=1)
        reach = low - head
        known = np.isfinite(reach)
        if known.sum() < 2:
            return float(np.nanmedian(head)) if np.isfinite(head).any() else np.nan, np.nan
        span = np.percentile(reach[known], SCALE_PERCENTILE) / SCALE_FRACTION[lamps]
        return float(np.nanmedian(head)), max(float(span), 1.0)


def local_scale(xy: np.ndarray, lamps: tuple[str, ...], half: int) -> np.ndarray:
    """A take's body height in the image per frame, pixels, (F,): as body_scale's span, but the
    median of the head-to-`lamps` spans of the frames within half of each frame (a higher
    percentile lags a performer walking away), interpolated where fewer than LOCAL_SCALE_MIN
    are known; body_scale's where the take never shows them so."""
    y = xy[:, :, 1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # a frame showing none of them
        low = np.nanmean(y[:, [LAMP_INDEX[n] for n in lamps]], axis=1)
    reach = (low - y[:, LAMP_INDEX["head"]]) / SCALE_FRACTION[lamps]
    windows = sliding_window_view(np.pad(reach, half, constant_values=np.nan), 2 * half + 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # a window showing none of them
        out = np.maximum(np.nanmedian(windows, axis=1), 1.0)
    out[np.isfinite(windows).sum(axis=1) < LOCAL_SCALE_MIN] = np.nan
    known = np.isfinite(out)
    if known.sum() < 2:
        return np.full(len(y), body_scale(xy, lamps)[1])
    frames = np.arange(len(y))
    return np.interp(frames, frames[known], out[known])


def _scales(xy: np.ndarray, lamps: tuple[str, ...], local: tuple[float, int] | None
            ) -> tuple[float | np.ndarray, float | np.ndarray]:
    """(origin, span) that height_features and the depth features divide by: body_scale's, or
    with local (centre row, half window in frames) the image's centre row and local_scale
    per frame (F, 1): for a level camera (y - centre) / span is the lamp's height below the
    camera in body heights, whatever the performer's distance."""
    if local is None:
        return body_scale(xy, lamps)
    centre, half = local
    return centre, local_scale(xy, lamps, half)[:, None]


def scale_lamps(*takes: np.ndarray) -> tuple[str, ...]:
    """The first of SCALE_LAMPS every take shows in at least SCALE_SEEN of its frames (the last
    one if none does): the same lamps set the scale in every view."""
    for lamps in SCALE_LAMPS:
        index = [LAMP_INDEX[n] for n in lamps]
        if all(np.isfinite(xy[:, index, 1]).any(axis=1).mean() >= SCALE_SEEN for xy in takes):
            return lamps
    return SCALE_LAMPS[-1]


def height_features(xy: np.ndarray, view: str, lamps: tuple[str, ...] = SCALE_LAMPS[0],
                    local: tuple[float, int] | None = None) -> np.ndarray:
    """Heights of the lamps this view and the front both see, as fractions of the body height.

    xy is (F, 15, 2); returns (F, k) with NaN where a lamp is unknown. Heights are measured from
    the head lamp's median height in the take, in units of its head-to-ankles span (body_scale,
    from `lamps`); with local, from the image's centre row in units of each frame's span
    (_scales).
    """
    origin, span = _scales(xy, lamps, local)
    shared = [LAMP_INDEX[n] for n in SHARED_WITH_FRONT[view]]
    return (xy[:, shared, 1] - origin) / span


def _shared_segments(view: str) -> np.ndarray:
    shared = set(SHARED_WITH_FRONT[view])
    return np.array([i for i, s in enumerate(SEGMENTS) if s.axis in shared and s.child in shared])


def front_depth_features(xy: np.ndarray, view: str, lamps: tuple[str, ...] = SCALE_LAMPS[0],
                         local: tuple[float, int] | None = None) -> np.ndarray:
    """How far each segment the side view also sees reaches out of the image plane, (F, k).

    From foreshortening: sqrt(L^2 - l^2), with L the segment's longest projected length over the
    take, as a fraction of the body height. The side view sees the same reach directly
    (side_depth_features): a twist of the trunk, which barely changes any lamp's height, shows.
    """
    segments = _shared_segments(view)
    span = _scales(xy, lamps, local)[1]
    length = np.linalg.norm(xy[:, CHILDREN[segments]] - xy[:, AXES[segments]], axis=-1) / span
    longest = np.nanpercentile(length, 98, axis=0)
    return np.sqrt(np.maximum(longest ** 2 - length ** 2, 0.0))


def side_depth_features(xy: np.ndarray, view: str, lamps: tuple[str, ...] = SCALE_LAMPS[0],
                        local: tuple[float, int] | None = None) -> np.ndarray:
    """The same reach read in a side take: |forward offset of child from axis| / body height."""
    segments = _shared_segments(view)
    return np.abs(forward_offsets(xy, view)[:, segments]) / _scales(xy, lamps, local)[1]


def frame_costs(front: np.ndarray, side: np.ndarray,
                weights: np.ndarray | None = None) -> np.ndarray:
    """Mean absolute difference of shared features for every (front, side) frame pair, (F, G).

    Computed a block of front frames at a time, so memory stays near F x G, not F x G x k.
    weights (k,): how much each feature counts in the mean (all alike if None).
    """
    out = np.empty((len(front), len(side)))
    for a in range(0, len(front), COST_BLOCK):
        out[a:a + COST_BLOCK] = _costs(front[a:a + COST_BLOCK, None, :], side[None, :, :],
                                        weights)
    finite = np.isfinite(out)
    return np.where(finite, out, (out[finite].max() if finite.any() else 0.0) + 1.0)


def _costs(front: np.ndarray, side: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """Mean (weighted by `weights`) over the features of their absolute difference, counting
    MISSING_COST where either take lacks one: a hidden lamp makes no frame look better."""
    diff = np.abs(front - side)
    diff = np.where(np.isnan(diff), MISSING_COST, diff)
    if weights is None:
        return diff.mean(axis=-1)
    return diff @ (weights / weights.sum())


def time_warp(cost: np.ndarray) -> np.ndarray:
    """Monotone map front frame -> side frame minimising the summed cost, (F,) int.

    Each front frame advances the side take by 0, 1 or 2 frames (side speed 0x to 2x), so every
    front frame gets exactly one side frame; the side take may start and end anywhere (lead-ins).
    """
    frames, side = cost.shape
    penalty = STEP_PENALTY * float(np.mean(cost))
    total = cost[0].copy()
    steps = np.zeros((frames, side), dtype=np.int8)
    # Each row: the total so far with the side take staying, advancing one frame or two.
    options = np.full((3, side), np.inf)
    for i in range(1, frames):
        np.add(total, penalty, out=options[0])
        options[1, 1:] = total[:-1]
        np.add(total[:-2], penalty, out=options[2, 2:])
        steps[i] = options.argmin(axis=0)
        total = cost[i] + options.min(axis=0)
    path = np.empty(frames, dtype=int)
    path[-1] = int(np.argmin(total))
    for i in range(frames - 1, 0, -1):
        path[i - 1] = path[i] - steps[i, path[i]]
    return path


def banded_time_warp(front: np.ndarray, side: np.ndarray, centre: np.ndarray,
                     half: int, weights: np.ndarray | None = None) -> np.ndarray:
    """time_warp restricted to side frames within half of centre[i] for each front frame i.

    Costs and steps are kept for the band only: memory grows with F x band, not F x G.
    """
    frames, count = len(front), len(side)
    width = 2 * half + 1
    starts = np.clip(np.round(centre).astype(int) - half, 0, max(count - width, 0))
    band = np.arange(width)
    penalty = None
    steps = np.zeros((frames, width), dtype=np.int8)
    total = None
    for i in range(frames):
        j = starts[i] + band
        inside = j < count
        row = np.full(width, np.inf)
        row[inside] = _costs(front[i][None, :], side[j[inside]], weights)
        row[~np.isfinite(row) & inside] = 1.0
        if penalty is None:
            penalty = STEP_PENALTY * float(np.mean(row[np.isfinite(row)]))
            total = row
            continue
        shift = starts[i] - starts[i - 1]
        options = np.full((3, width), np.inf)
        for step in range(3):
            k = band + shift - step           # index of side frame j - step in the last band
            ok = (k >= 0) & (k < width)
            options[step, ok] = total[k[ok]] + (penalty if step != 1 else 0.0)
        steps[i] = np.argmin(options, axis=0)
        total = row + options[steps[i], band]
    path = np.empty(frames, dtype=int)
    b = int(np.argmin(total))
    for i in range(frames - 1, -1, -1):
        path[i] = starts[i] + b
        if i:
            b = b + (starts[i] - starts[i - 1]) - int(steps[i, b])
    return path


def _block_mean(features: np.ndarray, factor: int) -> np.ndarray:
    """Features averaged over blocks of `factor` frames (NaN-aware)."""
    blocks = int(np.ceil(len(features) / factor))
    padded = np.full((blocks * factor, features.shape[1]), np.nan)
    padded[:len(features)] = features
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(padded.reshape(blocks, factor, -1), axis=1)


def warp(front: np.ndarray, side: np.ndarray, full_pairs: int = FULL_WARP_PAIRS,
         weights: np.ndarray | None = None) -> np.ndarray:
    """The time warp of two feature series, exact for short takes, coarse to fine for long ones.

    Up to full_pairs frame pairs the whole cost matrix is searched; beyond, the warp is
    found on block means first and refined at full rate within a band around it, so memory stays
    flat however long the takes are.
    """
    if len(front) * len(side) <= full_pairs:
        return time_warp(frame_costs(front, side, weights))
    factor = int(np.ceil(np.sqrt(len(front) * len(side) / full_pairs)))
    coarse = time_warp(frame_costs(_block_mean(front, factor), _block_mean(side, factor),
                                   weights))
    centre = np.interp(np.arange(len(front)) / factor, np.arange(len(coarse)),
                       coarse * factor + (factor - 1) / 2.0)
    return banded_time_warp(front, side, centre, half=3 * factor + 8, weights=weights)


def registered_warp(front: np.ndarray, side: np.ndarray,
                    weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The time warp (warp) of two feature series that differ by a constant per feature.

    Each view sees the body a little differently (camera height and distance, perspective,
    lamps worn off the joints), so a feature can differ between views by a nearly constant
    amount; a slow stretch of motion then matches a wrong moment as well as the right one.
    Warped once, each feature's median difference along that warp is taken off the side
    series, and the warp is searched again. Returns (path (F,) int, the side series shifted).
    """
    path = warp(front, side, weights=weights)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a feature neither take shows
        shift = np.nan_to_num(np.nanmedian(front - side[path], axis=0))
    side = side + shift
    return warp(front, side, weights=weights), side


def sync_map(front_xy: np.ndarray, side_xy: np.ndarray, view: str,
             local: tuple[tuple[float, int], tuple[float, int]] | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
    """Map each front frame to the frame of the side take `view` showing the same moment.

    local: per take (front, side), its image's centre row and a window (frames) for its scale
    per frame (local_scale). Where either take's scale varies by more than LOCAL_SCALE_RANGE
    (a performer walking towards or away from a camera), the takes are also matched on
    heights at each frame's scale (_scales), and that map is taken where it leaves at most
    LOCAL_SCALE_GAIN of the disagreement of one scale per take. None: one scale per take.

    Returns (map (F,) int, disagreement (F,) float: the mean difference of the shared features
    left after the warp, as a fraction of the body height).
    """
    lamps = scale_lamps(front_xy, side_xy)
    path, disagreement = _sync_map(front_xy, side_xy, view, lamps, None)
    if local is None or not any(_varies(xy, lamps, half) for xy, (_, half)
                                in zip((front_xy, side_xy), local)):
        return path, disagreement
    local_path, local_disagreement = _sync_map(front_xy, side_xy, view, lamps, local)
    if local_disagreement.mean() <= LOCAL_SCALE_GAIN * disagreement.mean():
        return local_path, local_disagreement
    return path, disagreement


def _varies(xy: np.ndarray, lamps: tuple[str, ...], half: int) -> bool:
    """Whether a take's local_scale varies by more than LOCAL_SCALE_RANGE (95th over 5th
    percentile)."""
    scale = local_scale(xy, lamps, half)
    return bool(np.percentile(scale, 95) > LOCAL_SCALE_RANGE * np.percentile(scale, 5))


def _sync_map(front_xy: np.ndarray, side_xy: np.ndarray, view: str, lamps: tuple[str, ...],
              local: tuple[tuple[float, int], tuple[float, int]] | None
              ) -> tuple[np.ndarray, np.ndarray]:
    """sync_map's map and disagreement with one scale per take (local None) or per frame."""
    front, side = _features(front_xy, side_xy, view, lamps, None)
    moving = motion_feature(front), motion_feature(side)    # a walk moves, at any scale
    if local is not None:
        front, side = _features(front_xy, side_xy, view, lamps, local)
    front = np.concatenate([front, moving[0]], 1)
    side = np.concatenate([side, moving[1]], 1)
    front[:, :-1], side[:, :-1] = normalised(front[:, :-1]), normalised(side[:, :-1])
    weights = np.ones(front.shape[1])
    weights[len(SHARED_WITH_FRONT[view]):-1] = DEPTH_WEIGHT
    weights[-1] = MOTION_FEATURES
    path, side = registered_warp(front, side, weights)
    disagreement = _costs(front[:, :-1], side[path, :-1])
    return path, np.nan_to_num(disagreement, nan=1.0)


def _features(front_xy: np.ndarray, side_xy: np.ndarray, view: str, lamps: tuple[str, ...],
              local: tuple[tuple[float, int], tuple[float, int]] | None
              ) -> tuple[np.ndarray, np.ndarray]:
    """The front's and the side take's shared features (heights, then reach out of the front's
    image plane), at one scale per take (local None) or each frame's."""
    at_front, at_side = (None, None) if local is None else local
    return (np.concatenate([height_features(front_xy, view, lamps, at_front),
                            front_depth_features(front_xy, view, lamps, at_front)], 1),
            np.concatenate([height_features(side_xy, view, lamps, at_side),
                            side_depth_features(side_xy, view, lamps, at_side)], 1))


def normalised(features: np.ndarray) -> np.ndarray:
    """Each feature (column) less its median over the take, in units of its spread (the 5th to
    95th percentile, at least SPREAD_FLOOR) times SPREAD_UNIT.

    Two performances differ in size (the arms circle wider in one take): matched as shapes,
    the same phase of a cycle costs least even where the heights differ. A feature that barely
    moves keeps its scale (the floor), so tracking noise on it is not blown up.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        low, mid, high = np.nanpercentile(features, [5, 50, 95], axis=0)
    spread = np.maximum(np.nan_to_num(high - low), SPREAD_FLOOR)
    return (features - mid) / spread * SPREAD_UNIT


def motion_feature(features: np.ndarray) -> np.ndarray:
    """Whether the pose changes, (F, 1): the mean frame-to-frame change of the features (each
    capped at MOTION_CAP) averaged over MOTION_WINDOW frames, as a fraction of MOTION_SCALE up
    to 1, times MOTION_HEIGHT (a still frame and a moving one differ like two poses).

    A still lead-in matches the other take's still lead-in, not a standing moment mid-take
    that looks the same: cycle k of one performance is matched with cycle k of another.
    """
    step = np.minimum(np.abs(np.diff(features, axis=0)), MOTION_CAP)
    known = np.isfinite(step)
    total = np.where(known, step, 0.0).sum(axis=1)
    count = known.sum(axis=1).astype(float)
    total = np.concatenate([total[:1], total]) if len(total) else np.zeros(len(features))
    count = np.concatenate([count[:1], count]) if len(count) else np.zeros(len(features))
    total = uniform_filter1d(total, MOTION_WINDOW, mode="nearest")
    count = uniform_filter1d(count, MOTION_WINDOW, mode="nearest")
    with np.errstate(invalid="ignore", divide="ignore"):
        speed = np.where(count > 0, total / count, np.nan)
    return (MOTION_HEIGHT * np.minimum(speed / MOTION_SCALE, 1.0))[:, None]


def forward_offsets(side_xy: np.ndarray, view: str) -> np.ndarray:
    """Forward coordinate of each segment's child relative to its axis in a side take, (G, 14).

    Positive is in front of the body. The right camera sees the subject facing image right, the
    left camera facing image left. NaN where either lamp is unknown.
    """
    dx = side_xy[:, CHILDREN, 0] - side_xy[:, AXES, 0]
    return dx if view == "right" else -dx
