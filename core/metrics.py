"""Accuracy against known truth: bone directions, track identities, swaps, recall, centroids."""
from __future__ import annotations

from dataclasses import astuple, dataclass

import numpy as np

from .lamps import LAMP_INDEX, MEASURED, MISSING, SPLIT
from .rig.pose import bone_points


def bone_direction_errors(joints: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Angle in degrees between each bone's estimated and true direction, (F, 13).

    joints and truth are (F, 15, 3) in the same world frame; NaN where either is unknown.
    """
    heads, tails = bone_points(joints)
    true_heads, true_tails = bone_points(truth)
    a = tails - heads
    b = true_tails - true_heads
    cos = (a * b).sum(-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.rad2deg(np.arccos(np.clip(cos, -1.0, 1.0)))


def identity_accuracy(xy: np.ndarray, state: np.ndarray, true_xy: np.ndarray,
                      visible: np.ndarray, radius: float) -> float:
    """Share of visible lamp-frames tracked onto the right lamp.

    A lamp-frame is right when the tracked position lies within radius px of the lamp's true
    centre and no other visible lamp's centre is nearer. A visible lamp the tracker reports as
    missing counts as wrong; so does one it follows onto another lamp. xy/true_xy (F, 15, 2),
    state/visible (F, 15).
    """
    known = state != MISSING
    to_true = np.linalg.norm(xy[:, :, None, :] - true_xy[:, None, :, :], axis=-1)
    to_true = np.where(visible[:, None, :], to_true, np.inf)
    own = np.diagonal(to_true, axis1=1, axis2=2)
    nearest_is_own = np.argmin(to_true, axis=2) == np.arange(xy.shape[1])
    good = visible & known & (own <= radius) & nearest_is_own
    return float(good.sum() / max(visible.sum(), 1))


def summary(errors: np.ndarray) -> dict[str, float]:
    """Median, 95th percentile and maximum of finite errors."""
    finite = errors[np.isfinite(errors)]
    if finite.size == 0:
        return {"median": float("nan"), "p95": float("nan"), "max": float("nan")}
    return {"median": float(np.median(finite)), "p95": float(np.percentile(finite, 95)),
            "max": float(finite.max())}


class _Counts:
    """Counts that pool by adding field by field (takes, views)."""

    def __add__(self, other):
        return type(self)(*(a + b for a, b in zip(astuple(self), astuple(other))))


@dataclass(frozen=True)
class TrackScores(_Counts):
    """How well a take's tracks follow the true lamps (see :func:`track_scores`).

    Counts are lamp-frames, but swaps and coincident count runs of frames (see track_scores).
    visible: lamps truly visible; reported: visible lamp-frames the
    tracker gives a position for; on_own: reported and on the lamp's own true centre; swaps:
    identity switches; ghosts: lamp-frames the tracker says it SAW (measured or split) farther than
    the radius from the lamp's true centre, or on another lamp (a stray light, a wrong blob);
    squared_error / measured_on_own: for the centroid RMSE of measured lamp-frames on their lamp;
    coincident: lamps measured on another lamp whose true centre lies within the radius of their
    own (no swap: at this tolerance the two are one spot; see track_scores).
    """

    visible: int
    reported: int
    on_own: int
    swaps: int
    ghosts: int
    measured_on_own: int
    squared_error: float
    coincident: int = 0

    @property
    def identity_accuracy(self) -> float:
        """Share of reported visible lamp-frames that are on their own lamp."""
        return self.on_own / max(self.reported, 1)

    @property
    def recall(self) -> float:
        """Share of visible lamp-frames found on their own lamp."""
        return self.on_own / max(self.visible, 1)

    @property
    def rmse(self) -> float:
        """Centroid RMSE (px) of measured lamp-frames on their own lamp."""
        return float(np.sqrt(self.squared_error / max(self.measured_on_own, 1)))


def track_scores(xy: np.ndarray, state: np.ndarray, true_xy: np.ndarray, visible: np.ndarray,
                 radius: float) -> TrackScores:
    """Score tracks against the truth of one take.

    A tracked point is ON lamp j when it lies within radius px of j's true centre, j is visible,
    and no other visible lamp's centre is nearer. A lamp's point is right when it is on the lamp
    itself. An identity SWAP is a run of frames in which a lamp is MEASURED (or split) on the
    same other lamp j: the tracker took j's blob for its own. Two lamps trading places count two
    swaps; a track that stays on the wrong lamp counts once, not every frame. (A predicted or
    interpolated point passing over another lamp is no swap; it counts against identity
    accuracy.) A run in which j's true centre lies within the radius of the lamp's own in every
    frame (a wrist passing in front of the neck, their centres a fraction of a pixel apart) is
    no swap either: at this tolerance the two lamps are one spot, and whichever takes the blob,
    it lies where both lamps are. Such runs count as COINCIDENT instead; a run that goes on once
    the two are apart is a swap.

    Parameters
    ----------
    xy, true_xy:
        (F, 15, 2) tracked and true positions (NaN: no position).
    state:
        (F, 15) track states (lamps.STATES codes).
    visible:
        (F, 15) bool, the lamp truly visible.
    radius:
        Tolerance in px (scale it with the frame height).
    """
    on = lamp_under(xy, true_xy, visible, radius)
    own = np.arange(xy.shape[1])
    right = on == own
    wrong = (on >= 0) & ~right
    measured = (state == MEASURED) | (state == SPLIT)
    partner = np.take_along_axis(true_xy, np.maximum(on, 0)[..., None], axis=1)
    apart = ~(np.linalg.norm(partner - true_xy, axis=-1) <= radius)
    swaps, coincident = _runs_on_others(np.where(measured & wrong, on, -1), apart)
    reported = visible & (state != MISSING) & np.isfinite(xy[..., 0])
    error = np.linalg.norm(xy - true_xy, axis=-1)
    clean = right & (state == MEASURED)
    return TrackScores(visible=int(visible.sum()), reported=int(reported.sum()),
                       on_own=int((right & reported).sum()), swaps=swaps,
                       ghosts=int((measured & (wrong | ~(error <= radius))).sum()),
                       measured_on_own=int(clean.sum()),
                       squared_error=float(np.square(error[clean]).sum()), coincident=coincident)


def _runs_on_others(taken: np.ndarray, apart: np.ndarray) -> tuple[int, int]:
    """(swaps, coincident): runs of frames in which a lamp stays measured on the same other lamp
    (taken (F, 15): that lamp, -1: none), split by whether the two lamps' true centres are apart
    (beyond the radius) in any frame of the run (apart (F, 15)) or together in all of them."""
    before = np.vstack([np.full((1, taken.shape[1]), -1), taken[:-1]])
    on_other = taken >= 0
    starts = on_other & (taken != before)
    run = np.cumsum(starts.ravel(order="F")).reshape(taken.shape, order="F") - 1
    ever_apart = np.zeros(int(starts.sum()), bool)
    ever_apart[run[on_other & apart]] = True
    return int(ever_apart.sum()), int((~ever_apart).sum())


@dataclass(frozen=True)
class DoubtScores(_Counts):
    """How well a take's doubtful stretches (core.tracking.doubt) cover its wrong lamp-frames,
    over the lamps counted (see :func:`doubt_scores`): reported visible lamp-frames, those of
    them not on their own lamp (wrong), those flagged doubtful, and those both (caught)."""

    reported: int
    wrong: int
    flagged: int
    caught: int

    @property
    def precision(self) -> float:
        """Share of the flagged reported visible lamp-frames that are wrong."""
        return self.caught / max(self.flagged, 1)

    @property
    def recall(self) -> float:
        """Share of the wrong lamp-frames that are flagged."""
        return self.caught / max(self.wrong, 1)


def doubt_scores(xy: np.ndarray, state: np.ndarray, true_xy: np.ndarray, visible: np.ndarray,
                 radius: float, doubtful: np.ndarray, lamps: np.ndarray) -> DoubtScores:
    """Score a take's doubt flags against its truth: a reported visible lamp-frame is wrong
    when it is not on its own lamp (track_scores' identity accuracy counts it against).
    doubtful (F, 15) bool: the lamp-frames in a doubtful stretch; lamps (15,) bool: the lamps
    counted (a side take's doubt covers only those a capture takes from it)."""
    on = lamp_under(xy, true_xy, visible, radius)
    reported = visible & (state != MISSING) & np.isfinite(xy[..., 0]) & lamps
    wrong = reported & (on != np.arange(xy.shape[1]))
    flagged = reported & doubtful
    return DoubtScores(reported=int(reported.sum()), wrong=int(wrong.sum()),
                       flagged=int(flagged.sum()), caught=int((flagged & wrong).sum()))


def lamp_under(xy: np.ndarray, true_xy: np.ndarray, visible: np.ndarray,
               radius: float) -> np.ndarray:
    """Index of the visible true lamp each tracked point lies on (-1: none), (F, 15)."""
    to_true = np.linalg.norm(xy[:, :, None, :] - true_xy[:, None, :, :], axis=-1)
    to_true = np.where(visible[:, None, :] & np.isfinite(to_true), to_true, np.inf)
    nearest = np.argmin(to_true, axis=2)
    close = np.take_along_axis(to_true, nearest[..., None], axis=2)[..., 0] <= radius
    return np.where(close, nearest, -1)


def direction_error_parts(joints: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each bone's direction error split into its in-plane and its depth part, degrees (F, 13).

    In-plane: the angle between the directions projected onto the front camera's image plane
    (world XZ). Depth: the difference of their elevations out of that plane (toward or away
    from the front camera), the part the paper's foreshortening has to guess.
    """
    heads, tails = bone_points(joints)
    true_heads, true_tails = bone_points(truth)
    a = tails - heads
    b = true_tails - true_heads
    angle_a = np.arctan2(a[..., 2], a[..., 0])
    angle_b = np.arctan2(b[..., 2], b[..., 0])
    in_plane = np.rad2deg(np.abs(np.angle(np.exp(1j * (angle_a - angle_b)))))
    elevation_a = np.arcsin(np.clip(a[..., 1] / np.linalg.norm(a, axis=-1), -1, 1))
    elevation_b = np.arcsin(np.clip(b[..., 1] / np.linalg.norm(b, axis=-1), -1, 1))
    return in_plane, np.rad2deg(np.abs(elevation_a - elevation_b))


def joint_errors_cm(joints: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Distance of each joint from its truth in cm, (F, 15), after one shift for the whole take.

    lampcap's world origin is the base frame's waist, the truth's is the performer's own: the
    shift puts both waists together in the first frame, so root motion errors still count.
    """
    shift = truth[0, LAMP_INDEX["waist"]] - joints[0, LAMP_INDEX["waist"]]
    return 100.0 * np.linalg.norm(joints + shift - truth, axis=-1)
