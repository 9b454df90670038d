"""Track scores against truth: swaps, and lamps too close to tell apart."""
import numpy as np

from lampcap.core.lamps import MEASURED, PREDICTED
from lampcap.core.metrics import doubt_scores, track_scores

RADIUS = 2.0


def _crossing(gap_at_crossing: float, frames: int = 9):
    """Two of 15 lamps (0 and 1) moving past each other along x, gap_at_crossing px apart in y
    at frame 4; the other lamps far away and still. Returns (true xy (F, 15, 2), visible)."""
    true = np.zeros((frames, 15, 2))
    true[:, :, 1] = 100.0 + 20.0 * np.arange(15)
    t = np.arange(frames) - frames // 2
    true[:, 0, 0], true[:, 1, 0] = 50.0 + 3.0 * t, 50.0 - 3.0 * t
    true[:, 1, 1] = true[:, 0, 1] + gap_at_crossing
    return true, np.ones((frames, 15), bool)


def _traded(true: np.ndarray, frames) -> np.ndarray:
    xy = true.copy()
    xy[frames, 0], xy[frames, 1] = true[frames, 1], true[frames, 0]
    return xy


def test_lamps_trading_places_count_two_swaps_once():
    true, visible = _crossing(10.0)
    xy = _traded(true, slice(5, None))           # after crossing, each follows the other
    s = track_scores(xy, np.full((9, 15), MEASURED), true, visible, RADIUS)
    assert (s.swaps, s.coincident) == (2, 0)


def test_lamps_within_the_tolerance_of_each_other_are_coincident_not_swapped():
    true, visible = _crossing(0.0)               # at frame 4 the two centres are one spot
    xy = true.copy()
    xy[4, 0] = xy[4, 1] = true[4, 0] + 0.3       # one blob; both report it
    visible[4, 1] = False                        # lamp 1 hidden behind lamp 0
    state = np.full((9, 15), MEASURED)
    s = track_scores(xy, state, true, visible, RADIUS)
    assert (s.swaps, s.coincident) == (0, 1)     # lamp 1 measured on lamp 0, at its own spot
    state[4, 1] = PREDICTED
    assert track_scores(xy, state, true, visible, RADIUS).coincident == 0


def test_a_lamp_still_on_the_other_once_they_are_apart_is_a_swap():
    true, visible = _crossing(0.5)
    xy = _traded(true, slice(4, None))           # traded at the crossing, and never back
    s = track_scores(xy, np.full((9, 15), MEASURED), true, visible, RADIUS)
    assert (s.swaps, s.coincident) == (2, 0)     # one spot at frame 4, but traded after it


def test_a_lamp_on_the_other_while_they_part_meet_and_part_again_is_one_swap():
    true, visible = _crossing(0.5, frames=13)
    true[7:, 1, 0] = true[6, 1, 0]               # lamp 1 stops; lamp 0 passes it again
    true[8:, 0, 0] = true[6, 1, 0] - 3.0 * (np.arange(8, 13) - 7)
    true[7, 0, 0] = true[6, 1, 0]                # frame 7: together again
    xy = true.copy()
    xy[3:10, 0] = true[3:10, 1]                  # lamp 0 measured on lamp 1 throughout
    s = track_scores(xy, np.full((13, 15), MEASURED), true, visible, RADIUS)
    assert (s.swaps, s.coincident) == (1, 0)


def test_doubt_scores_count_the_wrong_lamp_frames_a_doubt_covers():
    """Lamps 0 and 1 trade places from frame 5 on (8 wrong lamp-frames); a doubt over lamp 0's
    frames 3-8 catches its 4 and flags 2 right ones; lamp 2, not counted, is left out."""
    true, visible = _crossing(10.0)
    xy = _traded(true, slice(5, None))
    doubtful = np.zeros((9, 15), bool)
    doubtful[3:, 0] = doubtful[:, 2] = True
    lamps = np.arange(15) != 2
    s = doubt_scores(xy, np.full((9, 15), MEASURED), true, visible, RADIUS, doubtful, lamps)
    assert (s.reported, s.wrong, s.flagged, s.caught) == (14 * 9, 8, 6, 4)
    assert s.precision == 4 / 6 and s.recall == 0.5
    assert (s + s).caught == 8
