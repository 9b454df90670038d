"""The 3D modes against truth: fused (default), paper and front-only; perspective; smoothing."""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from lampcap.core.errors import SettingsError, TakeMismatchError
from lampcap.core.lamps import BONE_INDEX, LAMP_INDEX, PREDICTED
from lampcap.core.metrics import bone_direction_errors, joint_errors_cm
from lampcap.core.pipeline import capture
from lampcap.core.reconstruct import modes
from lampcap.core.reconstruct.modes import smoothing_warnings
from lampcap.core.settings import Settings
from lampcap.core.synth import bvh, motion, takes
from lampcap.core.synth.takes import TakePlan, load_truth

SAMPLE = Path(__file__).resolve().parents[2] / "sample_blend" / "jumping_jacks"
TAKES = [str(SAMPLE / f"{v}.mp4") for v in ("front", "left", "right")]



@pytest.fixture(scope="module")
def truth():
    return load_truth(SAMPLE / "truth.npz")


@pytest.mark.parametrize("mode, median, p95", [
    ("fused", 0.8, 3.5),          # measured 0.4, 2.0 (goals: 3, 10)
    ("paper", 10.0, 25.0),        # measured 8.2, 20.0
    ("front_only", 8.0, 25.0),    # measured 6.4, 19.8
])
def test_bone_direction_error_per_mode(truth, mode, median, p95):
    result = capture(*TAKES, Settings(mode=mode))
    errors = bone_direction_errors(result.joints, truth.joints)
    assert np.median(errors) < median
    assert np.percentile(errors, 95) < p95
    assert result.report["mode"] == mode
    # only front-only signs can be guesses, so only it lists ambiguous frames
    assert ("ambiguous_frames" in result.report) == (mode == "front_only")


def test_front_only_needs_no_side_takes(truth):
    result = capture(TAKES[0], None, None, Settings(mode="front_only"))
    assert result.frame_count == len(truth.views["front"].perf_time)
    assert result.sync == {} and "left" not in result.tracks


def test_front_only_lists_its_ambiguous_frames_in_the_report(monkeypatch, tmp_path):
    """README: frames where a part's sign is still a guess with real depth are listed in
    report.json as ambiguous (ambiguous_frames, front frame numbers)."""
    import json

    from lampcap.core.files import outputs

    solved = []

    def recording(*args, **kwargs):
        solved.append(real(*args, **kwargs))
        return solved[-1]

    real = modes.front_only_joints
    monkeypatch.setattr(modes, "front_only_joints", recording)
    result = capture(TAKES[0], None, None, Settings(mode="front_only"))
    expected = np.flatnonzero(solved[0]["ambiguous"]).tolist()
    assert expected  # the sample's front-only solve has guessed signs with depth
    outputs.write_report_json(result, str(tmp_path / "report.json"))
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["ambiguous_frames"] == result.report["ambiguous_frames"] == expected


def test_side_takes_are_required_outside_front_only():
    with pytest.raises(TakeMismatchError, match="no left take given"):
        capture(TAKES[0], None, TAKES[2])


@pytest.mark.parametrize("hz, warns", [(6.0, False), (9.9, False), (10.0, True), (15.0, True),
                                       (0, False), (None, False)])
def test_smoothing_at_half_the_frame_rate_or_more_warns(hz, warns):
    got = smoothing_warnings(Settings(mode="front_only", smoothing_hz=hz), 20.0)
    assert got == ([f"smoothing at {hz:g} Hz has no effect at 20 frames/s: give less than 10 Hz "
                    "(half the frame rate), or 0 for none"] if warns else [])
    assert smoothing_warnings(Settings(mode="paper", smoothing_hz=hz), 20.0) == []  # never smooths


def test_a_capture_warns_of_smoothing_that_does_nothing():
    """15 Hz on the 20 frames/s sample: the joints come out unsmoothed, and the capture says so."""
    settings = Settings(mode="front_only", smoothing_hz=15.0, max_frames=30)
    result = capture(TAKES[0], None, None, settings)
    assert [w for w in result.warnings if w.startswith("smoothing")] == [
        "smoothing at 15 Hz has no effect at 20 frames/s: give less than 10 Hz (half the frame "
        "rate), or 0 for none"]
    assert result.report["warnings"] == list(result.warnings)
    assert result.report["jitter_mm"]["smoothed"] == result.report["jitter_mm"]["raw"]


