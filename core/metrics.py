"""Accuracy against known truth: bone directions and track identities."""
from __future__ import annotations

import numpy as np

from .lamps import MISSING
from .rig import bone_points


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
