"""Ground contact: planted feet stay put and the floor stays at z = 0 (Settings.ground_contact).

A foot is planted on frames where its ankle lamp is slow (below Settings.contact_speed, m/s)
and low (within CONTACT_HEIGHT_FRACTION of the subject's height above the lowest the ankles go
in the take), for at least MIN_CONTACT_S. The correction is a translation of the whole body per
frame (a root correction), never a change of pose: bone directions, and so the bone error, are
exactly those of the solve. Across the ground plane, each frame moves the body back by the mean
step its planted feet took since the previous frame, so a planted ankle does not slide from
frame to frame. Where the solve measures the root's depth (side takes, triangulation: no drift
of its own), the correction so summed fades over FADE_S and over a stride the body goes where
the solve puts it: an ankle lamp rolls forward over its foot while the foot is planted, and
holding it still for good would leave the body one roll behind the truth for every step (10 cm
after 6 steps of a walk). The front-only mode infers the depth from the body's size in the
frame, which wanders, and holds the correction for good (fade_for). Up and down, planted
frames lift or lower the body so the lowest planted ankle sits at the ankle lamp's height above
the floor (perspective.ANKLE_HEIGHT_FRACTION of the subject's height), and frames between
contacts (a jump, a stride) take an offset interpolated between the contacts around them.

Why a root correction rather than IK on the legs: the legs' directions are what the side takes
measure best, and bending them to meet a pinned point would trade measured angles for a guess;
a translation moves no bone relative to another and slides the feet as little as the legs
allow. The price: with both feet planted and drifting apart (a solve that stretches the
stance), each keeps half of that drift.
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage, signal

from ..lamps import LAMP_INDEX
from .perspective import ANKLE_HEIGHT_FRACTION

#: The ankle lamps, whose contact is detected.
ANKLES: tuple[str, ...] = ("ankle.R", "ankle.L")
#: A planted ankle is at most this fraction of the subject's height above the take's lowest.
CONTACT_HEIGHT_FRACTION = 0.025
#: The floor under a frame is the lowest either ankle goes within this many seconds of it
#: (long enough to span a jump or a stride, short enough to follow a floor the solve tilts).
FLOOR_WINDOW_S = 1.0
#: The root correction across the floor fades with this time constant, seconds: long enough to
#: hold a planted foot through a stance (0.3-0.7 s), short enough not to carry a roll onwards.
FADE_S = 0.5
#: Shortest contact, seconds: shorter slow stretches (a foot turning at the top of a swing)
#: are not contacts.
MIN_CONTACT_S = 0.1


def fade_for(mode: str) -> float:
    """How long (s) the root correction across the floor lasts in a mode: FADE_S, or for ever
    (inf) in the front-only mode, whose root drifts with the body's apparent size."""
    return np.inf if mode == "front_only" else FADE_S


def ankle_speeds(joints: np.ndarray, fps: float) -> np.ndarray:
    """Each ankle lamp's 3D speed per frame, m/s: (F, 2), in the order of ANKLES."""
    ankles = joints[:, [LAMP_INDEX[a] for a in ANKLES]]
    if len(joints) < 2:
        return np.zeros(ankles.shape[:2])
    return np.linalg.norm(np.gradient(ankles, axis=0), axis=-1) * fps


def detect_contact(joints: np.ndarray, fps: float, contact_speed: float,
                   subject_height: float) -> np.ndarray:
    """Which ankle is planted on which frame: (F, 2) booleans in the order of ANKLES.

    Planted: slower than contact_speed (m/s) and lower than CONTACT_HEIGHT_FRACTION of
    subject_height above the lowest either ankle goes within FLOOR_WINDOW_S, for MIN_CONTACT_S
    at least; one-frame breaks in a contact are closed first.
    """
    z = joints[:, [LAMP_INDEX[a] for a in ANKLES], 2]
    lowest = np.nan_to_num(np.nanmin(z, axis=1, initial=np.inf), nan=np.inf, posinf=np.inf)
    floor = ndimage.minimum_filter1d(lowest, max(int(round(FLOOR_WINDOW_S * fps)), 1))
    low = z <= floor[:, None] + CONTACT_HEIGHT_FRACTION * subject_height
    planted = low & (ankle_speeds(joints, fps) < contact_speed)
    shortest = max(int(round(MIN_CONTACT_S * fps)), 1)
    for k in range(planted.shape[1]):
        closed = ndimage.binary_closing(planted[:, k], np.ones(3, bool)) | planted[:, k]
        labels, count = ndimage.label(closed)
        sizes = np.bincount(labels.ravel(), minlength=count + 1)
        planted[:, k] = closed & (sizes[labels] >= shortest)
    return planted


