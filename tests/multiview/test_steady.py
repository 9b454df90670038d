"""solve._keep_steady: a two-camera lamp at its bone's length but turned for a frame or two."""
import numpy as np

from lampcap.core.lamps import AXES, CHILDREN, LAMP_INDEX, LAMPS
from lampcap.core.multiview.solve import _keep_steady

HEAD, WRIST = LAMP_INDEX["head"], LAMP_INDEX["wrist.R"]


def _body(n: int) -> np.ndarray:
    """(n, 15, 3) a body whose every bone is 0.2 m, turning slowly, its right forearm swinging
    10 degrees a frame (a jumping jack's arms), the whole body moving sideways."""
    points = np.zeros((n, len(LAMPS), 3))
    t = np.arange(n)
    for k in range(len(CHILDREN)):            # parents come first
        angle = np.radians(10.0 * t if CHILDREN[k] == WRIST else 20 + 2 * k + 0.5 * t)
        offset = 0.2 * np.stack([np.cos(angle), np.zeros(n), np.sin(angle)], -1)
        points[:, CHILDREN[k]] = points[:, AXES[k]] + offset
    return points + 0.01 * t[:, None, None] * np.array([1.0, 0.0, 0.0])


def test_a_head_turned_for_one_or_two_frames_is_left_to_the_front():
    """The head turned 55 degrees at its length in frame 12 and in frames 30-31 (its
    neighbours not triangulated, as a side camera's gaps leave them): those side observations
    alone are dropped; the forearm swinging 10 degrees a frame keeps all of its."""
    n = 45
    points = _body(n)
    neck = points[:, LAMP_INDEX["neck"]]
    turn = np.radians(55.0)
    R = np.array([[np.cos(turn), 0, -np.sin(turn)], [0, 1, 0], [np.sin(turn), 0, np.cos(turn)]])
    wrong = [12, 30, 31]
    points[wrong, HEAD] = neck[wrong] + (points[wrong, HEAD] - neck[wrong]) @ R.T
    points[[26, 27, 28, 29, 32, 33, 34], HEAD] = np.nan
    w = [np.ones((n, len(LAMPS))) for _ in range(3)]
    kept = _keep_steady(points, w)
    assert (kept[0] == 1).all()                        # the front's observations stay
    for q in kept[1:]:
        assert sorted(np.flatnonzero(q[:, HEAD] == 0)) == wrong
        assert (np.delete(q, HEAD, axis=1) == 1).all()


def test_only_the_judged_lamp_frames_are_dropped():
    """judged: the turned head's frames 30-31 alone may be dropped (as the lamps a side camera
    alone placed): frame 12's, as turned, stays."""
    n = 45
    points = _body(n)
    neck = points[:, LAMP_INDEX["neck"]]
    turn = np.radians(55.0)
    R = np.array([[np.cos(turn), 0, -np.sin(turn)], [0, 1, 0], [np.sin(turn), 0, np.cos(turn)]])
    points[[12, 30, 31], HEAD] = neck[[12, 30, 31]] + (points[[12, 30, 31], HEAD]
                                                       - neck[[12, 30, 31]]) @ R.T
    judged = np.zeros((n, len(LAMPS)), bool)
    judged[30:32] = True
    kept = _keep_steady(points, [np.ones((n, len(LAMPS))) for _ in range(2)], judged)
    assert sorted(np.flatnonzero(kept[1][:, HEAD] == 0)) == [30, 31]
