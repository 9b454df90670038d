"""A side camera off its 90 degrees, found from the bones' constant lengths."""
from unittest import mock

import numpy as np
from front_view import turning_body

from lampcap.core.lamps import LAMP_INDEX, MEASURED
from lampcap.core.metrics import bone_direction_errors
from lampcap.core.reconstruct import fused, perspective
from lampcap.core.synth.camera import Camera, project, standard_rig
from lampcap.core.values import Track, VideoInfo


def _jacks(frames: int) -> np.ndarray:
    """A body raising its arms sideways (0 to 160 degrees from hanging) and lowering them,
    twice, with its elbows bent a little forward."""
    joints = turning_body(np.zeros(frames))
    lift = np.radians(80.0 * (1 - np.cos(np.linspace(0, 4 * np.pi, frames))))
    for side, sign in (("R", -1.0), ("L", 1.0)):
        shoulder = joints[0, LAMP_INDEX[f"shoulder.{side}"]]
        for k, a in enumerate(lift):
            out = np.array([sign * np.sin(a), 0.0, -np.cos(a)])
            elbow = shoulder + 0.28 * out
            joints[k, LAMP_INDEX[f"elbow.{side}"]] = elbow
            joints[k, LAMP_INDEX[f"wrist.{side}"]] = elbow + 0.26 * (out + [0, -0.4, 0]) / 1.08
    return joints


def _camera_at(azimuth_deg: float, like: Camera) -> Camera:
    """`like` moved about the performer's vertical axis to azimuth_deg (0: front, 90: left)."""
    a = np.radians(azimuth_deg)
    d = np.hypot(*like.position[:2])
    return Camera((d * np.sin(a), -d * np.cos(a), like.position[2]), (-np.sin(a), np.cos(a), 0.0),
                  like.fov_y_deg, like.width, like.height)


def test_a_left_camera_15_degrees_off_is_found_and_read_through():
    """The left camera stands at 105 degrees (15 behind its 90). Its azimuth is found within
    1 degree (measured 14.5, the right camera's 0); read through it, every bone stays within
    2.5 degrees of the truth (measured 1.5); read square, up to 15.1 off."""
    frames = 60
    truth = _jacks(frames)
    rig = standard_rig(320, 240)
    rig["left"] = _camera_at(105.0, rig["left"])
    tracks = {}
    for view, cam in rig.items():
        xy, _ = project(cam, truth)
        tracks[view] = Track(view, VideoInfo(f"{view}.mp4", 30.0, 320, 240, frames), xy,
                             np.full((frames, 15), MEASURED, np.uint8), np.zeros(15))
    views = {v: perspective.fit_view(tracks[v].xy[0], 320, 240, 40.0, 1.65) for v in rig}
    warps = {v: np.arange(frames, dtype=float) for v in ("left", "right")}
    sides = {v: tracks[v] for v in ("left", "right")}
    found = fused.fused_joints(tracks["front"].xy, sides, views, warps, base_frame=0)
    assert abs(found["side_azimuth_degrees"]["left"] - 15.0) < 1.0
    assert abs(found["side_azimuth_degrees"]["right"]) < 1.0
    square = {"left": 0.0, "right": 0.0}
    with mock.patch.object(fused, "side_azimuths", lambda *a: square):
        level = fused.fused_joints(tracks["front"].xy, sides, views, warps, base_frame=0)
    assert np.nanmax(bone_direction_errors(found["joints"], truth)) < 2.5
    assert np.nanmax(bone_direction_errors(level["joints"], truth)) > 10.0


def test_a_shallow_minimum_under_pixel_noise_is_still_taken():
    """Half a pixel of noise in every view flattens the length spread's minimum (the camera
    8 degrees off keeps 0.97 of the spread read square), which the former gate (at most 0.6)
    threw away for 0. Taken as it is, the left camera's azimuth is found within 2.5 degrees
    (measured 6.0, the right's 1.5), and the bones' p95 error is below that read square
    (measured 5.0 against 8.6)."""
    frames = 60
    truth = _jacks(frames)
    rig = standard_rig(320, 240)
    rig["left"] = _camera_at(98.0, rig["left"])
    rng = np.random.default_rng(0)
    tracks = {}
    for view, cam in rig.items():
        xy, _ = project(cam, truth)
        xy = xy + rng.normal(0.0, 0.5, xy.shape)
        tracks[view] = Track(view, VideoInfo(f"{view}.mp4", 30.0, 320, 240, frames), xy,
                             np.full((frames, 15), MEASURED, np.uint8), np.zeros(15))
    views = {v: perspective.fit_view(tracks[v].xy[0], 320, 240, 40.0, 1.65) for v in rig}
    warps = {v: np.arange(frames, dtype=float) for v in ("left", "right")}
    sides = {v: tracks[v] for v in ("left", "right")}
    found = fused.fused_joints(tracks["front"].xy, sides, views, warps, base_frame=0)
    assert abs(found["side_azimuth_degrees"]["left"] - 8.0) < 2.5
    assert abs(found["side_azimuth_degrees"]["right"]) < 2.5
    square = {"left": 0.0, "right": 0.0}
    with mock.patch.object(fused, "side_azimuths", lambda *a: square):
        level = fused.fused_joints(tracks["front"].xy, sides, views, warps, base_frame=0)
    assert np.nanpercentile(bone_direction_errors(found["joints"], truth), 95) \
        < np.nanpercentile(bone_direction_errors(level["joints"], truth), 95)
