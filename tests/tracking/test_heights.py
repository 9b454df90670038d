"""Side takes tracked with the front's heights (tracking.heights, the tracker's height prior)."""
import numpy as np

from lampcap.core.lamps import LAMP_INDEX, LAMPS, MEASURED
from lampcap.core.settings import Settings
from lampcap.core.tracking.costs import BIG, height_costs
from lampcap.core.tracking.heights import fit_height_map, height_checked, height_prior, side_times
from lampcap.core.tracking.tracker import track_frames
from lampcap.core.values import Detection

N = len(LAMPS)
SHOULDER, ELBOW, WAIST = LAMP_INDEX["shoulder.L"], LAMP_INDEX["elbow.L"], LAMP_INDEX["waist"]


def detection(xy, hue):
    xy = np.asarray(xy, float).reshape(-1, 2)
    return Detection(xy=xy, area=np.full(len(xy), 20.0), hue=np.asarray(hue, float),
                     split=np.zeros(len(xy), bool))


def raised_arm(frames=60):
    """A left side view: shoulder.L (hue 270) and waist (hue 0) still, elbow.L (hue 225) hanging
    below the shoulder, hidden behind the body from frame 10 to 29 while the arm swings up and
    forward, then seen above the shoulder: its true path (frames, 2)."""
    t = np.arange(frames)
    up = np.clip((t - 10) / 20.0, 0.0, 1.0)
    return np.stack([100 - 40 * up, 110 - 60 * up], axis=1)


def tracked(elbow, heights=None):
    frames = [detection([(100, 80), (100, 140)] + ([] if 10 <= k < 30 else [elbow[k]]),
                        [270, 0] + ([] if 10 <= k < 30 else [225])) for k in range(len(elbow))]
    first = np.full(N, -1)
    first[[SHOULDER, WAIST, ELBOW]] = 0, 1, 2
    out = list(track_frames(frames, first, fps=20.0, frame_height=240, settings=Settings(),
                            heights=heights))
    return np.array([o.xy for o in out]), np.array([o.state for o in out])


def test_a_lamp_lost_behind_the_body_is_found_again_at_the_fronts_height():
    elbow = raised_arm()
    heights = np.full((len(elbow), N, 3), np.nan)
    heights[:, ELBOW] = np.stack([elbow[:, 1] + 1.5, np.full(len(elbow), 6.0),
                                  np.ones(len(elbow))], axis=1)
    seen = np.arange(len(elbow)) >= 30
    right = {}
    for name, prior in (("alone", None), ("front", heights)):
        xy, state = tracked(elbow, prior)
        on = (np.linalg.norm(xy[:, ELBOW] - elbow, axis=1) <= 2.0) & (state[:, ELBOW] == MEASURED)
        right[name] = float(on[seen].mean())
    # Alone, the elbow comes back beyond its upper arm's reach of the shoulder as first seen:
    # not re-acquired. With the front's height it is found in its first frame back.
    assert right["alone"] < 0.1
    assert right["front"] == 1.0


def test_height_prior_recovers_the_cameras_scale_and_offset():
    rng = np.random.default_rng(3)
    frames = 120
    front = np.full((frames, N, 2), np.nan)
    base = np.linspace(40, 200, N)
    front[..., 1] = base + 10 * np.sin(np.arange(frames) / 7.0)[:, None]
    front[..., 0] = 100.0
    state = np.full((frames, N), MEASURED, np.uint8)
    side_map = np.arange(frames)
    side = front.copy()
    side[..., 1] = 0.8 * front[..., 1] + 25 + rng.normal(0, 0.5, (frames, N))
    # The first pass put the elbow on the shoulder's light in a third of the frames.
    side[:40, ELBOW] = side[:40, SHOULDER]
    prior = height_prior(front, state, side, state, side_map, "left")
    true = 0.8 * front[..., 1] + 25
    assert np.nanmax(np.abs(prior[:, ELBOW, 0] - true[:, ELBOW])) < 1.0
    assert (prior[:, ELBOW, 2] == 1).all()
    assert (prior[:, LAMP_INDEX["elbow.R"], 2] == 0).all()     # far side: claims nothing
    a, b = fit_height_map(front[..., 1], side[..., 1])
    assert abs(a - 0.8) < 0.01 and abs(b - 25) < 1.5


