"""Lamps the front take hides, placed from the side takes (core.reconstruct.hidden)."""
import numpy as np
import pytest
from front_view import turned

from lampcap.core.lamps import LAMP_INDEX
from lampcap.core.reconstruct.hidden import place_hidden, reach_roots


def test_a_lamp_hidden_from_the_front_is_placed_from_its_side_take():
    """wrist.L unseen by the front in frame 1: Y and Z from the side, X from the forearm length."""
    frames = 2
    points = np.full((frames, 15, 3), np.nan)
    elbow, wrist = LAMP_INDEX["elbow.L"], LAMP_INDEX["wrist.L"]
    points[:, elbow] = [0.4, 0.0, 1.2]
    points[0, wrist] = [0.65, 0.0, 1.2]                   # seen in frame 0, out to the left
    hidden = np.zeros((frames, 15), bool)
    hidden[1, wrist] = True
    forward = np.full((frames, 15), np.nan)
    height = np.full((frames, 15), np.nan)
    forward[1, wrist], height[1, wrist] = -0.15, 1.1     # the side take: in front, a bit lower
    lengths = np.full(14, 0.25)
    offsets = np.full((frames, 14, 2), np.nan)             # the side take misses the elbow
    placed = place_hidden(points, hidden, forward, height, offsets, lengths,
                               front_world=points)
    x = 0.4 + np.sqrt(0.25 ** 2 - 0.15 ** 2 - 0.1 ** 2)
    assert placed[1, wrist] == pytest.approx([x, -0.15, 1.1])
    assert np.linalg.norm(placed[1, wrist] - placed[1, elbow]) == pytest.approx(0.25)


def test_a_shoulder_hidden_behind_a_turned_trunk_is_placed_where_the_trunk_puts_it():
    """The trunk turns past 90 degrees while the front loses shoulder.R behind it: the rigid
    trunk (neck, waist, shoulder.L) puts it across the neck, where its own motion would not."""
    turns = [0.0, -10.0, -20.0, -30.0, -40.0, -120.0, -130.0, -140.0]
    neck, waist = LAMP_INDEX["neck"], LAMP_INDEX["waist"]
    right, left = LAMP_INDEX["shoulder.R"], LAMP_INDEX["shoulder.L"]
    truth = np.zeros((len(turns), 15, 3))
    for k, turn in enumerate(turns):
        truth[k, waist] = [0.0, 0.0, 1.0]
        truth[k, neck] = [0.0, 0.0, 1.35]
        truth[k, right] = truth[k, neck] + turned(turn, [-0.17, 0.06, -0.03])
        truth[k, left] = truth[k, neck] + turned(turn, [0.17, 0.06, -0.03])
    hidden = np.zeros(truth.shape[:2], bool)
    hidden[5:, right] = True
    points = np.where(hidden[..., None], np.nan, truth)
    front_world = truth.copy()
    front_world[5:, right] = truth[4, right]                 # the front holds it where last seen
    forward, height = truth[..., 1], truth[..., 2]           # the right take sees it all along
    offsets = np.full((len(turns), 14, 2), np.nan)
    lengths = np.full(14, np.linalg.norm([0.17, 0.06, 0.03]))
    placed = place_hidden(points, hidden, forward, height, offsets, lengths, front_world)
    assert (truth[5:, right, 0] > truth[5:, neck, 0]).all()  # across the neck, to +X
    assert placed[5:, right] == pytest.approx(truth[5:, right], abs=1e-9)
    got, want = placed[5:, right] - placed[5:, neck], truth[5:, right] - truth[5:, neck]
    cos = (got * want).sum(-1) / (np.linalg.norm(got, axis=-1) * np.linalg.norm(want, axis=-1))
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 0.01


def test_a_hidden_elbow_stays_on_its_side_of_a_shoulder_that_moves():
    """elbow.L hidden from the front after frame 0, 0.16 m outside shoulder.L; the shoulder
    (itself predicted, placed) jumps 0.3 m inward and back. The elbow keeps its side of the
    shoulder, where continuing its own X would put it inside from frame 2 on."""
    shoulder_x = np.array([0.20, 0.20, 0.20, -0.10, -0.10, 0.20])
    shoulder, elbow = LAMP_INDEX["shoulder.L"], LAMP_INDEX["elbow.L"]
    frames = len(shoulder_x)
    points = np.full((frames, 15, 3), np.nan)
    points[:, shoulder] = np.stack([shoulder_x, np.zeros(frames), np.full(frames, 1.3)], -1)
    points[0, elbow] = [0.36, 0.0, 1.1]
    hidden = np.zeros((frames, 15), bool)
    hidden[1:, elbow] = True
    forward = np.zeros((frames, 15))
    height = np.full((frames, 15), np.nan)
    height[:, elbow] = 1.1
    lengths = np.full(14, np.hypot(0.16, 0.2))
    offsets = np.full((frames, 14, 2), np.nan)
    placed = place_hidden(points, hidden, forward, height, offsets, lengths, front_world=points)
    assert placed[1:, elbow, 0] - shoulder_x[1:] == pytest.approx(np.full(frames - 1, 0.16))


