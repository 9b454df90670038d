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


def _fused_both_ways(truth: np.ndarray, left_deg: float, noise_px: float = 0.0):
    """fused_joints of `truth` filmed by the standard rig with its left camera at left_deg
    (pixel noise of noise_px in every view): as found, and read square (both azimuths 0)."""
    frames = len(truth)
    rig = standard_rig(320, 240)
    rig["left"] = _camera_at(left_deg, rig["left"])
    rng = np.random.default_rng(0)
    tracks = {}
    for view, cam in rig.items():
        xy, _ = project(cam, truth)
        if noise_px:
            xy = xy + rng.normal(0.0, noise_px, xy.shape)
        tracks[view] = Track(view, VideoInfo(f"{view}.mp4", 30.0, 320, 240, frames), xy,
                             np.full((frames, 15), MEASURED, np.uint8), np.zeros(15))
    views = {v: perspective.fit_view(tracks[v].xy[0], 320, 240, 40.0, 1.65) for v in rig}
    warps = {v: np.arange(frames, dtype=float) for v in ("left", "right")}
    sides = {v: tracks[v] for v in ("left", "right")}
    found = fused.fused_joints(tracks["front"].xy, sides, views, warps, base_frame=0)
    square = {"left": 0.0, "right": 0.0}
    with mock.patch.object(fused, "side_azimuths", lambda *a: square):
        level = fused.fused_joints(tracks["front"].xy, sides, views, warps, base_frame=0)
    return found, level


def test_a_left_camera_15_degrees_off_is_found_and_read_through():
    """The left camera stands at 105 degrees (15 behind its 90). Its azimuth is found within
    1 degree (measured 14.5, the right camera's 0); read through it, every bone stays within
    2.5 degrees of the truth (measured 1.5); read square, up to 15.1 off."""
    truth = _jacks(60)
    found, level = _fused_both_ways(truth, 105.0)
    assert abs(found["side_azimuth_degrees"]["left"] - 15.0) < 1.0
    assert abs(found["side_azimuth_degrees"]["right"]) < 1.0
    assert np.nanmax(bone_direction_errors(found["joints"], truth)) < 2.5
    assert np.nanmax(bone_direction_errors(level["joints"], truth)) > 10.0


def test_a_take_standing_still_for_its_first_half_still_finds_the_turn():
    """The body stands still for 40 frames, then raises its arms twice, with a fifth of a
    pixel of noise in every view; the left camera stands at 80 degrees (10 before its 90).
    The still half alone finds no clear turn (its best, -16.5, keeps 0.96 of its square
    spread), so the former check that both halves agree within 6 degrees threw the estimate
    away for 0. Now that half has no say: the left azimuth is found within 1.5 degrees
    (measured -10.4, the right's 0.0), and the bones' p95 error is below 3 (read square,
    above 6)."""
    moving = _jacks(40)
    truth = np.concatenate([np.repeat(moving[:1], 40, axis=0), moving])
    found, level = _fused_both_ways(truth, 80.0, noise_px=0.2)
    assert abs(found["side_azimuth_degrees"]["left"] + 10.0) < 1.5
    assert abs(found["side_azimuth_degrees"]["right"]) < 1.5
    p95 = [np.nanpercentile(bone_direction_errors(j, truth), 95)
           for j in (found["joints"], level["joints"])]
    assert p95[0] < 3.0 and p95[1] > 6.0


def test_a_segment_seen_in_a_short_stretch_has_no_say():
    """The left camera stands at 100 degrees; over 120 frames of raising the arms the side take
    sees the left wrist only in frames 50-60 (11 frames: MIN_FRAMES, but under MIN_SHARE of
    the take), and there as a camera at 80 degrees would. The forearm.L takes no part: the
    azimuth is the one found without that wrist at all, within 1 degree of the truth
    (measured 9.5; with the forearm taking part, 0.0)."""
    from lampcap.core.reconstruct import azimuth

    truth = _jacks(120)
    rig = standard_rig(320, 240)
    rig["left"] = _camera_at(100.0, rig["left"])
    xy = {v: project(cam, truth)[0] for v, cam in rig.items()}
    views = {v: perspective.fit_view(xy[v][0], 320, 240, 40.0, 1.65) for v in rig}
    wrist = LAMP_INDEX["wrist.L"]
    unseen = xy["left"].copy()
    unseen[:, wrist] = np.nan
    stretch = unseen.copy()
    stretch[50:61, wrist] = project(_camera_at(80.0, rig["left"]), truth)[0][50:61, wrist]
    found = [np.degrees(azimuth.side_azimuth(xy["front"], views["front"], side, views["left"],
                                             "left")) for side in (stretch, unseen)]
    assert found[0] == found[1] and abs(found[0] - 10.0) < 1.0
