"""Doubtful stretches (core/tracking/doubt.py): a lamp held on its prediction, on a light beyond
its segment's reach, or on top of another lamp is in doubt; those frames are joined per lamp
into stretches and named in one warning when they are worth a look."""
import numpy as np

from lampcap.core.lamps import INTERPOLATED, LAMP_INDEX, LAMPS, MEASURED, PREDICTED
from lampcap.core.tracking.doubt import (covered, doubt_flags, doubt_report, doubt_warning,
                                         doubtful_stretches, predicted_run, stretches_of, Stretch, worth_warning)
from lampcap.core.settings import Settings
from lampcap.core.values import Track, VideoInfo

#: A standing body at 320x240 (px), head at the top, ankles at the bottom.
STANDING = {
    "head": (160, 20), "neck": (160, 45), "shoulder.R": (140, 50), "shoulder.L": (180, 50),
    "elbow.R": (132, 85), "elbow.L": (188, 85), "wrist.R": (128, 115), "wrist.L": (192, 115),
    "waist": (160, 120), "hip.R": (150, 125), "hip.L": (170, 125), "knee.R": (150, 170),
    "knee.L": (170, 170), "ankle.R": (150, 215), "ankle.L": (170, 215)}
FRAMES, FPS, HALF = 60, 20.0, 5.0   # the search window's half-side at 240 rows


def still_body():
    """(xy, state) of FRAMES frames of the standing body, every lamp measured."""
    xy = np.repeat(np.array([STANDING[n] for n in LAMPS], float)[None], FRAMES, axis=0)
    return xy, np.full((FRAMES, len(LAMPS)), MEASURED, np.uint8)


def track(xy, state, view="front"):
    return Track(view=view, info=VideoInfo(f"{view}.mp4", FPS, 320, 240, FRAMES), xy=xy,
                 state=state, hue=np.zeros(len(LAMPS)))


def only(stretches):
    return [(s.lamp, s.first, s.last, s.reasons) for s in stretches]


def test_a_still_body_is_in_no_doubt():
    xy, state = still_body()
    assert not doubt_flags(xy, state, HALF).any()
    assert doubtful_stretches(track(xy, state), HALF) == []
    assert doubt_warning([], 900) is None and not worth_warning([], 900, {"front": FPS})


def test_a_lamp_held_on_its_prediction_is_in_doubt_from_its_third_frame():
    """So is one interpolated across a gap: its place is a guess all the same."""
    xy, state = still_body()
    state[10:20, LAMP_INDEX["wrist.L"]] = PREDICTED
    state[30:33, LAMP_INDEX["knee.R"]] = INTERPOLATED
    state[40:42, LAMP_INDEX["knee.R"]] = INTERPOLATED          # two frames: no doubt
    assert predicted_run(state)[[9, 10, 12, 19, 20], LAMP_INDEX["wrist.L"]].tolist() == \
        [0, 1, 3, 10, 0]
    assert only(doubtful_stretches(track(xy, state), HALF)) == [
        ("wrist.L", 12, 19, ("unseen",))]
    state[30:36, LAMP_INDEX["knee.R"]] = INTERPOLATED
    assert only(doubtful_stretches(track(xy, state), HALF)) == [
        ("wrist.L", 12, 19, ("unseen",)), ("knee.R", 32, 35, ("unseen",))]


def test_a_lamp_on_a_light_beyond_its_segments_reach_is_stretched():
    """Both ends of a segment measured: both are in doubt; a measured end of a segment whose
    other end is only predicted is not."""
    xy, state = still_body()
    wrist = LAMP_INDEX["wrist.L"]
    xy[30:35, wrist] = (250, 215)                 # on a light by the ankles: forearm 4.4x long
    assert only(doubtful_stretches(track(xy, state), HALF)) == [
        ("elbow.L", 30, 34, ("stretched",)), ("wrist.L", 30, 34, ("stretched",))]
    state[30:35, wrist] = PREDICTED               # only held there: the wrist alone
    assert only(doubtful_stretches(track(xy, state), HALF)) == [
        ("wrist.L", 30, 34, ("unseen", "stretched"))]


