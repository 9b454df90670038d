"""From tracks to 3D joints, in the mode the settings choose (Settings.mode).

The front take is the time reference: the side takes are synchronised with it (sync.sync_map),
and 3D is reconstructed per front frame by the paper's method (paper.paper_joints), fused with
the side takes' depth (fused.fused_joints) or from the front take alone
(front_only.front_only_joints). The fused and front-only joints are then smoothed
(smooth.low_pass, Settings.smoothing_hz), then their planted feet pinned (ground.ground_contact,
Settings.ground_contact); the armature's rest pose is the base frame's.
"""
from __future__ import annotations

import warnings

import numpy as np

from . import ground, perspective, smooth, sync
from .angles import left_right_angles
from .carry import carry_hidden, frame_with_hidden
from .chain import chain_joints
from .front_only import front_only_joints
from .fused import fused_joints, smooth_warp
from .paper import paper_joints
from ..multiview.report import simultaneous_details
from ..errors import SettingsError
from ..lamps import (AXES, CHILDREN, INTERPOLATED, LAMP_INDEX, MEASURED, SEGMENTS, SPLIT,
                     TRUNK_LAMPS, VIEWS)
from ..settings import Settings
from ..values import Track

#: A lamp hidden in the frame a camera is fitted to is carried by a partner seen with it at
#: most this many seconds away.
FIT_CARRY_S = 2.0


#: The capture modes whose side takes are separate performances synchronised with the front.
SYNCED_MODES = ("fused", "paper")

def hold_missing(xy: np.ndarray) -> tuple[np.ndarray, int]:
    """Fill unknown positions with the last known one (the first known before it is seen).

    Returns the filled copy and how many lamp-frames were filled.
    """
    xy = xy.copy()
    unknown = np.isnan(xy[..., 0])
    filled = int(unknown.sum())
    for i in range(xy.shape[1]):
        known = np.flatnonzero(~unknown[:, i])
        if known.size == 0:
            continue
        index = np.maximum.accumulate(np.where(~unknown[:, i], np.arange(len(xy)), 0))
        index[: known[0]] = known[0]
        xy[:, i] = xy[index, i]
    return xy, filled


def joints_from_tracks(tracks: dict[str, Track], settings: Settings):
    """3D joints per front frame in the chosen mode, plus what the report needs.

    tracks: "front" (and, but in the front-only mode, "left" and "right") -> Track. Returns
    (joints (F, 15, 3) metres, rest joints (15, 3), sync maps (view -> side frame per front
    frame; none in the front-only mode), details (a dict for the report)). Raises
    SettingsError for a base frame past the front take's end.
    """
    with warnings.catch_warnings():
        # Missing lamps are NaN by design: numpy's warnings about all-NaN and empty slices
        # say nothing a user can act on (the batch script would print them).
        for message in ("Mean of empty slice", "All-NaN slice encountered",
                        "Degrees of freedom <= 0"):
            warnings.filterwarnings("ignore", message=message, category=RuntimeWarning)
        return _joints(tracks, settings)


def _joints(tracks: dict[str, Track], settings: Settings):
    """joints_from_tracks, without its warning filter."""
    front = tracks["front"]
    xy, held = hold_missing(front.xy)
    b = settings.base_frame
    if b >= len(xy):
        raise SettingsError(f"base frame {b}: the front take has only {len(xy)} frames")
    maps, agreement = {}, {}
    if settings.mode in SYNCED_MODES:
        for view in ("left", "right"):
            maps[view], agreement[view] = sync.sync_map(xy, tracks[view].xy, view,
                                                        sync_scales(front, tracks[view]))
    if settings.mode == "simultaneous":
        joints, maps, details = simultaneous_details(tracks, settings)
    elif settings.mode == "paper":
        joints, details = _paper(xy, tracks, maps, settings)
    elif settings.mode == "fused":
        joints, details = _fused(xy, tracks, maps, settings)
    else:
        joints, details = _front_only(xy, tracks["front"], settings)
    lengths = np.linalg.norm(joints[b, CHILDREN] - joints[b, AXES], axis=-1)
    details["jitter_mm"] = {"raw": round(smooth.jitter_mm(joints, front.info.fps), 2)}
    if settings.mode != "paper" and settings.smoothing_hz:
        joints = smooth.low_pass(joints, front.info.fps, settings.smoothing_hz, lengths)
        details["jitter_mm"]["smoothed"] = round(smooth.jitter_mm(joints, front.info.fps), 2)
    if settings.mode != "paper" and settings.ground_contact:
        joints, details["ground_contact"] = ground.ground_contact(
            joints, front.info.fps, settings.contact_speed, settings.subject_height,
            ground.fade_for(settings.mode))
    details.update({"mode": settings.mode, "front_lamp_frames_held": held,
                    "sync_disagreement": agreement,
                    "left_right_degrees": left_right_angles(xy, xy[b]),
                    "base_sizes_m": dict(zip((s.name for s in SEGMENTS),
                                             lengths.round(4).tolist()))})
    rest = _rest_pose(joints[b], lengths)
    return joints, rest, maps, details