def test_side_times_inverts_a_monotone_sync_map():
    times = side_times(np.array([2, 2, 3, 5, 6]), 8)
    assert np.isnan(times[[0, 1, 7]]).all()
    assert times[2:7].tolist() == [0.5, 2.0, 2.5, 3.0, 4.0]


def test_a_light_goes_to_the_lamp_whose_height_it_fits():
    # An elbow's light (y 55) a hidden shoulder expected at y 78 +- 10 could take by its colour:
    # the elbow, expected at 54 +- 8, fits it, so the shoulder may not; the waist's light at 130
    # fits no other lamp and stays the waist's, only costing it more for its offset.
    det = detection([(155, 55), (164, 130)], [243, 350])
    height = np.full((N, 3), np.nan)
    height[SHOULDER], height[ELBOW], height[WAIST] = (78, 10, 1), (54, 8, 1), (120, 8, 1)
    hue_ok = np.zeros((N, 2), bool)
    hue_ok[[SHOULDER, ELBOW], 0] = True
    hue_ok[WAIST, 1] = True
    cost = np.full((N, 2), BIG)
    tier = np.zeros((N, 2), np.int8)
    cost[[SHOULDER, ELBOW, WAIST], [0, 0, 1]] = 0.5
    tier[[SHOULDER, ELBOW, WAIST], [0, 0, 1]] = 1
    height_costs(det, height, hue_ok, cost, tier)
    assert tier[SHOULDER, 0] == 0 and cost[SHOULDER, 0] == BIG
    assert tier[ELBOW, 0] == 1 and cost[ELBOW, 0] == 0.5 + 0.25 * (1 / 8) ** 2
    assert tier[WAIST, 1] == 1 and cost[WAIST, 1] == 0.5 + 0.25 * 1.0


def test_a_far_side_lamp_takes_no_light_far_off_its_height():
    # The far elbow.R and the near hip.L share a hue: the hip's light (y 104) goes to the hip
    # when the elbow is expected 44 px higher, but stays the elbow's option at 2 tolerances.
    # With no hip lamp to want it, the light is still none of the elbow's 44 px off.
    far_elbow, hip = LAMP_INDEX["elbow.R"], LAMP_INDEX["hip.L"]
    det = detection([(160, 104)], [40])
    hue_ok = np.zeros((N, 1), bool)
    hue_ok[[far_elbow, hip], 0] = True
    for expected, hip_there, taken in ((60, True, False), (88, True, True), (60, False, False),
                                       (88, False, True)):
        height = np.full((N, 3), np.nan)
        height[far_elbow] = (expected, 8, 0)
        if hip_there:
            height[hip] = (104, 10, 1)
        cost = np.full((N, 1), BIG)
        tier = np.zeros((N, 1), np.int8)
        cost[[far_elbow, hip], 0] = 0.5
        tier[[far_elbow, hip], 0] = 1
        height_costs(det, height, hue_ok, cost, tier)
        assert (tier[far_elbow, 0] == 1) == taken
        assert tier[hip, 0] == 1


def test_a_lamp_whose_light_merged_with_a_neighbours_is_taken_at_the_fronts_height():
    """A left side view: the neck (hue 180) still at y 60, shoulder.L (270), elbow.L (225) and
    the waist (0) still elsewhere. In frame 10 the neck is hidden; from frame 11 the elbow's
    light passes in front of it and their merged light shows hue 218, beyond the neck's gate.
    Alone, the neck stays lost (a lamp keeps a light past its gate only when seen the frame
    before: costs._held_by_position); with the front's height it is taken again in its window
    at once, and then kept."""
    neck = LAMP_INDEX["neck"]
    frames = []
    for k in range(20):
        others = [[(104, 80), (96, 112), (100, 140)], [270, 225, 0]]
        if k == 10:
            frames.append(detection(*others))
        else:
            frames.append(detection([(100, 60)] + others[0],
                                    [180.0 if k < 10 else 218.0] + others[1]))
    first = np.full(N, -1)
    first[[neck, SHOULDER, ELBOW, WAIST]] = 0, 1, 2, 3
    heights = np.full((20, N, 3), (400.0, 6.0, 0.0))    # the lamps not in view: far below
    for lamp, y in ((neck, 60), (SHOULDER, 80), (ELBOW, 112), (WAIST, 140)):
        heights[:, lamp] = (y, 6.0, 1.0)
    measured = {}
    for name, prior in (("alone", None), ("front", heights)):
        out = list(track_frames(frames, first, fps=20.0, frame_height=240, settings=Settings(),
                                heights=prior))
        measured[name] = np.array([o.state[neck] == MEASURED for o in out])
    assert measured["alone"][:10].all() and not measured["alone"][10:].any()
    assert measured["front"][11:].all() and not measured["front"][10]


