"""Tracking (paper 3.8) on candidate lists with known truth."""
from unittest import mock

import numpy as np
import pytest

from lampcap.core.lamps import INTERPOLATED, LAMPS, MEASURED, MISSING, PREDICTED
from lampcap.core.settings import Settings
from lampcap.core.tracking.gaps import fill_gaps
from lampcap.core.tracking.stacking import stacked
from lampcap.core.tracking.tracker import TrackedFrame, track_frames
from lampcap.core.values import Detection

N = len(LAMPS)


def detection(xy, hue):
    xy = np.asarray(xy, float).reshape(-1, 2)
    return Detection(xy=xy, area=np.full(len(xy), 20.0), hue=np.asarray(hue, float),
                     split=np.zeros(len(xy), bool))


def run(frames, first):
    out = list(track_frames(frames, np.asarray(first), fps=20.0, frame_height=240,
                            settings=Settings()))
    return np.array([o[0] for o in out]), np.array([o[1] for o in out])


def two_lamps_crossing(frames=30):
    """wrist.R (hue 135) moves right, wrist.L (hue 315) moves left; they pass within 2 px."""
    t = np.arange(frames)
    a = np.stack([100 + 2.0 * t, 120 + 0.0 * t], axis=1)
    b = np.stack([160 - 2.0 * t, 122 + 0.0 * t], axis=1)
    return a, b


def test_follows_two_lamps_through_a_crossing_by_hue():
    a, b = two_lamps_crossing()
    first = np.full(N, -1)
    first[LAMPS.index("wrist.R")], first[LAMPS.index("wrist.L")] = 0, 1
    # The candidates come in a shuffled order each frame, so order cannot carry identity.
    frames = [detection([b[k], a[k]] if k % 2 else [a[k], b[k]],
                        [315, 135] if k % 2 else [135, 315]) for k in range(len(a))]
    xy, state = run(frames, first)
    r, l = LAMPS.index("wrist.R"), LAMPS.index("wrist.L")
    assert np.abs(xy[:, r] - a).max() < 1e-9
    assert np.abs(xy[:, l] - b).max() < 1e-9
    assert (state[:, [r, l]] == MEASURED).all()


def test_lamp_not_found_is_predicted_at_constant_velocity_then_missing():
    first = np.full(N, -1)
    first[0] = 0
    path = [(100 + 3.0 * k, 50.0) for k in range(5)]
    frames = [detection([p], [0]) for p in path] + [detection([], [])] * 15
    xy, state = run(frames, first)
    assert state[5, 0] == PREDICTED
    assert xy[5, 0] == pytest.approx([115.0, 50.0])
    assert (state[5:15, 0] == PREDICTED).all()       # 0.5 s at 20 frames/s
    assert (state[15:, 0] == MISSING).all() and np.isnan(xy[15:, 0]).all()


def test_reacquires_after_a_short_hide_and_fills_the_gap():
    first = np.full(N, -1)
    first[0] = 0
    path = np.array([(100 + 1.0 * k, 50.0) for k in range(20)])
    frames = [detection([p], [0]) if not 8 <= k < 11 else detection([], [])
              for k, p in enumerate(path)]
    xy, state = run(frames, first)
    assert (state[11:, 0] == MEASURED).all()
    filled, filled_state = fill_gaps(xy, state, max_gap=5)
    assert (filled_state[8:11, 0] == INTERPOLATED).all()
    assert np.abs(filled[:, 0] - path).max() < 1e-9


def test_lone_candidate_of_the_wrong_colour_is_not_taken():
    first = np.full(N, -1)
    first[0] = 0
    frames = [detection([(100, 50)], [0]), detection([(101, 50)], [0]),
              detection([(102, 50)], [180])]
    _, state = run(frames, first)
    assert state[2, 0] == PREDICTED


