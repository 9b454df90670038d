"""A front shoulder or hip never seen, placed as its partner's mirror image."""
import numpy as np
import pytest

from lampcap.core.lamps import INTERPOLATED, LAMP_INDEX, LAMPS, MEASURED, MISSING
from lampcap.core.tracking.mirror import MIRRORED_CONFIDENCE, mirror_unseen


def test_a_hip_never_seen_is_its_partners_mirror_image_about_the_spine():
    """walk_single_natural_640, front: hip.R shows in no frame. The body leans 45 degrees in
    frame 1: the mirror is taken across the neck-waist line, not the image's vertical."""
    frames = 3
    xy = np.full((frames, len(LAMPS), 2), np.nan)
    state = np.full((frames, len(LAMPS)), MISSING, np.uint8)
    confidence = np.zeros((frames, len(LAMPS)))
    neck, waist, hip_l, hip_r = (LAMP_INDEX[n] for n in ("neck", "waist", "hip.L", "hip.R"))
    xy[0, [neck, waist, hip_l]] = (100, 50), (100, 100), (110, 108)
    xy[1, [neck, waist, hip_l]] = (50, 50), (100, 100), (110, 100)   # neck up-left at 45 deg
    xy[2, [neck, waist]] = (100, 50), (100, 100)                     # hip.L unseen
    state[:, [neck, waist]] = MEASURED
    state[:2, hip_l] = MEASURED
    out_xy, out_state, out_conf, placed = mirror_unseen(xy, state, confidence,
                                                        ["hip.R", "wrist.L"])
    assert placed == ["hip.R"]                                        # a wrist is no trunk lamp
    assert out_xy[0, hip_r] == pytest.approx([90.0, 108.0])
    assert out_xy[1, hip_r] == pytest.approx([100.0, 110.0])         # across the leaning spine
    assert np.isnan(out_xy[2, hip_r]).all() and out_state[2, hip_r] == MISSING
    assert (out_state[:2, hip_r] == INTERPOLATED).all()
    assert (out_conf[:2, hip_r] == MIRRORED_CONFIDENCE).all()
    assert np.isnan(xy[:, hip_r]).all()                               # copies
