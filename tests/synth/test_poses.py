"""Tests of core.synth.poses: the calibration pose held imperfectly, and standing sway."""
from __future__ import annotations

import numpy as np
import pytest

from lampcap.core.lamps import LAMP_INDEX as I, SEGMENTS
from lampcap.core.synth import motion, poses


def _arm(pose, side):
    d = pose[I[f"wrist.{side}"]] - pose[I[f"shoulder.{side}"]]
    return d / np.linalg.norm(d)


def test_each_arm_held_at_its_own_angle(perf):
    first = perf.lamps[0]
    pose = poses.imperfect_calibration(first, (52.0, 69.0), (-6.0, 7.5))
    for side, angle, forward, sign in (("R", 52.0, -6.0, -1), ("L", 69.0, 7.5, 1)):
        d = _arm(pose, side)
        assert np.degrees(np.arcsin(-d[1])) == pytest.approx(forward)       # toward -Y
        assert np.degrees(np.arctan2(sign * d[0], -d[2])) == pytest.approx(angle)
        for a, b in (("shoulder", "elbow"), ("elbow", "wrist")):
            before = np.linalg.norm(first[I[f"{b}.{side}"]] - first[I[f"{a}.{side}"]])
            after = np.linalg.norm(pose[I[f"{b}.{side}"]] - pose[I[f"{a}.{side}"]])
            assert after == pytest.approx(before)
    standard = motion.calibration_pose(first)
    same = poses.imperfect_calibration(first, (60.0, 60.0), (0.0, 0.0))
    np.testing.assert_allclose(same, standard, atol=1e-12)


def test_standing_sway_is_small_and_fades_out(perf):
    still = np.repeat(perf.lamps[:1], 200, axis=0)
    t = np.arange(200) / 50.0                               # 4 s
    how = poses.Sway(body_deg=(0.8, -0.5), body_hz=(0.3, 0.45), arm_deg=(3.0, -2.0),
                     arm_hz=(0.4, 0.25), hold_s=1.5, fade_s=0.8)
    swayed = poses.sway(still, t, how)
    move = np.linalg.norm(swayed - still, axis=-1)
    head = move[:, I["head"]]
    height = still[0, I["head"], 2]
    assert 0.005 < head[:75].max() <= height * np.radians(np.hypot(0.8, 0.5)) + 1e-9
    assert move[:, [I["ankle.R"], I["ankle.L"]]].max() < 0.2 * head.max()   # pivots on the feet
    assert move[t >= 1.5 + 0.8].max() < 1e-12                        # over after the fade
    wrist = move[:75, I["wrist.R"]]
    reach = np.linalg.norm(still[0, I["wrist.R"]] - still[0, I["shoulder.R"]])
    assert wrist.max() > 0.5 * reach * np.radians(3.0)
    # lengths kept: the arm only turns about its shoulder, the body about the ankles
    for a, b in (("shoulder.R", "wrist.R"), ("hip.L", "head")):
        d = np.linalg.norm(swayed[:, I[a]] - swayed[:, I[b]], axis=-1)
        assert np.ptp(d) < 1e-9


def test_ease_from_a_pose_into_the_motion_keeps_every_bone_length(perf):
    start = motion.calibration_pose(perf.lamps[0])
    eased = motion.ease_from(start, perf, 0.5)
    n = len(eased.lamps) - len(perf.lamps)
    assert n == round(0.5 * perf.fps)
    np.testing.assert_allclose(eased.lamps[0], start, atol=1e-12)
    np.testing.assert_allclose(eased.lamps[n:], perf.lamps)
    # a blend of positions (the old set's with_calibration) shortens a swinging arm; turning doesn't
    blended = motion.with_calibration(perf, blend_s=0.5).lamps[:n]
    arm = np.linalg.norm(blended[:, I["elbow.R"]] - blended[:, I["shoulder.R"]], axis=-1)
    assert np.ptp(arm) > 1e-3
    for segment in SEGMENTS:
        a, b = I[segment.axis], I[segment.child]
        lengths = np.linalg.norm(eased.lamps[:n + 1, b] - eased.lamps[:n + 1, a], axis=-1)
        assert np.ptp(lengths) < 1e-9, segment.name
