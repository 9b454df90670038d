"""Follow identified lamps from frame to frame (paper 3.8).

Per lamp: the motion vector v_n = p_n - p_(n-1); the next position predicted at constant velocity
from the last two frames; a square search window around the prediction (10x10 px at 320x240).
When two or more candidates fall inside a window, hue decides. Beyond the paper, all lamps are
assigned at once (a minimum-cost matching over distance to the prediction and hue error), so two
lamps never take the same candidate, and with settings.adaptive_window the window also grows
with the lamp's speed (fast limbs change velocity by more than the paper's window between
frames at 20 frames/s) and while a lamp is unseen.

A lamp with no candidate keeps its predicted position (state 'predicted'); after too long
unseen it is 'missing' (no position), while the tracker keeps looking for it near where it was
last predicted. Short gaps that end with the lamp found again are filled by linear
interpolation ('interpolated').
"""
from __future__ import annotations

from collections.abc import Iterable, Iterator

import numpy as np
from scipy.optimize import linear_sum_assignment

from .detect import hue_distance
from .lamps import (INTERPOLATED, LAMP_INDEX, LAMPS, MEASURED, MISSING, PREDICTED, SEGMENT_SHARE,
                    SEGMENTS, SPLIT)
from .settings import Settings
from .types import Detection

#: A lamp unseen for longer than this (seconds) is 'missing' rather than 'predicted'.
MAX_PREDICT_SECONDS = 0.5
#: A candidate whose hue is farther than this (degrees) from the lamp's is never taken.
MAX_HUE_ERROR = 40.0
#: Hue error (degrees) that costs as much as a candidate at the window's edge.
HUE_COST_SCALE = 30.0
#: Adaptive window: half-side grows by this much per pixel of the lamp's last motion vector...
SPEED_ALLOWANCE = 0.75
#: ...and by this fraction per frame while the lamp is unseen, up to WINDOW_GROWTH_CAP.
WINDOW_GROWTH = 0.5
WINDOW_GROWTH_CAP = 4.0
#: The body's common motion is looked for within this many (paper) window half-sides.
BODY_SHIFT_REACH = 4.0
#: A lamp is looked for again within this many times its segment's length of its axis joint.
REACH_MARGIN = 1.25
#: Weight of the newest measured hue in each lamp's running hue (colour drifts frame to frame).
HUE_FOLLOW = 0.1


