"""Ground contact against truth: planted feet stop sliding, the floor is at z = 0, and the pose
(every bone's direction) is exactly the solve's."""
from pathlib import Path

import numpy as np
import pytest

from lampcap.core.errors import SettingsError
from lampcap.core.lamps import LAMP_INDEX
from lampcap.core.metrics import bone_direction_errors
from lampcap.core.reconstruct import ground
from lampcap.core.reconstruct.perspective import ANKLE_HEIGHT_FRACTION
from lampcap.core.settings import DEFAULTS, Settings
from lampcap.core.synth import bvh, motion

MOCAP = Path(__file__).resolve().parents[2] / "sample_blend" / "mocap"
FPS, HEIGHT = 20.0, 1.70
ANKLES = [LAMP_INDEX[a] for a in ground.ANKLES]


@pytest.fixture(scope="module")
def walk():
    """CMU 131_01 (walking) after the calibration pose, at 20 frames/s: the truth."""
    perf = motion.with_calibration(motion.motion_from_bvh(bvh.read_bvh(MOCAP /
                                                                       "131_01_walk_clip.bvh")))
    return motion.lamp_positions_at(perf, np.arange(0.0, perf.duration, 1.0 / FPS))


def sliding(truth: np.ndarray, seed: int = 1) -> np.ndarray:
    """The truth as a solve whose root jitters: each frame the whole body is off by 5 mm across
    the floor in a direction of its own (each frame's depth measured anew, as a solve's is), and
    it sits 25 mm low."""
    rng = np.random.default_rng(seed)
    jitter = rng.normal(size=(len(truth), 2))
    jitter *= 0.005 / np.linalg.norm(jitter, axis=1, keepdims=True)
    shift = np.concatenate([jitter, np.full((len(truth), 1), -0.025)], axis=1)
    return truth + shift[:, None, :]


def floor_mm(joints, planted):
    """How far the planted ankle lamps are above (or below) their height over z = 0, mm."""
    z = joints[:, ANKLES, 2]
    return (np.median(z[planted]) - ANKLE_HEIGHT_FRACTION * HEIGHT) * 1000.0


def test_contact_is_found_on_the_stance_frames_of_a_walk(walk):
    planted = ground.detect_contact(walk, FPS, DEFAULTS.contact_speed, HEIGHT)
    # The calibration pose stands on both feet (until the blend into the walk moves the left
    # one, 0.29 m/s); the swinging foot (up to 0.4 m high) is never planted.
    assert planted[:4].all() and not planted[5:9, 1].any()
    z = walk[:, ANKLES, 2]
    assert not planted[z > z.min() + 0.1].any()
    assert 0.45 < planted.mean() < 0.75                 # measured 0.58
    assert ground.foot_slide_mm(walk, planted) < 4.5    # the truth's own ankle roll: 3.8


def test_pinning_stops_the_slide_and_puts_the_floor_at_zero(walk):
    truth_planted = ground.detect_contact(walk, FPS, DEFAULTS.contact_speed, HEIGHT)
    solve = sliding(walk)
    pinned, details = ground.ground_contact(solve, FPS, DEFAULTS.contact_speed, HEIGHT)
    before = ground.foot_slide_mm(solve, truth_planted)
    after = ground.foot_slide_mm(pinned, truth_planted)
    assert before > 7.0                                      # measured 8.8
    assert after < 3.2              # measured 2.8, below the truth's own ankle roll (3.8)
    assert details["slide_mm"]["before"] > 2.5 * details["slide_mm"]["after"]   # 9.1, 3.1
    assert floor_mm(solve, truth_planted) == pytest.approx(-25.0 + floor_mm(walk, truth_planted))
    assert abs(floor_mm(pinned, truth_planted)) < 2.0        # measured 0.0
    # The pose is the solve's: the same bone directions, so the same bone error.
    np.testing.assert_allclose(bone_direction_errors(pinned, walk),
                               bone_direction_errors(solve, walk), atol=1e-4)
    assert details["planted_frames"]["ankle.R"] > 30         # measured 41