def test_a_hidden_lamp_read_by_a_turned_side_camera_is_solved_with_its_reading():
    """wrist.L seen by the front in frame 0, hidden in frame 1 while the front predicts it
    0.18 m out; the side camera, turned, reads 0.4 m of forward per metre of X (and 0.1 of
    height): read at the predicted X the forearm seems to point less forward than it does.
    Solved with the reading, the wrist lands where it is, at the forearm's length; read as it
    is, 0.15 m off."""
    elbow, wrist = LAMP_INDEX["elbow.L"], LAMP_INDEX["wrist.L"]
    true = np.array([0.32, -0.19, 1.15])                      # pointing at the front camera
    points = np.full((2, 15, 3), np.nan)
    points[:, elbow] = [0.3, 0.0, 1.2]
    points[0, wrist] = true
    front_world = points.copy()
    front_world[1, wrist] = [0.5, -0.19, 1.15]                # predicted where it is not
    slopes = np.zeros((2, 15, 2))
    slopes[:, wrist] = [0.4, 0.1]
    forward, height = np.full((2, 15), np.nan), np.full((2, 15), np.nan)
    forward[1, wrist], height[1, wrist] = true[1:] + slopes[1, wrist] * (0.5 - true[0])
    hidden = np.zeros((2, 15), bool)
    hidden[1, wrist] = True
    offsets = np.full((2, 14, 2), np.nan)
    lengths = np.full(14, np.linalg.norm(true - points[0, elbow]))
    placed = place_hidden(points, hidden, forward, height, offsets, lengths, front_world, slopes)
    assert placed[1, wrist] == pytest.approx(true, abs=1e-9)
    unsolved = place_hidden(points, hidden, forward, height, offsets, lengths, front_world)
    assert np.linalg.norm(unsolved[1, wrist] - true) > 0.1


def test_reach_roots_keep_the_length_or_the_nearest_offset():
    """Both roots lie at the length; where no X reaches it, both are the nearest offset."""
    slopes = np.array([[0.3, -0.2], [0.0, 0.0]])
    roots = reach_roots(np.array([0.1, 0.5]), np.array([-0.05, 0.0]), slopes, 0.3)
    for x in roots[0]:
        assert np.linalg.norm([x, 0.1 + 0.3 * x, -0.05 - 0.2 * x]) == pytest.approx(0.3)
    assert roots[0, 0] > roots[0, 1]
    assert roots[1] == pytest.approx([0.0, 0.0])


def test_a_neck_hidden_from_the_front_keeps_its_held_x_within_reach():
    """The neck hidden behind a crossing arm, its torso read 2 cm short from the side: from
    the length it would go 0.11 m beside the waist; it keeps the front's held X instead,
    where that is within reach, and the reach where the held X is beyond it."""
    waist, neck = LAMP_INDEX["waist"], LAMP_INDEX["neck"]
    points = np.full((2, 15, 3), np.nan)
    points[:, waist] = [0.0, 0.0, 1.0]
    front_world = np.zeros((2, 15, 3))
    front_world[:, neck] = [[0.02, 0.0, 1.33], [0.3, 0.0, 1.33]]
    forward, height = np.full((2, 15), np.nan), np.full((2, 15), np.nan)
    forward[:, neck], height[:, neck] = 0.04, 1.305
    hidden = np.zeros((2, 15), bool)
    hidden[:, neck] = True
    lengths = np.full(14, 0.327)
    placed = place_hidden(points, hidden, forward, height, np.full((2, 14, 2), np.nan),
                          lengths, front_world)
    reach = np.sqrt(0.327 ** 2 - 0.04 ** 2 - 0.305 ** 2)
    assert placed[:, neck, 0] == pytest.approx([0.02, reach])
    assert placed[0, neck, 1:] == pytest.approx([0.04, 1.305])


def test_a_foot_hidden_since_the_start_hangs_nearest_its_knees_vertical():
    """ankle.L hidden from the front from frame 0 (a take fading in), read by a turned side
    camera: of the two X offsets at the shin's length (+0.39 m and -0.09 m), it takes the
    one nearest the knee's vertical line, not the +X one a left lamp's side would say."""
    knee, ankle = LAMP_INDEX["knee.L"], LAMP_INDEX["ankle.L"]
    true = np.array([0.01, 0.26, 0.16])
    points = np.full((1, 15, 3), np.nan)
    points[0, knee] = [0.1, 0.0, 0.55]
    front_world = np.full((1, 15, 3), np.nan)
    slopes = np.zeros((1, 15, 2))
    slopes[0, ankle] = [-0.34, 0.27]
    forward, height = np.full((1, 15), np.nan), np.full((1, 15), np.nan)
    forward[0, ankle], height[0, ankle] = true[1:] - slopes[0, ankle] * (true[0] - 0.1)
    hidden = np.zeros((1, 15), bool)
    hidden[0, ankle] = True
    lengths = np.full(14, np.linalg.norm(true - points[0, knee]))
    placed = place_hidden(points, hidden, forward, height, np.full((1, 14, 2), np.nan), lengths,
                          front_world, slopes)
    assert placed[0, ankle] == pytest.approx(true, abs=1e-9)
