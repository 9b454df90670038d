"""Whether a camera would see a lamp at a given place, past the body: the other cameras' miss as
evidence for one of a one-ray lamp's two places (rays.fill_single_view).

The body is capsules between the lamps (BODY), their radii in shares of the torso's length (a
performer's proportions: the torso, waist to neck, about 0.33 m). A lamp at a capsule's end (a
part that carries it) is hidden by that part only where the line of sight enters it farther than
the part's radius and the lamp's glow from the lamp (a wrist seen down its forearm); any other
part hides it wherever the line of sight crosses it first.
"""
from __future__ import annotations

import numpy as np

from ..lamps import LAMPS

#: The torso's length (waist to neck lamp) the radii are measured against, metres.
TORSO_M = 0.33
#: A lamp's glow beyond its centre, metres.
LAMP_RADIUS_M = 0.028
#: A hand reaches this far past the wrist along the forearm, metres.
HAND_M = 0.085
#: (name, end a, end b, radius in metres at TORSO_M, lamps it carries). "head_centre" lies between
#: the neck and head lamps, "hand.R"/"hand.L" HAND_M past the wrist.
BODY: tuple[tuple[str, str, str, float, tuple[str, ...]], ...] = (
    ("head", "head_centre", "head_centre", 0.095, ("head", "neck")),
    ("torso", "waist", "neck", 0.11, ("waist", "neck")),
    ("chest", "shoulder.R", "shoulder.L", 0.045, ("shoulder.R", "shoulder.L", "neck")),
    ("pelvis", "hip.R", "hip.L", 0.08, ("hip.R", "hip.L", "waist")),
    *((f"upper_arm.{s}", f"shoulder.{s}", f"elbow.{s}", 0.045, (f"shoulder.{s}", f"elbow.{s}"))
      for s in "RL"),
    *((f"forearm.{s}", f"elbow.{s}", f"wrist.{s}", 0.035, (f"elbow.{s}", f"wrist.{s}"))
      for s in "RL"),
    *((f"hand.{s}", f"wrist.{s}", f"hand.{s}", 0.035, (f"wrist.{s}",)) for s in "RL"),
    *((f"thigh.{s}", f"hip.{s}", f"knee.{s}", 0.07, (f"hip.{s}", f"knee.{s}")) for s in "RL"),
    *((f"shin.{s}", f"knee.{s}", f"ankle.{s}", 0.05, (f"knee.{s}", f"ankle.{s}")) for s in "RL"),
)
_RADIUS = np.array([p[3] for p in BODY]) / TORSO_M
_CARRIES = np.array([[name in p[4] for p in BODY] for name in LAMPS])       # (15, P)


def _ends(points: np.ndarray, torso: float) -> tuple[np.ndarray, np.ndarray]:
    """(N, P, 3) each part's two ends in poses points (N, 15, 3) (NaN where a lamp is
    unknown)."""
    named = {name: points[:, i] for i, name in enumerate(LAMPS)}
    named["head_centre"] = 0.5 * (named["head"] + named["neck"])
    for s in "RL":
        arm = named[f"wrist.{s}"] - named[f"elbow.{s}"]
        arm /= np.linalg.norm(arm, axis=-1, keepdims=True)
        named[f"hand.{s}"] = named[f"wrist.{s}"] + HAND_M / TORSO_M * torso * arm
    return (np.stack([named[p[1]] for p in BODY], axis=1),
            np.stack([named[p[2]] for p in BODY], axis=1))


def _segment_distance(p0, p1, q0, q1) -> np.ndarray:
    """The least distance between segments p0-p1 and q0-q1 (arrays (..., 3), broadcast)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e = (d1 * d1).sum(-1), (d2 * d2).sum(-1)
    b, c, f = (d1 * d2).sum(-1), (d1 * r).sum(-1), (d2 * r).sum(-1)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip(np.where(denom > 1e-12 * a * e, (b * f - c * e) / denom, 0.0), 0.0, 1.0)
        t = np.where(e > 1e-12, (b * s + f) / e, 0.0)
        s = np.where(t < 0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1, np.clip((b - c) / a,
                                                                                0.0, 1.0), s))
        s = np.where(e > 1e-12, s, np.clip(-c / a, 0.0, 1.0))     # q a point (the head's part)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(p0 + s[..., None] * d1 - q0 - t[..., None] * d2, axis=-1)


def visible(cam, lamp: int, places: np.ndarray, points: np.ndarray, torso: float) -> np.ndarray:
    """(N,) True where camera `cam` would see lamp `lamp` at places (N, 3): in its image (twice
    its principal point across) and hidden by no part of the body in the poses points (N, 15, 3)
    with the lamp at its place; torso: the torso's length in the points' units. Parts with an
    unknown end hide nothing."""
    poses = points.copy()
    poses[:, lamp] = places
    a, b = _ends(poses, torso)
    eye = np.asarray(cam.position, float)
    sight = places - eye
    dist = np.linalg.norm(sight, axis=-1)
    radius = _RADIUS * torso
    clearance = np.where(_CARRIES[lamp], radius + LAMP_RADIUS_M / TORSO_M * torso, 0.0)
    reach = np.maximum(dist[:, None] - clearance, 0.0)              # (N, P): sight's length
    near = eye + reach[..., None] * (sight / dist[:, None])[:, None]
    gap = _segment_distance(np.broadcast_to(eye, near.shape), near, a, b)
    hidden = ((gap < radius) & (reach > 0)).any(axis=1)           # NaN ends: never below
    xy = cam.project(places)
    size = 2.0 * np.asarray(cam.centre, float)
    inside = np.isfinite(xy).all(-1) & (xy >= 0).all(-1) & (xy < size).all(-1)
    return inside & ~hidden & np.isfinite(places).all(-1)
