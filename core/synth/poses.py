"""First poses of footage takes, and the sway of a performer who stands still.

A footage take starts in one of two ways (core.synth.footage):

- "natural": in the motion's own pose at the take's first instant, straight from the mocap (a
  walk may start mid-stride, arms hanging, a hand behind the thigh);
- "calibration": in the README's calibration pose (standing straight, arms 30 degrees below the
  horizontal) held imperfectly: each arm a few degrees off the angle asked for, a little in
  front of or behind the body plane (:func:`imperfect_calibration`), easing into the motion.

Either way nobody stands perfectly still: during the lead-in the body sways about the ankles and
the arms drift (:func:`sway`), fading out as the motion takes over.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..lamps import LAMP_INDEX
from .motion import calibration_pose


def imperfect_calibration(lamps: np.ndarray, arm_angles_deg: tuple[float, float],
                          arm_forward_deg: tuple[float, float]) -> np.ndarray:
    """The calibration pose of one frame of lamps (15, 3), each arm held its own way.

    arm_angles_deg: (right, left) angle of each straight arm from vertical in the frontal plane
    (the README asks for 60). arm_forward_deg: (right, left) how far each arm swings out of the
    frontal plane, toward the camera (positive) or behind the body. The trunk, head and legs are
    core.synth.motion.calibration_pose's.
    """
    pose = calibration_pose(lamps)
    for side, sign, angle, forward in (("R", -1.0, arm_angles_deg[0], arm_forward_deg[0]),
                                       ("L", 1.0, arm_angles_deg[1], arm_forward_deg[1])):
        a, f = np.radians(angle), np.radians(forward)
        direction = np.array([sign * np.sin(a) * np.cos(f), -np.sin(f), -np.cos(a) * np.cos(f)])
        shoulder, elbow, wrist = (LAMP_INDEX[f"{j}.{side}"] for j in ("shoulder", "elbow", "wrist"))
        upper = np.linalg.norm(lamps[elbow] - lamps[shoulder])
        fore = np.linalg.norm(lamps[wrist] - lamps[elbow])
        pose[elbow] = pose[shoulder] + upper * direction
        pose[wrist] = pose[elbow] + fore * direction
    return pose


@dataclass(frozen=True)
class Sway:
    """How a performer standing still moves (all angles in degrees, frequencies in Hz).

    body_deg, body_hz, body_phase: (forward-back, side-to-side) amplitude, frequency and phase
    (radians) of the whole body's rotation about the point between the ankles on the floor.
    arm_deg, arm_hz, arm_phase: (right, left) the same for each arm's rotation about its
    shoulder in the frontal plane. hold_s: seconds of standing still; fade_s: seconds over which
    the sway then fades out.
    """

    body_deg: tuple[float, float] = (0.0, 0.0)
    body_hz: tuple[float, float] = (0.3, 0.3)
    body_phase: tuple[float, float] = (0.0, 0.0)
    arm_deg: tuple[float, float] = (0.0, 0.0)
    arm_hz: tuple[float, float] = (0.4, 0.4)
    arm_phase: tuple[float, float] = (0.0, 0.0)
    hold_s: float = 1.0
    fade_s: float = 0.8

    def to_array(self) -> np.ndarray:
        """(14,) the fields in order, pairs flattened."""
        return np.array([*self.body_deg, *self.body_hz, *self.body_phase, *self.arm_deg,
                         *self.arm_hz, *self.arm_phase, self.hold_s, self.fade_s])


def rotate_about(points: np.ndarray, pivot: np.ndarray, axis: np.ndarray,
                 angle: np.ndarray) -> np.ndarray:
    """Rotate points (N, M, 3) about the line through pivot (N, 3) along the unit axis (3,) by
    angle (N,) radians (right-handed), by Rodrigues' formula."""
    v = points - pivot[:, None]
    c, s = np.cos(angle)[:, None, None], np.sin(angle)[:, None, None]
    k = np.asarray(axis, float)
    cross = np.cross(k, v)
    dot = (v @ k)[..., None]
    return pivot[:, None] + v * c + cross * s + k * dot * (1.0 - c)


def sway(lamps: np.ndarray, times_s: np.ndarray, how: Sway) -> np.ndarray:
    """Poses `lamps` (N, 15, 3) at take times `times_s` (N,) with the performer's sway added.

    The sway is full while t <= hold_s and fades out smoothly over the next fade_s seconds.
    """
    t = np.asarray(times_s, float)
    u = np.clip((t - how.hold_s) / max(how.fade_s, 1e-9), 0.0, 1.0)
    weight = 1.0 - u * u * (3.0 - 2.0 * u)
    out = np.array(lamps, dtype=float)
    for k, side in enumerate("RL"):
        arm = [LAMP_INDEX[f"elbow.{side}"], LAMP_INDEX[f"wrist.{side}"]]
        angle = weight * np.radians(how.arm_deg[k]) * np.sin(2 * np.pi * how.arm_hz[k] * t
                                                             + how.arm_phase[k])
        out[:, arm] = rotate_about(out[:, arm], out[:, LAMP_INDEX[f"shoulder.{side}"]],
                                   np.array([0.0, 1.0, 0.0]), angle)
    ankles = out[:, [LAMP_INDEX["ankle.R"], LAMP_INDEX["ankle.L"]]].mean(axis=1)
    pivot = ankles * np.array([1.0, 1.0, 0.0])
    for k, axis in enumerate(([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])):
        angle = weight * np.radians(how.body_deg[k]) * np.sin(2 * np.pi * how.body_hz[k] * t
                                                              + how.body_phase[k])
        out = rotate_about(out, pivot, np.array(axis), angle)
    return out
