"""The whole method end to end on the committed sample takes, against their known truth."""
from pathlib import Path

import numpy as np
import pytest

from lampcap.core.lamps import BONES, LAMPS
from lampcap.core.metrics import bone_direction_errors, identity_accuracy
from lampcap.core.pipeline import capture, take_name
from lampcap.core.synth.takes import load_truth, true_sync

SAMPLE = Path(__file__).resolve().parents[1] / "sample_blend" / "jumping_jacks"


@pytest.fixture(scope="module")
def result():
    return capture(*(str(SAMPLE / f"{v}.mp4") for v in ("front", "left", "right")))


@pytest.fixture(scope="module")
def truth():
    return load_truth(SAMPLE / "truth.npz")


def test_every_front_frame_has_joints(result, truth):
    assert result.frame_count == len(truth.views["front"].perf_time)
    assert np.isfinite(result.joints).all()
    assert result.fps == pytest.approx(20.0)


def test_bone_directions_against_truth(result, truth):
    """The paper's method on real motion (CMU jumping jacks) through a pinhole camera."""
    errors = bone_direction_errors(result.joints, truth.joints)
    assert np.median(errors) < 10.0                  # degrees; measured 8.1
    assert np.percentile(errors, 95) < 25.0          # measured 19.2
    trunk = errors[:, [b.name in ("pelvis", "spine") for b in BONES]]
    assert np.median(trunk) < 8.0                    # measured 5.7


@pytest.mark.parametrize("view, minimum", [("front", 0.995), ("left", 0.93), ("right", 0.92)])
def test_identity_accuracy_of_the_tracks(result, truth, view, minimum):
    """Share of visible lamp-frames tracked onto the right lamp (within 2 px of its truth)."""
    track, vt = result.tracks[view], truth.views[view]
    accuracy = identity_accuracy(track.xy, track.state, vt.xy, vt.visible, radius=2.0)
    assert accuracy >= minimum                       # measured 1.0, 0.952, 0.941


def test_front_centroids_within_a_pixel(result, truth):
    vt = truth.views["front"]
    err = np.linalg.norm(result.tracks["front"].xy - vt.xy, axis=-1)[vt.visible]
    assert np.sqrt(np.mean(err ** 2)) < 0.6          # px at 320x240


@pytest.mark.parametrize("view", ["left", "right"])
def test_sync_maps_front_frames_to_the_same_moment(result, truth, view):
    """The side takes start later or earlier and run at their own pace (time warps of 5-10%)."""
    moving = truth.views["front"].perf_time > 0
    error = np.abs(result.sync[view] - true_sync(truth, view))[moving]
    assert np.median(error) <= 1.0                   # frames
    assert (np.diff(result.sync[view]) >= 0).all()


def test_report_says_what_happened(result):
    report = result.report
    assert report["frames"] == result.frame_count and report["fps"] == pytest.approx(20.0)
    assert report["views"]["front"]["lamps_found_first_frame"] == list(LAMPS)
    assert len(report["sync"]["left"]) == result.frame_count
    assert result.rest_joints.shape == (15, 3)


def test_capture_is_named_after_the_take():
    assert take_name("/x/jumping_jacks/front.mp4") == "jumping_jacks"
    assert take_name("/x/walk_front.mp4") == "walk"
    assert take_name("/x/Dance.MP4") == "Dance"


def test_takes_tracked_at_once_report_progress_and_a_cancel_stops_them_all(bad_inputs):
    """track_views with three workers: one thread per take, progress calls from all three views
    one at a time, and after progress returns False no view is tracked further."""
    import threading

    from lampcap.core.errors import CancelledError
    from lampcap.core.pipeline import track_views
    from lampcap.core.settings import Settings
    from lampcap.core.video import read_info

    infos = {v: read_info(p) for v, p in zip(("front", "left", "right"), bad_inputs["good"])}
    calls, threads = [], set()

    def record(view, frame, total):
        calls.append((view, frame))
        threads.add(threading.current_thread().name)

    tracks, _, _ = track_views(infos, Settings(), record, workers=3)
    assert sorted(calls) == sorted((v, f) for v in infos for f in range(10))
    assert len(threads) == 3 and threading.current_thread().name not in threads
    one_by_one, _, _ = track_views(infos, Settings(), workers=1)
    for view in infos:
        np.testing.assert_array_equal(tracks[view].xy, one_by_one[view].xy)

    calls.clear()

    def cancel_at_left_3(view, frame, total):
        calls.append((view, frame))
        return (view, frame) != ("left", 3)

    for workers in (1, 3):
        with pytest.raises(CancelledError, match="nothing was changed"):
            track_views(infos, Settings(), cancel_at_left_3, workers=workers)
        assert calls[-1] == ("left", 3)
    with pytest.raises(CancelledError):
        capture(*bad_inputs["good"], progress=cancel_at_left_3)
    assert calls[-1] == ("left", 3)
