"""core/pipeline.py: the whole method end to end on the committed sample takes, against their
known truth, and takes that cannot be combined named in the error."""
import dataclasses
from pathlib import Path

import cv2
import numpy as np
import pytest

from lampcap.core.errors import LampsNotFoundError, TakeMismatchError, VideoError
from lampcap.core.files.video import iter_frames
from small_takes import black, write_video
from lampcap.core.lamps import BONES, LAMP_INDEX, LAMPS, MISSING, SEGMENTS
from lampcap.core.metrics import bone_direction_errors, identity_accuracy, lamp_under
from lampcap.core.pipeline import capture, capture_warnings, check_side_takes, take_name
from lampcap.core.synth.takes import load_truth, true_sync
from lampcap.core.tracking.doubt import covered, used_lamps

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


def test_report_lists_the_doubtful_stretches(result, truth):
    """report["doubtful"]: per view, the stretches where a lamp the capture takes from it is in
    doubt (core.tracking.doubt), named in one warning when worth it. On the sample the front and
    left takes are in no doubt; the right take, tracked again with the front's heights, keeps 2
    lamp-frames off their lamp (8 before that second pass), which its 4 short stretches (11
    lamp-frames) do not cover; of its visible lamp-frames they flag 3 that are right. Stretches
    of at most 0.2 s over 0.3% of the lamp-frames are not worth a warning."""
    doubtful = result.report["doubtful"]
    assert doubtful["front"] == [] and doubtful["left"] == []
    right, vt = result.tracks["right"], truth.views["right"]
    assert all(set(s) == {"lamp", "first", "last", "reasons"} for s in doubtful["right"])
    flagged = covered(doubtful["right"], len(right.state))
    shown = vt.visible & (right.state != MISSING) & used_lamps("right")
    wrong = shown & (lamp_under(right.xy, vt.xy, vt.visible, 2.0) != np.arange(len(LAMPS)))
    assert len(doubtful["right"]) <= 6 and flagged.sum() <= 20     # measured 4, 11
    assert wrong.sum() <= 4                                        # measured 2
    assert (flagged & shown & ~wrong).sum() <= 5                   # measured 3
    assert not [w for w in result.warnings if w.startswith("doubtful identity")]


def test_capture_is_named_after_the_take():
    assert take_name("/x/jumping_jacks/front.mp4") == "jumping_jacks"
    assert take_name("/x/walk_front.mp4") == "walk"
    assert take_name("/x/Dance.MP4") == "Dance"


@pytest.mark.parametrize("file, name", [
    ("jumping_jacks_front.mp4", "jumping_jacks"), ("front_jacks.mp4", "jacks"),
    ("Walk-Front.mp4", "Walk"), ("walk.front.mp4", "walk"), ("FRONT walk.mp4", "walk"),
    # a "front" inside the name is part of it
    ("confrontation_front.mp4", "confrontation"), ("storefront_dance_front.mp4",
                                                   "storefront_dance"),
    ("Walk-Front-2.mp4", "Walk-Front-2"), ("frontflip_front.mp4", "frontflip"),
    ("flip_front.mp4", "flip"),
    # never empty: the folder's name, else lampcap
    ("Front.mp4", "session"), ("_front.mp4", "session")])
def test_only_a_front_word_at_either_end_leaves_the_name(file, name):
    assert take_name(f"/x/session/{file}") == name
    assert take_name(f"/{file}") == (name if name != "session" else "lampcap")


def test_swapped_side_takes_say_so():
    """The right take given as the left: the message names the role it was given and the swap."""
    front, left, right = (str(SAMPLE / f"{v}.mp4") for v in ("front", "left", "right"))
    with pytest.raises(LampsNotFoundError, match=(
            r"^right\.mp4 \(given as the left take\): it looks like the right take \(one "
            r"frame shows 8 of the 8 lamps a right take shows, none more than 6 of the 8 a "
            r"left take shows\); if the left and right takes are "
            r"swapped, swap them$")):
        capture(front, right, left)


def test_a_side_take_missing_a_lamp_captures_and_names_it(bad_inputs, tmp_path):
    """A left take with its wrist lamp off fits the right side no better: it is captured (the
    rest of the body identifies it) with a warning naming the lamp it never found."""
    from small_takes import write_take

    front, _, right = bad_inputs["good"]
    left = str(write_take(tmp_path / "left_unlit.mp4", "left", unlit=("wrist.L",)))
    result = capture(front, left, right)
    assert (result.tracks["left"].state[:, LAMP_INDEX["wrist.L"]] == MISSING).all()
    assert result.tracks["left"].identified[LAMP_INDEX["wrist.L"]] == -1
    assert any(w.startswith("left: left_unlit.mp4: wrist.L never found") for w in result.warnings)


# -- takes that cannot be combined ------------------------------------------------------------

def _first_sample_frame():
    return next(iter_frames(str(SAMPLE / "front.mp4")))


def test_black_video_names_the_take(tmp_path):
    paths = [write_video(tmp_path / f"{view}.avi", black(n))  # three files: not one take
             for n, view in zip((5, 6, 7), ("front", "left", "right"))]
    with pytest.raises(LampsNotFoundError, match=r"front\.avi: found no lamps in its first 5 "
                                                 r"frames"):
        capture(*paths)


