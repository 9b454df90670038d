"""The pinhole views the fused mode reads depth through."""
import numpy as np
from front_view import turning_body

from lampcap.core.lamps import LAMP_INDEX
from lampcap.core.reconstruct import perspective
from lampcap.core.synth.camera import project, standard_rig


def test_a_side_take_that_shows_no_ankle_is_placed_from_its_knees_or_hips():
    """A side take whose ankles are hidden (or out of its frame) at the base frame is still
    placed, from the head-to-knees span, else the head-to-hips span: 2.74 and 2.68 m away
    against 2.91 with the ankles, the camera 0.89 and 0.91 m high against 0.84 (this body's
    knees and hips sit a little lower in its span, 0.73 and 0.45, than the mocap bodies'
    sync.SCALE_FRACTION takes). Before, its distance was NaN and the take gave no depth at
    all (the hard set's circles_diff_calib_640 and circles_single_natural_1080)."""
    camera = standard_rig(320, 240)["left"]
    xy, _ = project(camera, turning_body([0.0]))
    full = perspective.fit_view(xy[0], 320, 240, 40.0, 1.65)
    for gone in (("ankle.R", "ankle.L"), ("ankle.R", "ankle.L", "knee.R", "knee.L")):
        at = xy[0].copy()
        at[[LAMP_INDEX[n] for n in gone]] = np.nan
        view = perspective.fit_view(at, 320, 240, 40.0, 1.65)
        assert abs(view.distance / full.distance - 1) < 0.1
        assert abs(view.camera_z - full.camera_z) < 0.1