def test_two_lamps_on_one_spot_are_crowded():
    """For 0.1 s at least: one frame of it (a lamp passing another) is left out."""
    xy, state = still_body()
    xy[40, LAMP_INDEX["shoulder.L"]] = np.array(STANDING["neck"]) + (2.0, 0.0)
    assert np.count_nonzero(doubt_flags(xy, state, HALF)[40]) == 2
    assert doubtful_stretches(track(xy, state), HALF) == []
    xy[50:52, LAMP_INDEX["shoulder.L"]] = np.array(STANDING["neck"]) + (2.0, 0.0)
    assert only(doubtful_stretches(track(xy, state), HALF)) == [
        ("neck", 50, 51, ("crowded",)), ("shoulder.L", 50, 51, ("crowded",))]
    xy[[40, 50, 51], LAMP_INDEX["shoulder.L"]] = np.array(STANDING["neck"]) + (3.0, 0.0)
    assert doubtful_stretches(track(xy, state), HALF) == []    # 0.6 half-sides apart


def test_doubtful_frames_close_together_make_one_stretch():
    flags = np.zeros((40, len(LAMPS)), np.uint8)
    flags[[10, 11, 12, 16, 17, 30], LAMP_INDEX["knee.R"]] = 1
    merged = stretches_of(flags, "front", merge=4)     # 0.2 s at 20 frames/s
    assert [(s.first, s.last) for s in merged] == [(10, 17), (30, 30)]
    assert [(s.first, s.last) for s in stretches_of(flags, "front", merge=2)] == \
        [(10, 12), (16, 17), (30, 30)]


def test_a_side_take_is_in_doubt_only_for_the_lamps_a_capture_takes_from_it():
    """The left take's far-side (.R) lamps are hidden most of the time and used for nothing."""
    xy, state = still_body()
    state[10:20, [LAMP_INDEX["elbow.R"], LAMP_INDEX["elbow.L"]]] = PREDICTED
    assert only(doubtful_stretches(track(xy, state, "left"), HALF)) == [
        ("elbow.L", 12, 19, ("unseen",))]


def test_one_warning_names_the_longest_stretches():
    stretches = [Stretch("left", "wrist.L", 120, 160, ("unseen",)),
                 Stretch("front", "neck", 5, 6, ("crowded",)),
                 Stretch("right", "hip.R", 30, 49, ("stretched", "crowded")),
                 Stretch("front", "knee.L", 70, 79, ("unseen",)),
                 Stretch("left", "waist", 0, 4, ("unseen",)),
                 Stretch("front", "head", 9, 9, ("crowded",))]
    warning = doubt_warning(stretches, 4000)
    assert warning.startswith(
        "doubtful identity in 6 stretches (79 of 4,000 lamp-frames, 2.0%): left wrist.L frames 120-160 "
        "(unseen), right hip.R frames 30-49 (stretched/crowded), front knee.L frames 70-79 "
        "(unseen), left waist frames 0-4 (unseen), and 2 more; report.json's doubtful")
    assert Stretch("left", "wrist.L", 120, 160, ("unseen",)).as_dict() == {
        "lamp": "wrist.L", "first": 120, "last": 160, "reasons": ["unseen"]}
    flags = covered([s.as_dict() for s in stretches if s.view == "left"], 200)
    assert flags.sum() == 46 and flags[120:161, LAMP_INDEX["wrist.L"]].all()


def test_a_few_short_stretches_are_not_worth_a_warning():
    """A lamp hidden for a few frames is doubtful there and nothing more: the warning waits for
    a stretch of 0.5 s or doubt over 1% of the lamp-frames (report.json lists them all)."""
    short = [Stretch("right", "hip.R", 108, 111, ("unseen",)),
             Stretch("right", "waist", 65, 66, ("crowded",))]
    fps = {"left": FPS, "right": FPS}
    assert not worth_warning(short, 4000, fps)                       # 6 lamp-frames, 0.2 s
    assert worth_warning(short, 500, fps)                             # 1.2% of 500
    knee = [Stretch("left", "knee.L", 0, 9, ("unseen",))]            # 10 frames: 0.5 s
    assert worth_warning(short + knee, 4000, fps)
    assert not worth_warning(short + knee, 4000, {"left": 2 * FPS, "right": FPS})   # 0.25 s


def test_a_capture_with_a_long_doubtful_stretch_is_warned_once():
    """doubt_report: report.json's stretches per view, and the one warning naming them."""
    xy, state = still_body()
    state[10:30, LAMP_INDEX["knee.R"]] = PREDICTED                 # 1 s held on its prediction
    warnings, doubtful = doubt_report({"front": track(xy, state)}, Settings())
    assert doubtful == {"front": [{"lamp": "knee.R", "first": 12, "last": 29,
                                   "reasons": ["unseen"]}]}
    assert warnings == [doubt_warning(doubtful_stretches(track(xy, state), HALF), 900)]
    assert warnings[0].startswith("doubtful identity in 1 stretch (18 of 900 lamp-frames, 2.0%)")