@pytest.fixture(scope="module")
def stepping_takes(tmp_path_factory):
    """A performer standing in the calibration pose who walks 0.8 m straight at the camera."""
    sample = motion.with_calibration(
        motion.motion_from_bvh(bvh.read_bvh(SAMPLE.parent / "mocap" / "13_29_clip.bvh")))
    pose = sample.lamps[0]
    frames = 60
    toward = np.linspace(0.0, -0.8, frames)[:, None, None] * np.array([0.0, 1.0, 0.0])
    stepping = motion.Motion(20.0, pose[None] + toward)
    folder = tmp_path_factory.mktemp("stepping")
    plans = {v: TakePlan(lead_in_s=0.5, amplitude=0.05) for v in ("front", "left", "right")}
    takes.make_takes(stepping, folder, plans=plans, seed=3)
    return folder


def test_stepping_toward_the_camera_is_not_read_as_rotation(stepping_takes):
    """Perspective: the body grows in the front view; fused mode keeps the pose, moves the root."""
    truth = load_truth(stepping_takes / "truth.npz")
    paths = [str(stepping_takes / f"{v}.mp4") for v in ("front", "left", "right")]
    fused = capture(*paths, Settings(mode="fused"))
    errors = bone_direction_errors(fused.joints, truth.joints)
    assert np.percentile(errors, 95) < 5.0
    travelled = fused.joints[-1, LAMP_INDEX["waist"]] - fused.joints[0, LAMP_INDEX["waist"]]
    assert travelled[1] == pytest.approx(-0.8, abs=0.12)          # root motion toward -Y
    assert np.median(joint_errors_cm(fused.joints, truth.joints)) < 6.0
    paper = capture(*paths, Settings(mode="paper"))
    assert np.percentile(bone_direction_errors(paper.joints, truth.joints), 95) > 10.0


def test_any_frame_can_be_the_base_pose(truth):
    """Frame 10 of the front take (still the calibration pose) works as well as frame 0."""
    result = capture(*TAKES, Settings(base_frame=10))
    errors = bone_direction_errors(result.joints, truth.joints)
    assert np.median(errors) < 1.5
    assert result.rest_joints[LAMP_INDEX["head"], 2] > result.rest_joints[LAMP_INDEX["ankle.L"], 2]
    with pytest.raises(SettingsError, match="base frame 5000: the front take has only 130 frames"):
        capture(*TAKES, Settings(base_frame=5000))


@pytest.fixture(scope="module")
def twist_takes(tmp_path_factory):
    """Three takes of CMU side twists (13_29): the trunk turns past 90 degrees each way, and the
    shoulder that turns away hides from the front camera behind the body."""
    perf = motion.with_calibration(
        motion.motion_from_bvh(bvh.read_bvh(SAMPLE.parent / "mocap" / "13_29_twist_clip.bvh")))
    folder = tmp_path_factory.mktemp("twist")
    takes.make_takes(perf, folder, seed=1)
    return folder


@pytest.mark.parametrize("mode, p95, shoulders_p95", [
    ("fused", 9.0, 15.0),          # measured 6.6, 8.6 (before the trunk's placement: 12.2, 43)
    ("front_only", 50.0, 60.0),    # measured 36, 39 (before the trunk's turn: 110, 163)
])
def test_a_trunk_turned_past_90_degrees(twist_takes, mode, p95, shoulders_p95):
    truth = load_truth(twist_takes / "truth.npz")
    paths = [str(twist_takes / f"{v}.mp4") for v in ("front", "left", "right")]
    errors = bone_direction_errors(capture(*paths, Settings(mode=mode)).joints, truth.joints)
    shoulders = errors[:, [BONE_INDEX["shoulder.R"], BONE_INDEX["shoulder.L"]]]
    assert np.percentile(errors, 95) < p95
    assert np.percentile(shoulders, 95) < shoulders_p95


def test_a_side_camera_is_fitted_where_its_take_is_first_identified():
    """A side take identified a few frames in (the hard set's walk: its first four frames only
    predicted) is fitted at the first frame that shows it, within FIT_CARRY_S of the frame
    mapped to the base frame: a sync right on the lead-in no longer leaves that camera
    unknown (NaN, no depth from that take: the walk's bones 24 deg median with its true sync)."""
    left = capture(*TAKES).tracks["left"]
    state = left.state.copy()
    state[:4] = PREDICTED
    late = dataclasses.replace(left, state=state)
    view = modes._fitted_view(late, 0, Settings())
    assert np.isfinite(view.distance)
    assert view == modes._fitted_view(left, 4, Settings())