def test_the_opening_leaves_a_lamp_on_a_neighbours_light_unidentified():
    """A left side view's opening (the hard set's jacks_single_calib_320): the hidden shoulder.L
    (270) identified on the elbow's light at y 83, hue 236, 17 px below where the front puts
    the shoulder (66 +- 11); the elbow, of a colour 11 degrees off that light, is expected at
    79 +- 12. Only the shoulder is left unidentified. A neck expected at the light of a
    shoulder 7 px off its height (circles_diff_calib_640) is no reason: its colour is 90
    degrees off; nor is a lamp that claims nothing by its height, on its light off it."""
    palette = np.array([Settings().palette[name] for name in LAMPS])
    neck, far_wrist = LAMP_INDEX["neck"], LAMP_INDEX["wrist.R"]
    det = detection([(170, 83), (168, 78), (160, 67), (150, 120)], [236, 219, 163, 140])
    chosen = np.full(N, -1)
    chosen[[SHOULDER, ELBOW, neck, far_wrist]] = 0, 1, 2, 3
    height = np.full((N, 3), np.nan)
    height[SHOULDER], height[ELBOW], height[neck] = (66, 11, 1), (79, 12, 1), (66, 11, 1)
    height[far_wrist] = (90, 8, 0)
    out = height_checked(chosen, det, height, palette)
    assert out[SHOULDER] == -1
    assert (out[[ELBOW, neck, far_wrist]] == [1, 2, 3]).all()
    # The same shoulder 7 px off, with only the neck (hue 180) expected there: kept.
    height[ELBOW] = np.nan
    height[SHOULDER], height[neck] = (90, 5, 1), (85, 5, 1)
    det = detection([(313, 83), (168, 78), (312, 60), (150, 120)], [271, 219, 171, 140])
    assert (height_checked(chosen, det, height, palette) == chosen).all()


def test_a_lamp_never_found_takes_the_light_at_its_height_no_colour_fits():
    """A left side view (the hard set's jacks_single_calib_320): the shoulder.L (palette 270)
    is never identified, its light reading hue 310 beside the neck. With the front's height
    it takes that light, no lamp's colour fitting it there, learns its hue and keeps it; not
    where the wrist.L, whose colour (315) fits the light, is expected at that height too."""
    neck, wrist, head, ankle = (LAMP_INDEX[n] for n in ("neck", "wrist.L", "head", "ankle.R"))
    frames = [detection([(100, 60), (104, 80 + k % 3), (96, 112), (100, 140), (100, 40),
                         (100, 220)], [180, 310 - 2 * (k % 3), 225, 0, 0, 90]) for k in range(20)]
    first = np.full(N, -1)
    first[[neck, ELBOW, WAIST, head, ankle]] = 0, 2, 3, 4, 5
    heights = np.full((20, N, 3), (400.0, 6.0, 0.0))    # the lamps not in view: far below
    for lamp, y in ((neck, 60), (SHOULDER, 80), (ELBOW, 112), (WAIST, 140), (head, 40)):
        heights[:, lamp] = (y, 6.0, 1.0)
    owned = heights.copy()
    owned[:, wrist] = (82, 6.0, 1.0)
    measured = {}
    for name, prior in (("alone", None), ("front", heights), ("owned", owned)):
        out = list(track_frames(frames, first, fps=20.0, frame_height=240, settings=Settings(),
                                heights=prior))
        measured[name] = np.array([o.state[SHOULDER] == MEASURED for o in out])
        if name == "front":
            assert np.allclose([o.xy[SHOULDER] for o in out[1:]],
                               [(104, 80 + k % 3) for k in range(1, 20)])
    assert not measured["alone"].any() and not measured["owned"].any()
    assert measured["front"][1:].all()
