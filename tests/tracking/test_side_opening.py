"""A side take tracked again starts where the front's heights bear its identification out."""
import numpy as np

from lampcap.core.lamps import EXPECTED_VISIBLE, LAMP_INDEX, LAMPS
from lampcap.core.tracking.opening import Opening
from lampcap.core.tracking.side_opening import height_fit, height_opening
from lampcap.core.values import Detection

N = len(LAMPS)
PALETTE = np.array([{"head": 0.0, "neck": 180.0, "shoulder.L": 270.0, "elbow.L": 225.0,
                     "wrist.L": 315.0, "waist": 0.0, "hip.L": 45.0, "knee.L": 135.0,
                     "ankle.L": 270.0}.get(name, 90.0) for name in LAMPS])
#: A left side view standing still: each expected lamp's light (x, y); the shoulder is hidden
#: behind the hanging arm.
STANDING = {"head": (100, 40), "neck": (102, 62), "elbow.L": (104, 100), "wrist.L": (104, 128),
            "waist": (100, 120), "hip.L": (100, 134), "knee.L": (102, 175), "ankle.L": (100, 215)}


def frame(lights: dict[str, tuple[float, float]]):
    """A detection of these lamps' lights (in their palette hues) and the identification that
    names each its lamp."""
    names = list(lights)
    det = Detection(xy=np.array([lights[n] for n in names], float),
                    area=np.full(len(names), 30.0),
                    hue=np.array([PALETTE[LAMP_INDEX[n]] for n in names]),
                    split=np.zeros(len(names), bool))
    chosen = np.full(N, -1)
    chosen[[LAMP_INDEX[n] for n in names]] = np.arange(len(names))
    return det, chosen


def test_a_swinging_arm_named_off_its_heights_does_not_start_the_take():
    """Frames 0-2 hold the standing pose: every lamp a left view expects but the shoulder, each at
    the height the front gives it (tolerance 4 px). Frame 3, the arm swinging up past the trunk,
    names all eight, but its shoulder.L on the elbow's light 20 px above the shoulder's height
    and its elbow.L on a light 30 px above the elbow's: the take starts from frame 0, its
    identification as it was (the shoulder found later by the tracker)."""
    still = [frame(STANDING) for _ in range(3)]
    swing = dict(STANDING, **{"shoulder.L": (106, 60), "elbow.L": (104, 70),
                              "wrist.L": (110, 40)})
    moving = frame(swing)
    heights = np.full((4, N, 3), np.nan)
    for k in range(4):
        for name, (_, y) in STANDING.items():
            heights[k, LAMP_INDEX[name]] = (y, 4.0, 1.0)
        heights[k, LAMP_INDEX["shoulder.L"]] = (80.0, 4.0, 1.0)
    heights[3, LAMP_INDEX["wrist.L"]] = (40.0, 12.0, 1.0)   # moving: a wider tolerance
    detections = tuple(d for d, _ in still) + (moving[0],)
    hints = tuple(c for _, c in still) + (moving[1],)
    opening = Opening(frame=3, chosen=moving[1], threshold=100, detections=detections,
                      hints=hints)
    fit = height_fit(moving[1], moving[0], heights[3])
    assert [LAMPS[i] for i in np.flatnonzero((moving[1] >= 0) & (fit < 0))] == ["shoulder.L",
                                                                              "elbow.L"]
    out = height_opening(opening, heights, "left", PALETTE)
    assert out.frame == 0
    assert (out.chosen == still[0][1]).all()
    assert [n for n in EXPECTED_VISIBLE["left"] if out.chosen[LAMP_INDEX[n]] < 0] == ["shoulder.L"]


def test_the_first_pass_frame_is_kept_where_the_heights_bear_it_out():
    """The same opening with frame 3's lamps where the front says they are: it shows the most
    lamps that fit, and the take starts there, as in the first pass."""
    still = [frame(STANDING) for _ in range(3)]
    moving = frame(dict(STANDING, **{"shoulder.L": (106, 80)}))
    heights = np.full((4, N, 3), np.nan)
    for k in range(4):
        for name, (_, y) in STANDING.items():
            heights[k, LAMP_INDEX[name]] = (y, 4.0, 1.0)
        heights[k, LAMP_INDEX["shoulder.L"]] = (80.0, 4.0, 1.0)
    opening = Opening(frame=3, chosen=moving[1], threshold=100,
                      detections=tuple(d for d, _ in still) + (moving[0],),
                      hints=tuple(c for _, c in still) + (moving[1],))
    out = height_opening(opening, heights, "left", PALETTE)
    assert out.frame == 3 and (out.chosen == moving[1]).all()