def test_the_body_does_not_lag_behind_a_rolling_foot(walk):
    """A planted ankle lamp rolls forward over its foot (the truth's own slide): pinned for
    good, each step would leave the body one roll behind. The correction fades: the truth goes
    through ground contact nearly unchanged across the floor."""
    pinned, _ = ground.ground_contact(walk, FPS, DEFAULTS.contact_speed, HEIGHT)
    moved = np.linalg.norm((pinned - walk)[:, LAMP_INDEX["waist"], :2], axis=1)
    assert moved.max() < 0.045      # measured 0.033 within a stance; 0.073 if held for good
    assert moved[-1] < 0.015                                 # measured 0.004 (0.063)
    # The front-only mode's root wanders with the body's apparent size: held for good there.
    held, _ = ground.ground_contact(walk, FPS, DEFAULTS.contact_speed, HEIGHT,
                                    ground.fade_for("front_only"))
    assert np.linalg.norm((held - walk)[-1, LAMP_INDEX["waist"], :2]) > 0.05   # measured 0.063


def test_an_ankle_never_placed_leaves_the_other_pinned_and_every_joint_known(walk):
    """A solve with no right ankle at all (NaN: a lamp no view ever saw): the left ankle's
    contacts still pin the body, and no joint that was known becomes NaN."""
    solve = sliding(walk)
    solve[:, LAMP_INDEX["ankle.R"]] = np.nan
    pinned, details = ground.ground_contact(solve, FPS, DEFAULTS.contact_speed, HEIGHT)
    known = np.isfinite(solve).all(-1)
    assert np.isfinite(pinned[known]).all()
    assert details["planted_frames"]["ankle.R"] == 0
    assert details["planted_frames"]["ankle.L"] > 25                   # measured 34
    assert details["slide_mm"]["before"] > 2.5 * details["slide_mm"]["after"]   # 10.1, 2.4


def test_a_jump_keeps_its_height(walk):
    """Both feet leave the floor for half a second: the body is not pulled down to it."""
    jump = walk.copy()
    lift = 0.3 * np.sin(np.linspace(0.0, np.pi, 10))
    jump[30:40] += np.stack([np.zeros(10), np.zeros(10), lift], axis=1)[:, None, :]
    pinned, _ = ground.ground_contact(jump, FPS, DEFAULTS.contact_speed, HEIGHT)
    np.testing.assert_allclose(pinned[30:40, ANKLES, 2] - pinned[29, ANKLES, 2],
                               jump[30:40, ANKLES, 2] - jump[29, ANKLES, 2], atol=0.02)


def test_without_planted_frames_only_the_floor_moves(walk):
    solve = sliding(walk)
    pinned, details = ground.ground_contact(solve, FPS, 1e-6, HEIGHT)
    assert sum(details["planted_frames"].values()) == 0
    assert details["slide_mm"] == {"before": None, "after": None}
    shift = pinned - solve
    assert np.ptp(shift, axis=(0, 1)).max() < 1e-12 and shift[0, 0, :2] == pytest.approx(0.0)
    assert pinned[:, ANKLES, 2].min() == pytest.approx(ANKLE_HEIGHT_FRACTION * HEIGHT)


@pytest.mark.parametrize("speed", [0.0, -1.0, float("nan")])
def test_a_contact_speed_must_be_positive(speed):
    with pytest.raises(SettingsError, match="contact speed"):
        Settings(contact_speed=speed)


def test_a_capture_pins_feet_unless_told_not_to():
    """The sample (jumping jacks): the same bone error either way, less slide with contact."""
    from lampcap.core.pipeline import capture
    from lampcap.core.synth.takes import load_truth

    sample = MOCAP.parent / "jumping_jacks"
    paths = [str(sample / f"{v}.mp4") for v in ("front", "left", "right")]
    truth = load_truth(sample / "truth.npz").joints
    on, off = capture(*paths, Settings()), capture(*paths, Settings(ground_contact=False))
    assert np.abs(on.joints - off.joints).max() > 0.005
    np.testing.assert_allclose(bone_direction_errors(on.joints, truth),
                               bone_direction_errors(off.joints, truth), atol=1e-4)
    planted = ground.detect_contact(truth, on.fps, DEFAULTS.contact_speed, HEIGHT)
    before, after = (ground.foot_slide_mm(j, planted) for j in (off.joints, on.joints))
    assert after < 0.9 * before                              # measured 1.76 -> 1.45
    assert floor_mm(off.joints, planted) < -1.0              # measured -1.6
    assert abs(floor_mm(on.joints, planted)) < 0.5           # measured 0.0
