"""Where each lamp should be in a side take's image height, from the front take (paper 3.6).

Once a side take is synchronised with the front take (a map from each front frame to a side
frame), a lamp's image height in the side take follows the front's height of the same lamp at
the same moment: both cameras look level at the same body, so the two heights differ by the
cameras' scale and offset (their distance, height and pitch), y_side ~ a * y_front + b per take.
The map is fitted to the lamp-frames both takes measured, robustly (a side lamp on a wrong
blob is an outlier); each lamp's tolerance is the spread of its residuals (a fast wrist's
height changes more within the sync's error than a hip's). height_prior gives, per side frame
and lamp, that expected height and tolerance, for the tracker to weigh candidates by
(costs.height_costs); the far side's lamps, which the side camera seldom sees, only lose a
candidate that a near lamp fits far better.
"""
from __future__ import annotations

import numpy as np

from ..detection.hue import hue_distance
from ..lamps import INTERPOLATED, LAMP_INDEX, LAMPS, MEASURED, SHARED_WITH_FRONT, SPLIT
from ..values import Detection
from .colours import hue_gates

#: The front's lamp-frames whose heights count: found, or interpolated over a short gap (and a
#: front shoulder or hip never seen, mirrored from its partner all take: mirror.py marks it
#: interpolated, so its guessed height counts too).
FRONT_STATES = (MEASURED, SPLIT, INTERPOLATED)
#: A lamp's tolerance: this many robust standard deviations of its residuals...
TOLERANCE_SIGMAS = 3.0
#: ...and at least this share of the body's height in the side image (lamp and sync noise).
MIN_TOLERANCE_SHARE = 0.03
#: A lamp's tolerance grows with its height's speed in the front take: this many front frames
#: of its motion (the sync's error, a performance's own timing).
SYNC_SLACK_FRAMES = 2.0
#: Residuals beyond this many robust deviations are left out of the next fit.
OUTLIER_SIGMAS = 3.0
#: Fit rounds (each refits without the last round's outliers).
FIT_ROUNDS = 4
#: At a side take's opening, a lamp identified on a light more than this many of its height
#: tolerances off its expected height, where another lamp is expected within one, is not
#: identified there (height_checked).
OPENING_HEIGHT_GATE = 1.0
#: ...of a colour within this many of that lamp's hue gates of the light's (colours.hue_gates).
OPENING_HUE_GATES = 1.5
#: A lamp needs this many lamp-frames both takes measured near the map for an offset of its own
#: (a lamp worn off its joint, a far-side lamp farther from the camera); none otherwise.
MIN_PAIRS = 20


def height_offsets(y: np.ndarray, height: np.ndarray) -> np.ndarray:
    """How far each of n candidates (y (n,), image rows) lies from each lamp's expected height
    (height (15, 3): expected row, tolerance, weight), in tolerances, (15, n); NaN where a lamp
    has no expected height."""
    with np.errstate(invalid="ignore"):
        return np.abs(y[None, :] - height[:, 0, None]) / height[:, 1, None]


def side_times(sync_map: np.ndarray, side_frames: int) -> np.ndarray:
    """The front time (fractional front frame) each side frame shows, (G,); NaN for side frames
    outside the map's range (a lead-in or tail the front does not share).

    sync_map (F,) is monotone: a side frame several front frames map to takes their mean; one
    the map skips, the midpoint of its neighbours'.
    """
    times = np.full(side_frames, np.nan)
    frames = np.arange(len(sync_map), dtype=float)
    inside = (sync_map >= 0) & (sync_map < side_frames)
    total = np.bincount(sync_map[inside], frames[inside], minlength=side_frames)
    count = np.bincount(sync_map[inside], minlength=side_frames)
    hit = count > 0
    if not hit.any():
        return times
    times[hit] = total[hit] / count[hit]
    span = np.arange(side_frames)
    within = (span >= sync_map[inside].min()) & (span <= sync_map[inside].max())
    times[within & ~hit] = np.interp(span[within & ~hit], span[hit], times[hit])
    return times


def front_heights_at(front_xy: np.ndarray, front_state: np.ndarray,
                     times: np.ndarray) -> np.ndarray:
    """The front's image height of each lamp at these fractional front frames, (G, 15):
    interpolated between the two frames around each time where both hold it in one of
    FRONT_STATES (NaN else)."""
    y = np.where(np.isin(front_state, FRONT_STATES), front_xy[..., 1], np.nan)
    known = np.isfinite(times)
    out = np.full((len(times), y.shape[1]), np.nan)
    t = np.clip(times[known], 0, len(y) - 1)
    lo = np.floor(t).astype(int)
    hi = np.minimum(lo + 1, len(y) - 1)
    w = (t - lo)[:, None]
    out[known] = (1 - w) * y[lo] + w * y[hi]
    return out


def front_speed(front_xy: np.ndarray, front_state: np.ndarray, times: np.ndarray) -> np.ndarray:
    """How fast each lamp's image height changes in the front take around these fractional front
    frames, px per front frame, (G, 15): the central difference of its heights (FRONT_STATES), the
    largest of the two frames around each time (NaN where unknown)."""
    y = np.where(np.isin(front_state, FRONT_STATES), front_xy[..., 1], np.nan)
    rate = np.full(y.shape, np.nan)
    if len(y) >= 3:
        rate[1:-1] = 0.5 * np.abs(y[2:] - y[:-2])
    known = np.isfinite(times)
    out = np.full((len(times), y.shape[1]), np.nan)
    t = np.clip(times[known], 0, len(y) - 1)
    lo = np.floor(t).astype(int)
    hi = np.minimum(lo + 1, len(y) - 1)
    out[known] = np.fmax(rate[lo], rate[hi])
    return out


