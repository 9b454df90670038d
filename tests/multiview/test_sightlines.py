"""A camera's miss as evidence: where a camera would see a lamp past the body (sightlines.visible),
and the one-ray root it picks (rays.fill_single_view)."""
import numpy as np

from lampcap.core.lamps import LAMP_INDEX, LAMPS
from lampcap.core.multiview.calibrate import Cam, look_rotation
from lampcap.core.multiview.sightlines import visible
from lampcap.core.multiview.rays import fill_single_view

#: A standing body facing -Y (metres; +X its left, Z up), its torso 0.33 m (waist to neck).
POSE = {"head": (0, 0, 1.62), "neck": (0, 0, 1.45), "shoulder.R": (-0.19, 0, 1.42),
        "shoulder.L": (0.19, 0, 1.42), "elbow.R": (-0.22, 0, 1.12), "elbow.L": (0.22, 0, 1.12),
        "wrist.R": (-0.24, 0, 0.88), "wrist.L": (0.24, 0, 0.88), "waist": (0, 0, 1.12),
        "hip.R": (-0.1, 0, 0.95), "hip.L": (0.1, 0, 0.95), "knee.R": (-0.11, 0, 0.52),
        "knee.L": (0.11, 0, 0.52), "ankle.R": (-0.12, 0, 0.1), "ankle.L": (0.12, 0, 0.1)}
BODY = np.array([POSE[name] for name in LAMPS], float)


def _looking_at(position, target=(0.0, 0.0, 1.0), f=400.0) -> Cam:
    """A 640x480 camera at `position` looking at `target`, image y down."""
    R = look_rotation(np.subtract(target, position))
    return Cam(R, -R @ np.asarray(position, float), f, (320.0, 240.0))


def test_a_lamp_behind_the_torso_is_hidden_in_front_shown():
    """From the body's right side, a point just outside the left hip is hidden by the pelvis and
    torso; the same lamp 20 cm in front of the body is shown; outside the image, not shown."""
    cam = _looking_at((-3.0, 0.0, 1.0))
    lamp = LAMP_INDEX["wrist.L"]
    places = np.array([[0.2, 0.0, 0.95], [0.2, -0.2, 0.95], [0.2, 0.0, 9.0]])
    got = visible(cam, lamp, places, np.repeat(BODY[None], 3, axis=0), torso=0.33)
    assert got.tolist() == [False, True, False]


def test_a_lamp_behind_the_head_is_hidden():
    """The head is a ball (both ends of its part at one point): a wrist raised 15 cm behind it
    is hidden from a camera in front, seen from one beside it."""
    lamp = LAMP_INDEX["wrist.L"]
    places = np.array([[0.0, 0.15, 1.535]])
    poses = BODY[None]
    assert not visible(_looking_at((0.0, -3.0, 1.535)), lamp, places, poses, torso=0.33).any()
    assert visible(_looking_at((3.0, 0.0, 1.535)), lamp, places, poses, torso=0.33).all()


def test_a_one_ray_wrist_takes_the_root_the_other_camera_cannot_see():
    """The left wrist hanging 4-6 cm behind its elbow's plane, triangulated 2 cm in front of the
    plane in the first frames (a merged blob, as jacks3_320's wrist.L in its frames 12-15),
    then seen by the front camera only. The smoothest path follows that start to the root in
    front; a camera at the body's front right that missed the wrist would have seen it there,
    not behind the body, and its miss picks the root behind."""
    n, length = 24, 0.21
    wrist, elbow = LAMP_INDEX["wrist.L"], LAMP_INDEX["elbow.L"]
    front = _looking_at((0.0, -3.0, 1.12), target=(0.22, 0.0, 1.12))
    aside = _looking_at((-2.1, -2.1, 1.0))
    behind = np.linspace(0.04, 0.06, n)
    truth = np.repeat(BODY[None], n, axis=0)
    truth[:, wrist] = truth[:, elbow] + np.stack(
        [0 * behind, behind, -np.sqrt(length ** 2 - behind ** 2)], -1)
    points = truth.copy()
    points[:4, wrist] += [0.0, -0.06, 0.0]
    points[4:, wrist] = np.nan
    seen = np.full((n, len(LAMPS)), 2)
    seen[4:, wrist] = 1
    xy = [front.project(truth), aside.project(truth)]
    weights = [np.ones((n, len(LAMPS))), np.ones((n, len(LAMPS)))]
    weights[1][4:, wrist] = 0.0                                  # the camera aside missed it
    filled, _ = fill_single_view(points, [front, aside], xy, weights, seen)
    off = filled[4:, wrist] - truth[4:, elbow]
    assert off[:, 1].min() > 0.02                                # behind its elbow's plane
    assert np.abs(filled[4:, wrist] - truth[4:, wrist]).max() < 0.02
    assert not visible(aside, wrist, filled[4:, wrist], truth[4:], 0.33).any()
