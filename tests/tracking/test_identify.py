"""First-frame identification (paper 3.6) by colour and position together."""
import numpy as np
import pytest

from lampcap.core.errors import LampsNotFoundError
from lampcap.core.tracking.identify import (calibrated_hues, identify_first_frame, identify_lamps,
                                             without_slivers)
from lampcap.core.lamps import DEFAULT_PALETTE, EXPECTED_VISIBLE, LAMP_INDEX, LAMPS
from lampcap.core.settings import Settings
from lampcap.core.values import Detection

#: A standing subject seen from the front, arms hanging (image pixels, 320x240).
STANDING_FRONT = {
    "head": (160, 25), "neck": (160, 50), "shoulder.R": (140, 55), "shoulder.L": (180, 55),
    "elbow.R": (133, 90), "elbow.L": (187, 90), "wrist.R": (130, 120), "wrist.L": (190, 120),
    "waist": (160, 110), "hip.R": (150, 125), "hip.L": (170, 125), "knee.R": (148, 170),
    "knee.L": (172, 170), "ankle.R": (147, 215), "ankle.L": (173, 215),
}
#: The same subject in a T-pose.
T_POSE = {**STANDING_FRONT, "elbow.R": (110, 55), "elbow.L": (210, 55), "wrist.R": (82, 56),
          "wrist.L": (238, 56)}
#: Seen from the right side (facing image right): the centre line and the right side.
STANDING_RIGHT = {"head": (160, 25), "neck": (158, 50), "shoulder.R": (158, 56),
                  "elbow.R": (157, 90), "wrist.R": (160, 120), "waist": (162, 110),
                  "hip.R": (159, 125), "knee.R": (161, 170), "ankle.R": (156, 215)}


