"""What the lamps' colours tell the tracker."""
import numpy as np
import pytest

from lampcap.core.lamps import DEFAULT_PALETTE, LAMP_INDEX, LAMPS
from lampcap.core.tracking.colours import adjacent_hues, steady_hues
from lampcap.core.values import Detection


def test_adjacent_colours_have_no_third_lamp_colour_between_them():
    adjacent = adjacent_hues(np.array([DEFAULT_PALETTE[name] for name in LAMPS]))
    pair = lambda a, b: adjacent[LAMPS.index(a), LAMPS.index(b)]  # noqa: E731
    assert pair("neck", "wrist.R") and pair("wrist.R", "neck")      # 180 and 135
    assert not pair("head", "shoulder.R")     # 0 and 90: elbow.R's 45 lies between
    assert not pair("head", "waist")          # the same colour
    assert not pair("neck", "shoulder.L")     # 180 and 270: elbow.L's 225 between
    # 8 colours 45 degrees apart, two lamps each but the neck's: each lamp is adjacent to the
    # lamps of its two neighbouring colours, 28 pairs both ways.
    assert adjacent.sum() == 2 * 28



def _candidates(hues, split=False):
    return Detection(xy=np.zeros((len(hues), 2)), area=np.full(len(hues), 20.0),
                     hue=np.array(hues, float), split=np.full(len(hues), split))


def test_a_lamps_hue_is_its_median_over_the_frames_that_identify_it_steadily():
    """walk_single_natural_640, front: knee.L measured 165 degrees in the frame identification
    started from, about 145 as a rule. Its hue is the median over the opening's steady hints
    (a split centroid's counts, its piece's hue is the lamp's; a frame without hints does not);
    a lamp hinted in fewer than
    three frames, or not identified where identification starts, keeps its own."""
    knee, wrist, ankle = LAMP_INDEX["knee.L"], LAMP_INDEX["wrist.R"], LAMP_INDEX["ankle.R"]
    knee_hues = [165.0, 143.0, 147.0, 144.0, 150.0, 146.0]
    detections = [_candidates([h, 140.0], split=(k == 3)) for k, h in enumerate(knee_hues)]
    hints = []
    for k in range(len(detections)):
        hint = np.full(len(LAMPS), -1)
        hint[knee], hint[ankle] = 0, 0 if k == 4 else -1
        if k < 2:
            hint[wrist] = 1
        hints.append(hint)
    detections.append(_candidates([]))
    hints.append(None)
    chosen = np.full(len(LAMPS), -1)
    chosen[knee], chosen[wrist] = 0, 1
    hues = np.full(len(LAMPS), 10.0)
    hues[knee], hues[wrist], hues[ankle] = 165.0, 140.0, 90.0
    out = steady_hues(hues, detections, hints, chosen)
    assert out[knee] == pytest.approx(146.5)   # 143 144 (split) 146 147 150 165
    assert out[wrist] == 140.0                 # hinted in two frames: its own
    assert out[ankle] == 90.0                  # not identified where identification started
    assert hues[knee] == 165.0                 # a copy


def test_a_hue_median_wraps_around_red():
    head = LAMP_INDEX["head"]
    detections = [_candidates([h]) for h in (355.0, 3.0, 5.0)]
    hints = [np.where(np.arange(len(LAMPS)) == head, 0, -1)] * 3
    chosen = np.where(np.arange(len(LAMPS)) == head, 0, -1)
    out = steady_hues(np.full(len(LAMPS), 355.0), detections, hints, chosen)
    assert out[head] == pytest.approx(3.0)


def test_frames_far_off_the_palette_hue_do_not_set_a_lamps_hue():
    """jacks_single_calib_320, right: shoulder.R (palette 90) half hidden by the neck lamp (180)
    in the calibration pose reads 116-127 in 5 of its 18 hinted frames, 71-115 in the others;
    with the palette its hue is the median of those within PALETTE_SLACK (25) of 90, not 110.
    A lamp whose every frame reads far off its palette (white balance) keeps the median of all."""
    shoulder, ankle = LAMP_INDEX["shoulder.R"], LAMP_INDEX["ankle.R"]
    read = [72, 71, 72, 87, 89, 94, 127, 117, 116, 115, 120, 113, 113, 115, 108, 117, 77, 78]
    detections = [_candidates([h, 125.0 + k % 3]) for k, h in enumerate(read)]
    hint = np.full(len(LAMPS), -1)
    hint[shoulder], hint[ankle] = 0, 1
    hints = [hint] * len(read)
    palette = np.array([DEFAULT_PALETTE[name] for name in LAMPS])
    start = np.full(len(LAMPS), 10.0)
    start[shoulder], start[ankle] = 78.0, 126.0
    assert steady_hues(start, detections, hints, hint)[shoulder] == pytest.approx(110.5)
    out = steady_hues(start, detections, hints, hint, palette)
    assert out[shoulder] == pytest.approx(89.0)  # the median of the 13 within 25 of 90
    assert out[ankle] == pytest.approx(126.0)    # all 125-127, 35 off its 90: all count