def sync_scales(front: Track, side: Track) -> tuple[tuple[float, int], tuple[float, int]]:
    """sync.sync_map's local argument for two takes: per take, its image's centre row and
    sync.LOCAL_SCALE_S seconds of its frames."""
    return tuple((0.5 * (t.info.height - 1), max(1, int(round(sync.LOCAL_SCALE_S * t.info.fps))))
                 for t in (front, side))


def smoothing_warnings(settings: Settings, fps: float) -> list[str]:
    """A warning when the smoothing cut-off is at or above half the front take's frame rate,
    where the filter cannot act (smooth.acts). The paper mode never smooths, so it never warns."""
    hz = settings.smoothing_hz
    if settings.mode == "paper" or not hz or smooth.acts(hz, fps):
        return []
    return [f"smoothing at {hz:g} Hz has no effect at {fps:g} frames/s: give less than "
            f"{0.5 * fps:g} Hz (half the frame rate), or 0 for none"]


def _paper(xy, tracks, maps, settings):
    """The paper mode's joints and details: orthographic foreshortening, base sizes from the
    base frame."""
    side_xy = {v: tracks[v].xy for v in ("left", "right")}
    result = paper_joints(xy, side_xy, maps, settings.base_frame, settings.subject_height)
    return result["joints"], {"pixels_per_metre": round(result["pixels_per_metre"], 3),
                              "forward_back_degrees": result["forward_back_degrees"]}


def _fused(xy, tracks, maps, settings):
    """The fused mode's joints and details: side-view depth through the pinhole camera model."""
    b = settings.base_frame
    base_of = {"front": b, **{v: int(maps[v][b]) for v in maps}}
    views = {view: _fitted_view(tracks[view], base_of[view], settings) for view in VIEWS}
    sides = {v: tracks[v] for v in ("left", "right")}
    warps = {v: smooth_warp(maps[v]) for v in maps}
    seen = np.isin(tracks["front"].state, (MEASURED, SPLIT, INTERPOLATED))
    result = fused_joints(xy, sides, views, warps, base_frame=b, front_seen=seen)
    details = _pinhole_details(result, views)
    details["side_depth_share"] = {
        s.name: round(float(share), 3) for s, share in zip(SEGMENTS, result["measured"].mean(0))}
    details["side_trust"] = {
        view: {s.name: {what: round(float(used[what][:, k].mean()), 3) for what in used}
               for k, s in enumerate(SEGMENTS)}
        for view, used in result["side_trust"].items()}
    details["side_azimuth_degrees"] = {v: round(a, 1)
                                       for v, a in result["side_azimuth_degrees"].items()}
    return result["joints"], details


def _front_only(xy, front: Track, settings):
    """The front-only mode's joints and details, the frames whose signs are guesses among
    them."""
    views = {"front": _fitted_view(front, settings.base_frame, settings)}
    # Whole blobs only: a centroid split out of merged lamps has no lamp's own area.
    area = None if front.area is None else np.where(front.state == MEASURED, front.area, np.nan)
    result = front_only_joints(xy, views["front"], base_frame=settings.base_frame,
                               front_area=area)
    details = _pinhole_details(result, views)
    details["ambiguous_frames"] = np.flatnonzero(result["ambiguous"]).tolist()
    return result["joints"], details


def _pinhole_details(result: dict, views: dict) -> dict:
    """The report's details of a fused or front-only solve."""
    return {"forward_back_degrees": result["forward_back_degrees"],
            "camera_distance_m": {v: round(views[v].distance, 3) for v in views},
            "segments_from_side_depth": float(result["measured"].mean())}


def _fitted_view(track: Track, index: int, settings: Settings) -> perspective.View:
    """A take's camera, fitted to its frame `index` (the base frame, or the side frame mapped
    to it), with lamps unseen there carried by a partner or at their nearest sighting
    (carry.frame_with_hidden, within FIT_CARRY_S). The front's camera, which every joint
    needs, is fitted to its lamps' first sightings after `index` where none is known before
    (a take fading in from black); a side camera unknown there is fitted to the first frame
    within FIT_CARRY_S after it that shows it (a side take whose opening is identified a few
    frames in, its first frames predicted); left unknown (NaN), it gives no depth."""
    seen = np.isin(track.state, (MEASURED, SPLIT, INTERPOLATED))
    gap = FIT_CARRY_S * track.info.fps
    last = index if track.view == "front" else min(len(track.xy) - 1, index + int(gap))
    carried = carry_hidden(track.xy, seen, TRUNK_LAMPS, gap)
    for frame in range(index, last + 1):
        at = frame_with_hidden(track.xy, seen, frame, gap, later=track.view == "front",
                               carried=carried)
        view = perspective.fit_view(at, track.info.width, track.info.height,
                                    settings.fov_deg, settings.subject_height)
        if np.isfinite(view.distance) and np.isfinite(view.camera_z):
            break
    return view


def _rest_pose(first: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """The armature's rest pose: the base frame's joints, every segment flattened into the
    frontal plane (depth removed) at its length, standing where the base frame stands."""
    vectors = first[CHILDREN] - first[AXES]
    vectors[:, 1] = 0.0
    norm = np.linalg.norm(vectors, axis=-1, keepdims=True)
    directions = vectors / np.where(norm > 0, norm, 1.0)
    root = first[LAMP_INDEX["waist"]].copy()
    return chain_joints(root[None], directions[None], lengths)[0]