def test_each_lamp_carries_the_area_of_the_blob_it_took_and_nan_while_unseen():
    a, b = LAMPS.index("wrist.R"), LAMPS.index("wrist.L")
    first = np.full(N, -1)
    first[a], first[b] = 1, 0          # the candidates come in reverse order
    hidden = range(4, 7)               # wrist.R unseen for three frames
    frames = []
    for k in range(12):
        xy, hue, area = [(160.0 - k, 122.0)], [315.0], [30.0 - k]
        if k not in hidden:
            xy, hue, area = xy + [(100.0 + k, 120.0)], hue + [135.0], area + [10.0 + k]
        frames.append(Detection(np.array(xy), np.array(area), np.array(hue),
                                np.zeros(len(xy), bool)))
    out = list(track_frames(frames, first, fps=20.0, frame_height=240, settings=Settings()))
    area = np.array([o.area for o in out])
    state = np.array([o.state for o in out])
    seen = [k for k in range(12) if k not in hidden]
    np.testing.assert_array_equal(area[seen, a], [10.0 + k for k in seen])
    np.testing.assert_array_equal(area[:, b], [30.0 - k for k in range(12)])
    assert (state[4:7, a] == PREDICTED).all() and np.isnan(area[4:7, a]).all()
    others = [i for i in range(N) if i not in (a, b)]
    assert np.isnan(area[:, others]).all()


def test_hidden_lamp_is_not_reacquired_on_a_light_that_showed_while_it_was_in_view():
    """walk_320, left view: hip.L hides for a frame as a sliver of the far elbow.R (the same
    colour) shows 18 px away, within the hip's reach of the waist. The sliver showed while the
    hip was still in view elsewhere, so the hip has an alibi for it: it stays predicted, and
    takes its own light when that shows again."""
    head, ankle = (160.0, 30.0), (170.0, 215.0)    # the body's span: the segments' reach
    waist, hip, sliver = (160.0, 110.0), (168.0, 122.0), (176.0, 106.0)
    first = np.full(N, -1)
    for k, name in enumerate(("head", "ankle.L", "waist", "hip.L")):
        first[LAMPS.index(name)] = k
    body, hues = [head, ankle, waist], [0, 270, 0]
    frames = ([detection(body + [hip], hues + [45])] * 4
              + [detection(body + [sliver], hues + [45])] * 2
              + [detection(body + [sliver, hip], hues + [45, 45])] * 3)
    xy, state = run(frames, first)
    h = LAMPS.index("hip.L")
    assert (state[4:6, h] == PREDICTED).all()
    assert (state[6:, h] == MEASURED).all() and np.abs(xy[6:, h] - hip).max() < 1e-9


def test_wrist_passing_in_front_of_the_neck_keeps_its_light():
    """twist_crf34_320, front view: a wrist passes in front of the neck, and compression smears
    its light toward the neck's colour (163 degrees: 17 from the neck's 180, 28 from the wrist's
    135, beyond the wrist's gate). Both lamps' windows hold it and their colours are adjacent,
    so the hue cannot say whose it is: where it lies says the wrist's."""
    head, ankle, neck = (160.0, 30.0), (170.0, 215.0), (161.0, 64.0)
    wrist = [(x, 66.0) for x in (212.0, 208.0, 200.0, 189.0, 177.0, 165.0, 153.0, 141.0)]
    first = np.full(N, -1)
    for k, name in enumerate(("head", "ankle.L", "neck", "wrist.R")):
        first[LAMPS.index(name)] = k
    frames = [detection([head, ankle, neck, wrist[k]], [0, 270, 180, 135]) for k in range(5)]
    frames += [detection([head, ankle, wrist[5]], [0, 270, 163])]
    frames += [detection([head, ankle, neck, wrist[k]], [0, 270, 180, 135]) for k in (6, 7)]
    xy, state = run(frames, first)
    n, w = LAMPS.index("neck"), LAMPS.index("wrist.R")
    assert (state[:, w] == MEASURED).all() and np.abs(xy[:, w] - wrist).max() < 1e-9
    assert state[5, n] == PREDICTED
    assert (state[6:, n] == MEASURED).all() and np.abs(xy[6:, n] - neck).max() < 1e-9