def fit_height_map(front_y: np.ndarray, side_y: np.ndarray) -> tuple[float, float]:
    """Robust fit of side_y ~ a * front_y + b over the finite pairs of (G, 15) heights: (a, b)."""
    both = np.isfinite(front_y) & np.isfinite(side_y)
    x, y = front_y[both], side_y[both]
    keep = np.ones(len(x), bool)
    a, b = 1.0, float(np.median(y - x)) if len(x) else 0.0
    for _ in range(FIT_ROUNDS):
        if keep.sum() < 3 or np.ptp(x[keep]) == 0:
            break
        a, b = np.polyfit(x[keep], y[keep], 1)
        res = y - (a * x + b)
        sigma = 1.4826 * np.median(np.abs(res[keep] - np.median(res[keep])))
        keep = np.abs(res) <= OUTLIER_SIGMAS * max(sigma, 1e-6)
    return float(a), float(b)


def height_prior(front_xy: np.ndarray, front_state: np.ndarray, side_xy: np.ndarray,
                 side_state: np.ndarray, sync_map: np.ndarray, view: str) -> np.ndarray:
    """Each lamp's expected image height in the side take `view`, its tolerance (px) and whether
    it claims candidates by it (1: a lamp the two views share, lamps.SHARED_WITH_FRONT; 0: a
    far-side lamp, which only loses a candidate a claiming lamp fits better), per side frame,
    (G, 15, 3); NaN where there is no expectation (a lamp the front did not hold at that moment,
    a side frame outside the sync).

    front_xy/front_state (F, 15, 2)/(F, 15) and side_xy/side_state (G, 15, 2)/(G, 15): the two
    takes' first-pass tracks; sync_map (F,): each front frame's side frame. The height map is
    fitted to the shared lamps; a lamp with at least MIN_PAIRS lamp-frames near it (within the
    base tolerance) gets its own offset from them.
    """
    frames = len(side_xy)
    expected = np.full((frames, len(LAMPS), 3), np.nan)
    times = side_times(np.asarray(sync_map, dtype=int), frames)
    front_y = front_heights_at(front_xy, front_state, times)
    shared = np.zeros(len(LAMPS), bool)
    shared[[LAMP_INDEX[n] for n in SHARED_WITH_FRONT[view]]] = True
    side_y = np.where(side_state == MEASURED, side_xy[..., 1], np.nan)
    a, b = fit_height_map(np.where(shared, front_y, np.nan), side_y)
    residuals = side_y - (a * front_y + b)
    ys = side_xy[..., 1][np.isfinite(side_xy[..., 1])]
    body = float(np.percentile(ys, 99) - np.percentile(ys, 1)) if ys.size else 0.0
    finite = residuals[:, shared][np.isfinite(residuals[:, shared])]
    sigma = 1.4826 * float(np.median(np.abs(finite - np.median(finite)))) if finite.size else 0.0
    base = max(TOLERANCE_SIGMAS * sigma, MIN_TOLERANCE_SHARE * body)
    speed = np.abs(a) * front_speed(front_xy, front_state, times)
    for i in range(len(LAMPS)):
        res = residuals[:, i]
        inliers = res[np.abs(res) <= base]
        offset = float(np.median(inliers)) if len(inliers) >= MIN_PAIRS else 0.0
        expected[:, i, 0] = a * front_y[:, i] + b + offset
        expected[:, i, 1] = base + SYNC_SLACK_FRAMES * speed[:, i]
        expected[:, i, 2] = float(shared[i])
    expected[np.isnan(expected[..., 0])] = np.nan
    return expected


def height_checked(chosen: np.ndarray, det: Detection, height: np.ndarray,
                   palette: np.ndarray) -> np.ndarray:
    """The opening's identification chosen (15,: each lamp's candidate in det, -1 none) with
    each lamp that claims candidates by its height (height (15, 3), as height_prior's per
    frame) left unidentified (-1) where its candidate lies more than OPENING_HEIGHT_GATE of its
    tolerances off its expected height while another lamp is expected within one tolerance of
    it, of a palette colour (palette (15,) degrees) within OPENING_HUE_GATES of its hue gate
    of the candidate's: a side view's hidden shoulder identified on the elbow's light of a hue
    close to its own, or a hidden waist on the far wrist's; only the front's heights tell them
    apart. The tracker then finds the lamp where the front says it is."""
    out = np.array(chosen, copy=True)
    lamps = np.flatnonzero(out >= 0)
    if not lamps.size:
        return out
    taken = out[lamps]
    columns = np.arange(lamps.size)
    z = height_offsets(det.xy[taken, 1], height)
    hue_ok = ~(hue_distance(det.hue[taken][None, :], palette[:, None])
               > OPENING_HUE_GATES * hue_gates(palette)[:, None])
    others = (z <= 1.0) & hue_ok
    others[lamps, columns] = False
    off = (height[lamps, 2] > 0) & (z[lamps, columns] > OPENING_HEIGHT_GATE) & others.any(axis=0)
    out[lamps[off]] = -1
    return out