def test_mismatched_fps(tmp_path):
    a = write_video(tmp_path / "a.avi", black(), fps=20.0)
    b = write_video(tmp_path / "b.avi", black(), fps=30.0)
    with pytest.raises(TakeMismatchError, match=r"b\.avi runs at 30 frames/s but a\.avi at 20"):
        capture(a, a, b)


def test_mismatched_size(tmp_path):
    a = write_video(tmp_path / "a.avi", black(), size=(320, 240))
    b = write_video(tmp_path / "b.avi", black(size=(640, 480)), size=(640, 480))
    with pytest.raises(TakeMismatchError, match=r"b\.avi is 640x480 but a\.avi is 320x240"):
        capture(a, b, a)


def test_a_still_image_is_not_a_video(tmp_path):
    """A PNG given as a take is named as a still image, not compared by frame rate."""
    still = tmp_path / "still.png"
    cv2.imwrite(str(still), _first_sample_frame())
    left, right = (str(SAMPLE / f"{v}.mp4") for v in ("left", "right"))
    with pytest.raises(VideoError, match=r"still\.png: a still image, not a video; give the "
                                         r"front take as a video file"):
        capture(str(still), left, right)
    with pytest.raises(VideoError, match="give the right take as a video file"):
        capture(left, left, str(still))


def test_report_says_how_far_each_segment_trusted_the_side_takes(result):
    """report["side_depth_share"]: per segment, the share of front frames whose depth came from
    a side take (the rest fell back to foreshortening). On the sample every segment is read
    from the sides but for the right hip and thigh, whose hip.R the right take loses for a
    while (measured 0.946), and the forearms, whose wrists the side takes read more than
    fused.HEIGHT_AGREEMENT_M off the front's heights in a few frames (0.977 each)."""
    share = result.report["side_depth_share"]
    assert list(share) == [s.name for s in SEGMENTS]
    assert all(0.9 <= v <= 1.0 for v in share.values())
    assert share["hip.R"] < 1.0 and share["thigh.R"] < 1.0 and share["upper_arm.L"] == 1.0
    # How far each side camera was found to stand off its 90 degrees: the sample's stand square.
    assert result.report["side_azimuth_degrees"] == {"left": 0.0, "right": 0.0}


def test_report_says_what_each_side_take_was_trusted_with(result):
    """report["side_trust"]: per side take and segment, the share of front frames whose
    direction is that take's depth ("depth") and whose foreshortened side that take chose
    ("sign"). A limb lamp is read by one take at a time, so its segment's two depth shares add
    up to side_depth_share; the right take reads the torso's and head's children as the left
    does (both take part). Where the sample's forearm is foreshortened (its lamps hidden in its
    side take for a few frames), that take still chose its side of the image plane."""
    trust, share = result.report["side_trust"], result.report["side_depth_share"]
    assert list(trust) == ["left", "right"]
    for view in trust:
        assert list(trust[view]) == [s.name for s in SEGMENTS]
    for s in SEGMENTS[2:]:
        both = trust["left"][s.name]["depth"] + trust["right"][s.name]["depth"]
        assert both == pytest.approx(share[s.name], abs=0.002)
    assert trust["left"]["upper_arm.L"]["depth"] == 1.0
    assert trust["right"]["upper_arm.R"]["depth"] == 1.0
    assert trust["left"]["torso"]["depth"] == trust["right"]["torso"]["depth"] == 1.0
    for view, forearm in (("left", "forearm.L"), ("right", "forearm.R")):
        used = trust[view][forearm]
        assert used["sign"] > 0.0
        assert used["depth"] + used["sign"] == pytest.approx(1.0, abs=0.002)


def test_a_side_camera_that_cannot_be_placed_is_named_in_a_warning(result):
    """A side camera perspective.fit_view could not place (its distance NaN: the hard set's
    circles_diff_calib_640, whose side takes show no ankle at the base frame, gave depth to no
    segment) is named, with what to do; a placed one is not."""
    details = {"front_lamp_frames_held": 0, "sync_disagreement": {},
               "camera_distance_m": {"front": 3.5, "left": float("nan"), "right": 2.9}}
    warnings = capture_warnings(result.tracks, details)
    named = [w for w in warnings if "camera could not be placed" in w]
    assert len(named) == 1 and named[0].startswith("left.mp4: the left camera could not")
    assert "--base-frame" in named[0]
    assert not [w for w in result.warnings if "camera could not be placed" in w]


def test_the_mirror_check_is_left_to_the_sequential_modes(result):
    """The sample's left take mirrored (x flipped) is refused as mirrored, but not where
    check_side_takes is told to leave the bends out (the simultaneous mode, whose cameras
    stand off 90 degrees where the bends mislead)."""
    left = result.tracks["left"]
    flipped = left.xy.copy()
    flipped[..., 0] = left.info.width - 1 - flipped[..., 0]
    tracks = {**result.tracks, "left": dataclasses.replace(left, xy=flipped)}
    with pytest.raises(TakeMismatchError, match="it looks mirrored"):
        check_side_takes(tracks)
    check_side_takes(tracks, mirrored=False)