#: A standing body seen from the side: each lamp's row (px) at x = 160, 240 rows.
SIDE_VIEW_ROWS = {"head": 30, "neck": 55, "shoulder.R": 57, "shoulder.L": 56, "elbow.R": 85,
                  "elbow.L": 84, "wrist.R": 110, "wrist.L": 109, "waist": 95, "hip.R": 106,
                  "hip.L": 105, "knee.R": 155, "knee.L": 154, "ankle.R": 205, "ankle.L": 204}


def side_view(hidden):
    """Frame 0 of a side view with the lamps `hidden` not seen: the candidates' positions and
    palette hues, and which candidate each lamp is (-1: not seen)."""
    palette = Settings().palette
    seen = [name for name in LAMPS if name not in hidden]
    first = np.full(N, -1)
    for k, name in enumerate(seen):
        first[LAMPS.index(name)] = k
    return [(160.0, SIDE_VIEW_ROWS[name]) for name in seen], [palette[n] for n in seen], first


@pytest.mark.parametrize("shift, found", [(20.0, True), (25.0, False)])
def test_lamp_unseen_in_frame_0_starts_from_a_hue_compression_shifted(shift, found):
    """A side view's far shoulder (palette 90 degrees, never calibrated) shows after frame 0 by
    the neck; H.264 at crf 34 measures such a light up to 20 degrees off. It is taken; a hue off
    by more than NEW_LAMP_HUE_SHARE of its 27-degree gate is not."""
    xy, hues, first = side_view(hidden=[name for name in LAMPS if name.endswith(".R")])
    shoulder = (166.0, 60.0)
    frames = [detection(xy, hues)] * 3 + [detection(xy + [shoulder], hues + [90.0 - shift])] * 3
    out, state = run(frames, first)
    s = LAMPS.index("shoulder.R")
    assert (state[:3, s] == MISSING).all()
    if found:
        assert (state[3:, s] == MEASURED).all() and np.allclose(out[3:, s], shoulder)
    else:
        assert (state[3:, s] == MISSING).all()


def test_far_wrist_comes_in_by_the_neck_while_its_elbow_and_shoulder_are_hidden():
    """A side view's far arm is hidden in frame 0; its wrist shows first, by the neck, three
    segments up its chain (wrist -> elbow -> shoulder -> neck). It is taken."""
    xy, hues, first = side_view(hidden=["shoulder.R", "elbow.R", "wrist.R"])
    wrist = (172.0, 62.0)
    frames = [detection(xy, hues)] * 3 + [detection(xy + [wrist], hues + [135.0])] * 3
    out, state = run(frames, first)
    w = LAMPS.index("wrist.R")
    assert (state[:3, w] == MISSING).all()
    assert (state[3:, w] == MEASURED).all() and np.allclose(out[3:, w], wrist)
    assert (state[:, [LAMPS.index("elbow.R"), LAMPS.index("shoulder.R")]] == MISSING).all()


def test_stacked_frames_equal_the_frames_stacked_at_once_across_chunks():
    rows = [TrackedFrame(np.full((15, 2), k, float), np.full(15, k % 7, np.uint8),
                         np.full(15, k / 3), np.full(15, 2.0), np.full(15, np.nan))
            for k in range(25)]
    for chunk in (1, 4, 25, 100):
        out = stacked(iter(rows), chunk=chunk)
        for got, field in zip(out, zip(*rows)):
            want = np.array(field)
            assert got.dtype == want.dtype and got.shape == want.shape == (25,) + field[0].shape
            np.testing.assert_array_equal(got, want)