def foot_slide_mm(joints: np.ndarray, planted: np.ndarray) -> float:
    """Mean distance across the floor (X, Y) an ankle moves between two frames on which it is
    planted (`planted`: (F, 2), ANKLES order), mm per planted frame; NaN without such frames."""
    ankles = joints[:, [LAMP_INDEX[a] for a in ANKLES], :2]
    steps = np.linalg.norm(np.diff(ankles, axis=0), axis=-1)
    both = planted[1:] & planted[:-1]
    return float(steps[both].mean() * 1000.0) if both.any() else float("nan")


def root_offsets(joints: np.ndarray, planted: np.ndarray, subject_height: float,
                 fps: float, fade_s: float = FADE_S) -> np.ndarray:
    """The translation (F, 3) that pins the planted ankles (their steps from frame to frame
    taken back, the sum fading over fade_s seconds; inf: never) and puts the floor at z = 0."""
    ankles = joints[:, [LAMP_INDEX[a] for a in ANKLES]]
    offsets = np.zeros((len(joints), 3))
    both = planted[1:] & planted[:-1]
    steps = np.where(both[..., None], np.diff(ankles[..., :2], axis=0), 0.0)  # NaN: not planted
    count = both.sum(axis=1, keepdims=True)
    mean_step = np.divide(steps.sum(axis=1), count, out=np.zeros((len(count), 2)),
                          where=count > 0)
    fade = np.exp(-1.0 / (fade_s * fps))
    offsets[1:, :2] = signal.lfilter([1.0], [1.0, -fade], -mean_step, axis=0)
    target = ANKLE_HEIGHT_FRACTION * subject_height
    lowest = np.where(planted, ankles[..., 2], np.inf).min(axis=1)
    on = np.isfinite(lowest)
    if on.any():
        frames = np.arange(len(joints))
        offsets[:, 2] = np.interp(frames, frames[on], target - lowest[on])
    elif np.isfinite(ankles[..., 2]).any():
        offsets[:, 2] = target - np.nanmin(ankles[..., 2])
    return offsets


def ground_contact(joints: np.ndarray, fps: float, contact_speed: float,
                   subject_height: float, fade_s: float = FADE_S) -> tuple[np.ndarray, dict]:
    """Joints (F, 15, 3) with planted feet pinned (root_offsets, fading over fade_s seconds)
    and the floor at z = 0, and the report's
    figures: planted frames per ankle, foot slide before and after (mm per planted frame),
    the largest correction (m) and the floor's shift (the mean vertical correction, m)."""
    planted = detect_contact(joints, fps, contact_speed, subject_height)
    offsets = root_offsets(joints, planted, subject_height, fps, fade_s)
    pinned = joints + offsets[:, None, :]
    before, after = foot_slide_mm(joints, planted), foot_slide_mm(pinned, planted)
    details = {"planted_frames": dict(zip(ANKLES, planted.sum(axis=0).tolist())),
               "slide_mm": {"before": _mm(before), "after": _mm(after)},
               "largest_shift_m": round(float(np.abs(offsets[:, :2]).max(initial=0.0)), 3),
               "floor_shift_m": round(float(offsets[:, 2].mean()) if len(offsets) else 0.0, 3)}
    return pinned, details


def _mm(value: float) -> float | None:
    """A slide figure for the report: rounded, None where there were no planted frames."""
    return round(value, 2) if np.isfinite(value) else None
