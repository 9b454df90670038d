"""When each camera's frames were taken, against the front camera's: sync from the lamps' motion.

Cameras started by hand are seconds apart, never a whole number of frames, and a phone's clock
may run at 29.97 frames/s against another's 30. A side frame s shows the front's instant
s = rate * f + offset (both in frames: f a front frame, s a fractional side frame). The first
guess comes from cross-correlating the lamps' vertical speeds (image y, divided by each
camera's head-to-ankles span, is nearly the same signal in every view); the 3D fit refines it
(core.multiview.solve).
"""
from __future__ import annotations

import warnings

import numpy as np

from ..lamps import LAMP_INDEX, SHARED_WITH_FRONT

#: The overlap of two takes must cover this share of the shorter one.
MIN_OVERLAP = 0.35
#: A lamp's speed above this many times its 90th percentile is a jump, not motion.
SPIKE = 3.0
#: How many correlation peaks the 3D fit chooses among.
CANDIDATES = 8


def body_span_px(xy: np.ndarray) -> float:
    """Median head-to-ankles span of a take in pixels (image y), at least 1."""
    head = xy[:, LAMP_INDEX["head"], 1]
    ankles = np.nanmean(xy[:, [LAMP_INDEX["ankle.R"], LAMP_INDEX["ankle.L"]], 1], axis=1) \
        if np.isfinite(xy[:, [LAMP_INDEX["ankle.R"], LAMP_INDEX["ankle.L"]], 1]).any() else head
    span = np.nanmedian(ankles - head) if np.isfinite(ankles - head).any() else 1.0
    return float(max(span, 1.0))


def vertical_speeds(xy: np.ndarray, lamps: list[int]) -> np.ndarray:
    """(F, L) each lamp's upward image speed per frame over the take's body span (NaN unseen,
    and NaN where a lamp jumps: faster than SPIKE times its 90th percentile speed, as a lamp
    mislabelled for a few frames does, which would otherwise outweigh the whole motion)."""
    height = -xy[:, lamps, 1] / body_span_px(xy)
    padded = np.concatenate([height[:1], height, height[-1:]])
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # all-NaN windows stay NaN
        # the median of three frames: a lamp mislabelled in one frame is no motion
        height = np.nanmedian(np.stack([padded[:-2], padded[1:-1], padded[2:]]), axis=0)
    speed = np.gradient(height, axis=0)
    with np.errstate(invalid="ignore"):
        usual = np.nanpercentile(np.abs(speed), 90, axis=0) if np.isfinite(speed).any() else 0
        return np.where(np.abs(speed) > SPIKE * usual, np.nan, speed)


def resample(xy: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Positions (F, L, 2) read at fractional frames s (N,): Catmull-Rom cubic between the two
    frames around s where its four frames are known, linear where only the two are, else NaN
    (and NaN outside the take)."""
    n = len(xy)
    k = np.floor(s).astype(int)
    u = (s - k)[:, None, None]
    inside = (k >= 0) & (k <= n - 1) & (s <= n - 1)
    kk = np.clip(k, 0, n - 1)

    def at(i):
        return xy[np.clip(i, 0, n - 1)]

    p0, p1, p2, p3 = at(kk - 1), at(kk), at(np.minimum(kk + 1, n - 1)), at(kk + 2)
    linear = (1 - u) * p1 + u * p2
    cubic = 0.5 * ((2 * p1) + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u ** 2
                   + (-p0 + 3 * p1 - 3 * p2 + p3) * u ** 3)
    out = np.where(np.isfinite(cubic), cubic, linear)
    out[~inside] = np.nan
    return out


def offset_candidates(front_xy: np.ndarray, side_xy: np.ndarray, view: str, rate: float = 1.0,
                      count: int = CANDIDATES) -> list[tuple[float, float]]:
    """Up to `count` (side frame showing front frame 0, normalised correlation), best first:
    the peaks of the cross-correlation of the shared lamps' vertical speeds, the side take read
    at `rate` side frames per front frame, each refined by a parabola. A repeated motion
    (jumping jacks) matches itself a cycle away too: the 3D fit chooses among the peaks."""
    lamps = [LAMP_INDEX[n] for n in SHARED_WITH_FRONT[view]]
    a = vertical_speeds(front_xy, lamps)
    side = vertical_speeds(side_xy, lamps)
    frames = np.arange(len(a))
    shortest = min(len(a), len(side) / rate)
    lags = np.arange(-len(a) + 1, len(side))
    scores = np.full(len(lags), -np.inf)
    for j, lag in enumerate(lags):
        s = rate * frames + lag
        ok = (s >= 0) & (s <= len(side) - 1)
        if ok.sum() < MIN_OVERLAP * shortest:
            continue
        b = resample(side[:, :, None], s[ok])[:, :, 0]
        x = a[ok]
        good = np.isfinite(x) & np.isfinite(b)
        if good.sum() < 10:
            continue
        x, y = np.where(good, x, 0.0), np.where(good, b, 0.0)
        scores[j] = (x * y).sum() / np.sqrt((x * x).sum() * (y * y).sum() + 1e-18)
    inner = np.concatenate([[-np.inf], scores, [-np.inf]])
    peaks = np.flatnonzero((scores >= inner[:-2]) & (scores > inner[2:]) & np.isfinite(scores))
    if not len(peaks):
        peaks = np.array([int(np.argmax(scores))])
    found = []
    for best in peaks[np.argsort(-scores[peaks])][:count]:
        peak = float(lags[best])
        if 0 < best < len(lags) - 1 and np.isfinite(scores[best - 1:best + 2]).all():
            y0, y1, y2 = scores[best - 1:best + 2]
            bend = y0 - 2 * y1 + y2
            if bend < 0:
                peak += 0.5 * (y0 - y2) / bend
        found.append((peak, float(scores[best])))
    return found


def side_frames(n_front: int, rate: float, offset: float) -> np.ndarray:
    """(n_front,) the fractional side frame of each front frame."""
    return rate * np.arange(n_front) + offset