def test_a_tracked_lamp_keeps_its_light_when_its_hue_scatters_past_the_gate():
    """walk_single_natural_640, front: a small moving lamp's hue scatters by 20 degrees or more
    frame to frame (motion blur, chroma subsampling). A lamp seen the frame before keeps the
    light in its window that no other lamp claims, up to twice its hue gate off (27 degrees
    here); a light off by more (the wrong colour) is still not taken."""
    knee = LAMPS.index("knee.L")                      # palette 135: gate 27 degrees
    first = np.full(N, -1)
    first[knee] = 0
    path = [(100.0 + 2 * k, 150.0) for k in range(6)]
    hues = [135, 135, 135, 170, 135, 135]             # frame 3: 35 off, beyond the gate
    xy, state = run([detection([p], [h]) for p, h in zip(path, hues)], first)
    assert (state[:, knee] == MEASURED).all()
    assert np.abs(xy[:, knee] - path).max() < 1e-9
    hues[3] = 135 + 60                                # beyond twice the gate
    _, state = run([detection([p], [h]) for p, h in zip(path, hues)], first)
    assert state[3, knee] == PREDICTED



def test_front_trunk_lamp_lost_long_is_not_found_again_away_from_its_seen_neighbours():
    """twist_single_calib_640's front: the neck, lost behind crossed arms for longer than it is
    predicted, came back on the wrist.R light below the chest (neck-coloured enough, within the
    torso's reach of the waist) and followed it 78 px off. With rigid_trunk (the front take's)
    a trunk lamp is found again only within reach of each neighbour seen the frame before: not
    on that light, 70 px below the head, but on its own when it shows."""
    standing = {"head": (160, 30), "neck": (160, 55), "shoulder.R": (140, 60),
                "shoulder.L": (180, 60), "elbow.R": (120, 90), "elbow.L": (200, 90),
                "wrist.R": (115, 120), "wrist.L": (205, 120), "waist": (160, 110),
                "hip.R": (150, 115), "hip.L": (170, 115), "knee.R": (150, 160),
                "knee.L": (170, 160), "ankle.R": (150, 210), "ankle.L": (170, 210)}
    palette = Settings().palette
    neck = LAMPS.index("neck")
    others = [name for name in LAMPS if name != "neck"]
    stray, own = (135.0, 100.0), standing["neck"]

    def frame(extra):
        xy = [standing[name] for name in others] + [p for p, _ in extra]
        return detection(xy, [palette[name] for name in others] + [h for _, h in extra])

    frames = ([detection([standing[n] for n in LAMPS], [palette[n] for n in LAMPS])]
              + [frame([])] * 15 + [frame([(stray, 180.0)])] * 2 + [frame([(own, 180.0)])] * 2)
    first = np.arange(N)                                  # frame 0 lists the lamps in order
    tracked = {}
    for rigid in (False, True):
        out = list(track_frames(frames, first, fps=20.0, frame_height=240, settings=Settings(),
                                rigid_trunk=rigid))
        tracked[rigid] = np.array([o.xy for o in out]), np.array([o.state for o in out])
    xy, state = tracked[False]
    assert (state[16:18, neck] == MEASURED).all() and xy[17, neck] == pytest.approx(stray)
    xy, state = tracked[True]
    assert (state[16:18, neck] != MEASURED).all()
    assert (state[18:, neck] == MEASURED).all() and xy[19, neck] == pytest.approx(own)