def track_frames(detections: Iterable[Detection], first: np.ndarray, fps: float,
                 frame_height: int, settings: Settings) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Yield (xy (15, 2), state (15,)) per frame, starting with the first frame.

    detections yields each frame's candidates, the first frame's included; first holds the
    index of the candidate that is each lamp in the first frame (-1: not seen, and then the lamp
    stays 'missing'). The window side is settings.search_window scaled to the frame height.
    """
    half = 0.5 * settings.search_window * settings.scale(frame_height)
    max_predict = max(1, int(round(MAX_PREDICT_SECONDS * fps)))
    n = len(LAMPS)
    prev = np.full((n, 2), np.nan)
    prev2 = np.full((n, 2), np.nan)
    unseen = np.zeros(n, dtype=int)
    hue = np.full(n, np.nan)
    for index, det in enumerate(detections):
        xy = np.full((n, 2), np.nan)
        state = np.full(n, MISSING, dtype=np.uint8)
        if index == 0:
            for i, j in enumerate(first):
                if j >= 0:
                    xy[i] = det.xy[j]
                    hue[i] = det.hue[j]
                    state[i] = SPLIT if det.split[j] else MEASURED
            prev2, prev = xy.copy(), xy.copy()
            reach = segment_reach(xy)
            yield xy, state
            continue
        # Constant velocity from the last two frames; a lamp not seen last frame holds still.
        velocity = np.where(np.isnan(prev2) | (unseen[:, None] > 0), 0.0, prev - prev2)
        predicted = prev + velocity
        predicted += body_shift(det, predicted, hue, reach_px=BODY_SHIFT_REACH * half)
        windows = np.full(n, half)
        if settings.adaptive_window:
            windows = (half * np.minimum(1.0 + WINDOW_GROWTH * unseen, WINDOW_GROWTH_CAP)
                       + SPEED_ALLOWANCE * np.linalg.norm(velocity, axis=1))
        chosen = assign(det, predicted, windows, hue, tracked=~np.isnan(prev[:, 0]))
        reacquire(det, chosen, predicted, hue, reach)
        position = predicted.copy()
        for i in np.flatnonzero(~np.isnan(prev[:, 0])):
            j = chosen[i]
            if j < 0:
                unseen[i] += 1
                if unseen[i] <= max_predict:
                    xy[i] = predicted[i]
                    state[i] = PREDICTED
                continue
            unseen[i] = 0
            position[i] = xy[i] = det.xy[j]
            state[i] = SPLIT if det.split[j] else MEASURED
            if np.isfinite(det.hue[j]):
                hue[i] = _follow_hue(hue[i], det.hue[j])
        # Unseen lamps keep being searched for near where they were last predicted.
        prev2, prev = prev, position
        yield xy, state


def body_shift(det: Detection, predicted: np.ndarray, hue: np.ndarray, reach_px: float) -> np.ndarray:
    """The whole body's motion left unexplained by the lamps' own predictions, (2,) px.

    For each tracked lamp, the offset from its prediction to the nearest candidate of its hue
    within reach_px; the median over the lamps. When the performer jumps or steps, every lamp
    changes velocity at once; moving all predictions by this shift keeps the windows on them.
    Zero when fewer than three lamps vote.
    """
    known = np.isfinite(predicted[:, 0]) & np.isfinite(hue)
    if len(det.xy) == 0 or known.sum() < 3:
        return np.zeros(2)
    offset = det.xy[None, :, :] - predicted[known, None, :]
    distance = np.linalg.norm(offset, axis=-1)
    same_hue = np.nan_to_num(hue_distance(det.hue[None, :], hue[known, None]), nan=180.0) \
        <= MAX_HUE_ERROR
    distance = np.where(same_hue, distance, np.inf)
    nearest = np.argmin(distance, axis=1)
    ok = distance[np.arange(len(nearest)), nearest] <= reach_px
    if ok.sum() < 3:
        return np.zeros(2)
    return np.median(offset[np.flatnonzero(ok), nearest[ok]], axis=0)


def assign(det: Detection, predicted: np.ndarray, windows: np.ndarray, hue: np.ndarray,
           tracked: np.ndarray) -> np.ndarray:
    """Candidate index taken by each lamp this frame (-1: none), all lamps at once.

    A lamp may take a candidate inside its square window (half-side windows[i]) whose hue is
    within MAX_HUE_ERROR of the lamp's; among those, the matching minimises the summed cost
    (distance / window)^2 + (hue error / HUE_COST_SCALE)^2.
    """
    chosen = np.full(len(predicted), -1)
    if len(det.xy) == 0 or not tracked.any():
        return chosen
    lamps = np.flatnonzero(tracked)
    offset = det.xy[None, :, :] - predicted[lamps, None, :]
    inside = (np.abs(offset) <= windows[lamps, None, None]).all(axis=-1)
    hue_error = np.nan_to_num(hue_distance(det.hue[None, :], hue[lamps, None]), nan=0.0)
    allowed = inside & (hue_error <= MAX_HUE_ERROR)
    if not allowed.any():
        return chosen
    distance = np.linalg.norm(offset, axis=-1) / windows[lamps, None]
    cost = np.where(allowed, distance ** 2 + (hue_error / HUE_COST_SCALE) ** 2, 1e6)
    rows, cols = linear_sum_assignment(cost)
    keep = allowed[rows, cols]
    chosen[lamps[rows[keep]]] = cols[keep]
    return chosen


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
        length = np.linalg.norm(first_xy[LAMP_INDEX[segment.child]] - first_xy[LAMP_INDEX[segment.axis]])
        reach.append(REACH_MARGIN * np.nanmax([length, share * span, 0.0]))
    return np.array(reach)


def reacquire(det: Detection, chosen: np.ndarray, predicted: np.ndarray, hue: np.ndarray,
              reach: np.ndarray) -> None:
    """Find lamps the windows missed, by hue and skeleton; updates chosen in place.

    Parents before children (SEGMENTS order): a missed child may take an untaken candidate
    within reach of where its axis joint was found this frame, whose hue is within
    MAX_HUE_ERROR of the lamp's; the best hue match wins, then the nearest to the prediction.
    """
    if len(det.xy) == 0:
        return
    taken = np.zeros(len(det.xy), bool)
    taken[chosen[chosen >= 0]] = True
    for s, segment in enumerate(SEGMENTS):
        child, axis = LAMP_INDEX[segment.child], LAMP_INDEX[segment.axis]
        if chosen[child] >= 0 or chosen[axis] < 0 or not np.isfinite(hue[child]) \
                or not np.isfinite(reach[s]):
            continue
        near = np.linalg.norm(det.xy - det.xy[chosen[axis]], axis=1) <= reach[s]
        hue_error = np.nan_to_num(hue_distance(det.hue, hue[child]), nan=180.0)
        ok = np.flatnonzero(near & ~taken & (hue_error <= MAX_HUE_ERROR))
        if ok.size == 0:
            continue
        to_prediction = np.linalg.norm(det.xy[ok] - predicted[child], axis=1)
        best = ok[np.lexsort((to_prediction, np.round(hue_error[ok] / 10.0)))[0]]
        chosen[child] = best
        taken[best] = True


def _follow_hue(current: float, measured: float) -> float:
    if not np.isfinite(current):
        return float(measured)
    step = ((measured - current + 180.0) % 360.0) - 180.0
    return float((current + HUE_FOLLOW * step) % 360.0)


def fill_gaps(xy: np.ndarray, state: np.ndarray, max_gap: int) -> tuple[np.ndarray, np.ndarray]:
    """Replace runs of at most max_gap unseen frames between two seen ones by linear interpolation.

    xy (F, 15, 2) and state (F, 15) are not modified; new arrays are returned. Longer gaps keep
    their states, and 'missing' frames keep NaN: no invented data.
    """
    xy = xy.copy()
    state = state.copy()
    seen = (state == MEASURED) | (state == SPLIT)
    frames = np.arange(len(state))
    for i in range(state.shape[1]):
        known = np.flatnonzero(seen[:, i])
        if known.size < 2:
            continue
        gaps = np.flatnonzero(np.diff(known) > 1)
        for g in gaps:
            a, b = known[g], known[g + 1]
            if b - a - 1 > max_gap:
                continue
            inner = frames[a + 1:b]
            t = (inner - a) / (b - a)
            xy[a + 1:b, i] = xy[a, i] + t[:, None] * (xy[b, i] - xy[a, i])
            state[a + 1:b, i] = INTERPOLATED
    return xy, state

