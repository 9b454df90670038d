"""Foreshortening through the front camera: lengths, the two meetings, directions."""
import numpy as np
import pytest
from front_view import front_pixels

from lampcap.core.lamps import LAMP_INDEX
from lampcap.core.reconstruct import perspective
from lampcap.core.reconstruct.foreshortening import (directions_with_fallback, foreshortened,
                                                     longest_lengths)


def test_longest_projected_lengths_are_the_base_sizes():
    """A first frame with the arm pointing at the camera does not shorten its base size."""
    lengths = np.linspace(0.1, 0.3, 50)
    flat = np.zeros((50, 15, 3))
    flat[:, LAMP_INDEX["elbow.L"], 0] = lengths
    flat[:, LAMP_INDEX["shoulder.L"], 0] = 0.0
    got = longest_lengths(flat)
    assert got[4 + 1] == pytest.approx(np.percentile(lengths, 98))   # upper_arm.L


@pytest.mark.parametrize("lean_deg", [-40.0, -15.0, 15.0, 40.0])
def test_foreshortening_through_the_pinhole_is_exact(lean_deg):
    """A shin well below the camera leaning toward (-) or away from (+) it, whose side-take
    depth is known but breaks its length: the pinhole reading finds its direction, taking the
    meeting nearer the side's depth (both lie in front of the knee at -15); the orthographic one
    (the paper's) is degrees off."""
    view = perspective.View(focal=330.0, centre=(159.5, 119.5), distance=3.2, across0=170.0,
                            camera_z=0.9)
    joints = np.zeros((1, 15, 3))
    knee, ankle = LAMP_INDEX["knee.L"], LAMP_INDEX["ankle.L"]
    lean = np.radians(lean_deg)
    joints[0, knee] = [0.3, -0.1, 0.5]
    joints[0, ankle] = joints[0, knee] + 0.45 * np.array([0.0, np.sin(lean), -np.cos(lean)])
    truth = joints[0, ankle] - joints[0, knee]
    side = joints.copy()
    side[0, ankle] += [0.4, 0.03, 0.0]                 # a side take's point off the bone
    axis_forward = np.full((1, 14), -0.1)
    lengths = np.full(14, 0.45)
    shin = 13
    errors = {}
    for pinhole in (True, False):
        near, far, _ = foreshortened(front_pixels(view, joints), view, axis_forward, lengths,
                                          pinhole=pinhole)
        directions, measured = directions_with_fallback(side, near, far, np.ones((1, 14)),
                                                             lengths)
        assert not measured[0, shin]
        errors[pinhole] = np.degrees(np.arccos(np.clip(directions[0, shin] @ truth / 0.45, -1, 1)))
    assert errors[True] < 0.01
    assert errors[False] > 2.0


def test_a_side_depth_off_its_bone_length_is_blended_with_foreshortening():
    """With final signs, a side depth that keeps its bone's length (5% off) gives the direction
    alone; one 20% long (a side take showing another moment) counts half, the foreshortened
    meeting on the same side the other half; signs without finality leave it as it was."""
    from lampcap.core.lamps import AXES, CHILDREN, SEGMENTS
    from lampcap.core.reconstruct.foreshortening import directions_with_fallback, unit

    n = len(SEGMENTS)
    lengths = np.full(n, 0.3)
    near = np.zeros((2, n, 3))
    near[..., 0], near[..., 1] = 0.18, -0.24           # in front, at 0.3 from the axis
    far = near.copy()
    far[..., 1] = 0.24
    points = np.zeros((2, 15, 3))
    long = 0.36 * np.array([1.0, -0.2, 0.0]) / np.hypot(1.0, 0.2)
    points[:, CHILDREN] = np.array([[0.315, -0.01, 0.0], long])[:, None]   # 5% and 20% long
    points[:, AXES] = 0.0
    signs = np.ones((2, n))
    got, measured = directions_with_fallback(points, near, far, signs, lengths, signs_final=True)
    vectors = points[:, CHILDREN] - points[:, AXES]
    s = [k for k, seg in enumerate(SEGMENTS) if seg.name == "forearm.L"][0]   # wrist: no axis
    assert measured[:, s].all()
    assert np.allclose(got[0, s], unit(vectors[0, s]))
    assert np.allclose(got[1, s], unit(0.5 * unit(vectors[1, s]) + 0.5 * unit(near[1, s])))
    plain, _ = directions_with_fallback(points, near, far, signs, lengths)
    assert np.allclose(plain[1, s], unit(vectors[1, s]))