def test_a_hidden_neck_never_takes_a_light_off_the_spine():
    """A side view tracked with the front's heights (the second pass): head (100, 40) and waist
    (100, 140) seen all along, the neck (hue 180) at (100, 62) until frame 9, then hidden until
    frame 30, when its light shows again at (102, 62). From frame 14 a far wrist's light of
    nearly its colour (172) stays at its height 45 px in front of the head-waist line (0.45 of
    their distance, body.MAX_SPINE_OFFSET 0.3): the neck never takes it (with no limit: frames
    15-29), and takes its own light again when it shows."""
    from lampcap.core.lamps import LAMP_INDEX
    from lampcap.core.tracking import body

    head, neck, waist = (LAMP_INDEX[n] for n in ("head", "neck", "waist"))
    frames = []
    for k in range(40):
        xy, hue = [(100, 40), (100, 140)], [0, 0]
        if k < 10 or k >= 30:
            xy.append((100, 62) if k < 10 else (102, 62))
            hue.append(180)
        if k >= 14:
            xy.append((145, 64))
            hue.append(172)
        frames.append(detection(xy, hue))
    first = np.full(len(LAMPS), -1)
    first[[head, waist, neck]] = 0, 1, 2
    heights = np.full((40, len(LAMPS), 3), (400.0, 6.0, 0.0))   # the others: far below
    for lamp, y in ((head, 40), (neck, 62), (waist, 140)):
        heights[:, lamp] = (y, 6.0, 1.0)
    measured, xys = {}, {}
    for limit in (body.MAX_SPINE_OFFSET, np.inf):
        with mock.patch.object(body, "MAX_SPINE_OFFSET", limit):
            out = list(track_frames(frames, first, fps=20.0, frame_height=240,
                                    settings=Settings(), heights=heights))
        measured[limit] = np.array([o.state[neck] == MEASURED for o in out])
        xys[limit] = np.array([o.xy[neck] for o in out])
    assert not measured[body.MAX_SPINE_OFFSET][14:30].any()
    assert measured[body.MAX_SPINE_OFFSET][31:].all()
    assert measured[np.inf][15:30].all() and np.allclose(xys[np.inf][15:30], (145, 64))


def test_a_head_tracked_by_the_waist_draws_no_spine():
    """body.neck_off_spine rules out, for the neck only, the candidates more than 0.3 of the
    head-waist distance off their line (here 100 px apart: 45 px off, not 20); with the head
    on a light 6 px above the waist (the hard jacks_single_calib's left, where it rejected the
    true neck 30 px above them), or the waist unknown, it rules out nothing."""
    from lampcap.core.lamps import LAMP_INDEX
    from lampcap.core.tracking.body import neck_off_spine, segment_reach

    head, neck, waist = (LAMP_INDEX[n] for n in ("head", "neck", "waist"))
    standing = np.full((N, 2), np.nan)
    standing[[head, neck, waist]] = (100, 40), (100, 62), (100, 140)
    reach = segment_reach(standing)
    candidates = np.array([(145.0, 64.0), (120.0, 64.0)])
    for points, ruled_out in ((standing, [True, False]),
                              (np.where(np.arange(N)[:, None] == head, (100, 134), standing),
                               [False, False]),
                              (np.where(np.arange(N)[:, None] == waist, np.nan, standing),
                               [False, False])):
        cost = np.zeros((N, 2))
        off = neck_off_spine(cost, candidates, points, 1e6, reach)
        assert (cost[neck] == 1e6).tolist() == ruled_out == off.tolist()   # what _untangle reads
        assert not cost[np.arange(N) != neck].any()


def test_a_light_at_the_waists_height_is_no_neck():
    """The hard circles_diff_calib_640's left view: its hidden neck took the far wrist's light
    (hue 160, between the wrist's 135 and the neck's 180) showing past the back at the waist's
    height, 22 px off the head-waist line (0.28 of their 79 px: within MAX_SPINE_OFFSET), for
    the whole held calibration pose. A light outside body.NECK_ALONG of the way from the head to
    the waist (here at 1.0, and above the head) is none of the neck's; one at 0.4 is."""
    from lampcap.core.lamps import LAMP_INDEX
    from lampcap.core.tracking.body import neck_off_spine, segment_reach

    head, neck, waist = (LAMP_INDEX[n] for n in ("head", "neck", "waist"))
    points = np.full((N, 2), np.nan)
    points[[head, neck, waist]] = (303, 48), (302, 79), (306, 127)
    candidates = np.array([(328.0, 128.0), (303.0, 80.0), (300.0, 40.0)])
    cost = np.zeros((N, 3))
    neck_off_spine(cost, candidates, points, 1e6, segment_reach(points))
    assert (cost[neck] == 1e6).tolist() == [True, False, True]