def make_detection(pose, order, hue_noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    names = [n for n in order if n in pose]
    xy = np.array([pose[n] for n in names], float)
    hue = (np.array([DEFAULT_PALETTE[n] for n in names])
           + rng.uniform(-hue_noise, hue_noise, len(names)))
    return names, Detection(xy=xy, area=np.full(len(xy), 20.0), hue=hue % 360,
                            split=np.zeros(len(xy), bool))


@pytest.mark.parametrize("pose", [STANDING_FRONT, T_POSE], ids=["arms-down", "t-pose"])
def test_front_identity_with_same_hue_lamps(pose):
    """Eight hues for 15 lamps: position must tell head from waist, elbow.R from hip.L, ..."""
    order = list(reversed(LAMPS))
    names, det = make_detection(pose, order, hue_noise=12.0)
    chosen = identify_first_frame(det, "front", Settings())
    assert [names[j] for j in chosen] == list(LAMPS)


def test_side_view_identifies_centre_and_near_side():
    names, det = make_detection(STANDING_RIGHT, sorted(STANDING_RIGHT), hue_noise=10.0, seed=3)
    chosen = identify_first_frame(det, "right", Settings())
    for lamp in EXPECTED_VISIBLE["right"]:
        assert names[chosen[LAMPS.index(lamp)]] == lamp


def test_missing_lamps_are_named():
    pose = {k: v for k, v in STANDING_FRONT.items() if k not in ("wrist.L", "ankle.R")}
    _, det = make_detection(pose, LAMPS)
    with pytest.raises(LampsNotFoundError,
                       match=r"found 13 of 15 lamps in frame 0; missing: wrist.L, ankle.R"):
        identify_first_frame(det, "front", Settings(), source="front.mp4")


def test_no_lamps_at_all():
    det = Detection(xy=np.zeros((0, 2)), area=np.zeros(0), hue=np.zeros(0), split=np.zeros(0, bool))
    with pytest.raises(LampsNotFoundError, match="found no lamps"):
        identify_first_frame(det, "front", Settings(), source="black.mp4")


def test_user_palette_is_used():
    palette = {n: (h + 100.0) % 360 for n, h in DEFAULT_PALETTE.items()}
    names = list(LAMPS)
    xy = np.array([STANDING_FRONT[n] for n in names], float)
    det = Detection(xy=xy, area=np.full(15, 20.0), hue=np.array([palette[n] for n in names]),
                    split=np.zeros(15, bool))
    chosen = identify_first_frame(det, "front", Settings(palette=palette))
    assert list(chosen) == list(range(15))


def _with(pose, extra: dict[str, tuple[tuple[float, float], float]]):
    """make_detection of pose (in LAMPS order) with extra candidates: label -> (xy, hue)."""
    names, det = make_detection(pose, LAMPS)
    xy = np.vstack([det.xy, [p for p, _ in extra.values()]])
    hue = np.concatenate([det.hue, [h for _, h in extra.values()]])
    names += list(extra)
    return names, Detection(xy=xy, area=np.full(len(xy), 20.0), hue=hue,
                            split=np.zeros(len(xy), bool))


def _identified(names, chosen):
    return {lamp: (names[j] if j >= 0 else None) for lamp, j in zip(LAMPS, chosen)}


def test_a_head_below_the_neck_is_rejected_for_the_next_best():
    """The head hidden, a scrap of reddish light just below the neck (25 degrees off the head's
    hue, 12 px below the neck, the top): a worse fit for the head than the neck is for the
    neck; the head is left unidentified, not put below the neck."""
    pose = {k: v for k, v in STANDING_FRONT.items() if k != "head"}
    names, det = _with(pose, {"scrap": ((160, 62), 25.0)})
    found = _identified(names, identify_lamps(det, "front", Settings()))
    assert found["head"] is None
    assert all(found[n] == n for n in pose)


def test_a_wrist_beyond_its_arms_reach_of_its_shoulder_is_rejected():
    """elbow.L and wrist.L hidden, a light of the wrist's colour 154 px from shoulder.L: more
    than twice the arm's typical 0.36 of the body's 190 px; no elbow to measure it from."""
    pose = {k: v for k, v in STANDING_FRONT.items() if k not in ("elbow.L", "wrist.L")}
    names, det = _with(pose, {"lamp post": ((315, 130), DEFAULT_PALETTE["wrist.L"])})
    found = _identified(names, identify_lamps(det, "front", Settings()))
    assert found["wrist.L"] is None
    assert all(found[n] == n for n in pose)
    names, det = _with(pose, {"wrist.L": ((290, 130), DEFAULT_PALETTE["wrist.L"])})
    assert _identified(names, identify_lamps(det, "front", Settings()))["wrist.L"] == "wrist.L"


def test_a_light_far_from_a_lamps_hue_is_not_that_lamp():
    """wrist.L hidden, a light where it would be but 65 or 45 degrees off its hue (MAX_COST,
    MAX_HUE_OFF); 35 degrees off, it is the wrist."""
    pose = {k: v for k, v in STANDING_FRONT.items() if k != "wrist.L"}
    for off, expected in ((65.0, None), (45.0, None), (35.0, "wrist.L")):
        names, det = _with(pose, {"wrist.L": ((190, 120), DEFAULT_PALETTE["wrist.L"] + off)})
        assert _identified(names, identify_lamps(det, "front", Settings()))["wrist.L"] == expected


def test_an_ankle_above_its_knee_is_rejected():
    """A right side view, ankle.R lost in its glow on the floor (too large a blob to be a lamp:
    left out) while the far ankle shows, and a sliver of light 10 px above the knee in a hue 25
    degrees off the ankle's. The ankle is left unidentified, not put above its knee."""
    pose = {k: v for k, v in STANDING_RIGHT.items() if k != "ankle.R"}
    pose["ankle.L"] = (166, 214)
    sliver = {"sliver": ((150, 160), DEFAULT_PALETTE["ankle.R"] - 25.0)}
    names, det = _with(pose, sliver)
    found = _identified(names, identify_lamps(det, "right", Settings()))
    assert found["ankle.R"] is None
    assert all(found[n] == n for n in pose)
    sliver = {"sliver": ((150, 205), DEFAULT_PALETTE["ankle.R"] - 25.0)}    # below the knee
    names, det = _with(pose, sliver)
    assert _identified(names, identify_lamps(det, "right", Settings()))["ankle.R"] == "sliver"


def test_a_side_takes_waist_is_not_identified_on_a_far_wrists_sliver():
    """Right view, the waist hidden: a 9 px sliver where it would be, of hue 334 (between the
    waist's 0 and the far wrist.L's 315), among ~50 px lamps, is identified as the waist by
    colour and height but then left out (without_slivers); the waist's own light partly hidden
    (hue 350) or a whole lamp of hue 334 is the waist, and the front is left as it is."""
    names = sorted(STANDING_RIGHT)
    xy = np.array([STANDING_RIGHT[n] for n in names], float)
    hue = np.array([DEFAULT_PALETTE[n] for n in names])
    waist = names.index("waist")
    settings = Settings()
    for area, waist_hue, view, kept in ((9.0, 334.0, "right", False),
                                        (28.0, 337.0, "right", False),
                                        (15.0, 350.0, "right", True),
                                        (50.0, 334.0, "right", True),
                                        (9.0, 334.0, "front", True)):
        areas = np.full(len(xy), 50.0)
        areas[waist] = area
        hues = np.where(np.arange(len(xy)) == waist, waist_hue, hue)
        det = Detection(xy=xy, area=areas, hue=hues, split=np.zeros(len(xy), bool))
        chosen = identify_lamps(det, "right", settings)
        assert chosen[LAMP_INDEX["waist"]] == waist
        out = without_slivers(det, chosen, view, settings.palette)
        assert (out[LAMP_INDEX["waist"]] == waist) == kept
        others = np.arange(len(LAMPS)) != LAMP_INDEX["waist"]
        assert (out[others] == chosen[others]).all()


def test_a_lamp_identified_on_a_split_sliver_keeps_its_palette_hue():
    """A lamp whose light is hidden may be identified on a sliver split off a neighbour's blob
    (jacks2_640's left shoulder.L: 23 px of the wrist's blob at 282 degrees, the lamps there
    50-80 px); that sliver's hue is no calibration. A lamp-sized split piece (the neck and the
    near shoulder merged in a side view) still gives its lamp the hue it measured."""
    names = ["head", "neck", "shoulder.L", "wrist.L", "waist"]
    det = Detection(xy=np.zeros((5, 2)), area=np.array([79.0, 52.0, 23.0, 57.0, 49.0]),
                    hue=np.array([357.0, 179.0, 282.0, 309.0, 351.0]),
                    split=np.array([False, True, True, True, False]))
    chosen = np.full(len(LAMPS), -1)
    chosen[[LAMP_INDEX[n] for n in names]] = np.arange(5)
    hues = calibrated_hues(det, chosen, DEFAULT_PALETTE)
    assert hues[LAMP_INDEX["shoulder.L"]] == DEFAULT_PALETTE["shoulder.L"]
    assert hues[LAMP_INDEX["neck"]] == 179.0 and hues[LAMP_INDEX["wrist.L"]] == 309.0
    assert hues[LAMP_INDEX["head"]] == 357.0
    assert hues[LAMP_INDEX["elbow.L"]] == DEFAULT_PALETTE["elbow.L"]
