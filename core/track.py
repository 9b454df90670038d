"""Follow identified lamps from frame to frame (paper 3.8).

Per lamp: the motion vector v_n = p_n - p_(n-1); the next position predicted at constant velocity
from the last two frames; a square search window around the prediction; a lone candidate inside
it is the lamp, and only when two or more fall inside does hue decide. A lamp with no candidate
keeps its predicted position (state 'predicted'); after too long unseen it is 'missing' (no
position), while the tracker keeps looking for it near where it was last predicted. Short
gaps that end with the lamp found again are filled by linear interpolation ('interpolated').
"""
from __future__ import annotations

from collections.abc import Iterable, Iterator

import numpy as np

from .detect import hue_distance
from .lamps import INTERPOLATED, LAMPS, MEASURED, MISSING, PREDICTED, SPLIT
from .settings import Settings
from .types import Detection

#: A lamp unseen for longer than this (seconds) is 'missing' rather than 'predicted'.
MAX_PREDICT_SECONDS = 0.5
#: A lone candidate whose hue is farther than this (degrees) from the lamp's is not taken.
MAX_HUE_ERROR = 40.0
#: While a lamp is unseen its window grows by this fraction per frame, up to WINDOW_GROWTH_CAP.
WINDOW_GROWTH = 0.5
WINDOW_GROWTH_CAP = 4.0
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
            yield xy, state
            continue
        # Constant velocity from the last two frames; a lamp not seen last frame holds still.
        velocity = np.where(np.isnan(prev2) | (unseen[:, None] > 0), 0.0, prev - prev2)
        predicted = prev + velocity
        position = predicted.copy()
        for i in range(n):
            if np.isnan(prev[i, 0]):
                continue
            window = half * min(1.0 + WINDOW_GROWTH * unseen[i], WINDOW_GROWTH_CAP)
            j = _choose(det, predicted[i], window, hue[i])
            if j is None:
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


def _choose(det: Detection, predicted: np.ndarray, window: float, lamp_hue: float) -> int | None:
    """The candidate in the window around the prediction; hue decides between two or more."""
    if len(det.xy) == 0:
        return None
    offset = np.abs(det.xy - predicted)
    inside = np.flatnonzero((offset[:, 0] <= window) & (offset[:, 1] <= window))
    if inside.size == 0:
        return None
    errors = np.nan_to_num(hue_distance(det.hue[inside], lamp_hue), nan=180.0) \
        if np.isfinite(lamp_hue) else np.zeros(inside.size)
    if inside.size == 1:
        return int(inside[0]) if errors[0] <= MAX_HUE_ERROR else None
    best = int(np.argmin(errors))
    return int(inside[best]) if errors[best] <= MAX_HUE_ERROR else None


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


__all__ = ["track_frames", "fill_gaps", "PREDICTED"]
