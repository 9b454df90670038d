"""The simultaneous mode on exact projections: sync, self-calibration and triangulation."""
import numpy as np

from simultaneous_rig import rig_tracks, rigid_error_cm

from lampcap.core.lamps import LAMPS, PREDICTED
from lampcap.core.multiview import timing
from lampcap.core.multiview.solve import joints_simultaneous
from lampcap.core.reconstruct.perspective import HEAD_TO_ANKLE_FRACTION
from lampcap.core.settings import MODES


def _height(truth) -> float:
    """The performer's height as given: the front's first frame's head-to-ankles span over
    HEAD_TO_ANKLE_FRACTION."""
    first = truth["front"][0]
    return float((first[0, 2] - first[[13, 14], 2].mean()) / HEAD_TO_ANKLE_FRACTION)


def _sync_errors(result, tracks, starts, rates) -> dict[str, float]:
    """Each side view's mean |solved - true| side frame over the front frames it filmed."""
    n = len(tracks["front"].xy)
    errors = {}
    for view in result["side_frames"]:
        true = (np.arange(n) / rates["front"] - starts[view]) * rates[view]
        filmed = (true >= 0) & (true <= len(tracks[view].xy) - 1)
        errors[view] = float(np.abs(result["side_frames"][view] - true)[filmed].mean())
    return errors


def _span(points):
    """RMS distance of points (..., 3) from their mean."""
    flat = points.reshape(-1, 3)
    return float(np.sqrt(((flat - flat.mean(0)) ** 2).sum(-1).mean()))


def test_the_mode_is_offered():
    """--mode simultaneous and the panel's menu follow from settings.MODES."""
    assert "simultaneous" in MODES


def test_resample_reads_between_frames():
    """A cubic reads a smooth track (100 px swings) a third of a frame on to within 0.02 px."""
    f = np.arange(30.0)
    xy = np.stack([np.sin(f / 5), np.cos(f / 7)], -1)[:, None, :] * 100
    s = np.arange(2, 26) + 1 / 3
    read = timing.resample(xy, s)[:, 0]
    true = np.stack([np.sin(s / 5), np.cos(s / 7)], -1) * 100
    assert np.abs(read - true).max() < 2e-2


def test_cameras_started_apart_are_synced_calibrated_and_triangulated():
    """Three cameras 0.83 and 1.37 s apart, one at 29.97 frames/s and 42 degrees: the offsets
    to 0.05 frame, the joints to 2.5 cm median (rigidly aligned), scale from the height."""
    starts = {"front": 0.0, "left": 0.83, "right": -0.37}
    rates = {"front": 30.0, "left": 30000 / 1001, "right": 30.0}
    tracks, truth = rig_tracks(starts, rates)
    result = joints_simultaneous(tracks, _height(truth), 40.0)
    assert max(_sync_errors(result, tracks, starts, rates).values()) < 0.05
    errors = result["reprojection"].values()
    assert max(e["rms_px"] for e in errors) < 0.2
    assert min(e["kept_share"] for e in errors) > 0.97
    assert np.median(rigid_error_cm(result["joints"], truth["front"])) < 2.5
    assert abs(result["cameras"]["left"].f / (0.5 * 360 / np.tan(np.radians(21))) - 1) < 0.02


def test_lamps_mislabelled_in_a_side_view_are_left_out():
    """In one side frame of six two lamps swapped (a side tracker's swaps), and the tracker's
    guesses (predicted, not measured) far off: the solve still syncs to 0.1 frame (issue 17's
    goal), places the joints to 2.5 cm, and the lamps it kept reproject to 0.5 px RMS."""
    starts = {"front": 0.0, "left": 0.83, "right": -0.37}
    rates = {"front": 30.0, "left": 30000 / 1001, "right": 30.0}
    tracks, truth = rig_tracks(starts, rates)
    rng = np.random.default_rng(5)
    for view in ("left", "right"):
        xy, state = tracks[view].xy, tracks[view].state
        for f in rng.choice(len(xy), len(xy) // 6, replace=False):
            seen = np.flatnonzero(np.isfinite(xy[f, :, 0]))
            a, b = rng.choice(seen, 2, replace=False)
            xy[f, [a, b]] = xy[f, [b, a]]
        guessed = rng.random(state.shape) < 0.1
        xy[guessed] = xy[guessed] + 40.0
        state[guessed] = PREDICTED
    result = joints_simultaneous(tracks, _height(truth), 40.0)
    assert max(_sync_errors(result, tracks, starts, rates).values()) < 0.1
    errors = result["reprojection"]
    assert max(e["rms_px"] for e in errors.values()) < 0.5
    # the swapped lamps: left out of the RMS, and counted in the share and the RMS of all
    assert min(errors[v]["kept_share"] for v in ("left", "right")) > 0.9
    assert min(errors[v]["rms_all_px"] for v in ("left", "right")) > 2.0
    assert np.median(rigid_error_cm(result["joints"], truth["front"])) < 2.5


def test_two_cameras_find_their_focal_lengths_from_rigid_bones():
    """Front and left only (the left sees none of the body's right side): both focal lengths
    to 3%; over the frames both filmed, the lamps both see to 0.5 cm median once scaled (the
    scale within 5%: the left camera started after the base frame), and all to 3 cm with
    those only the front sees placed on its rays at their bone's length."""
    starts = {"front": 0.0, "left": 0.61}
    rates = {"front": 30.0, "left": 30.0}
    tracks, truth = rig_tracks(starts, rates, views=("front", "left"))
    result = joints_simultaneous(tracks, _height(truth), 40.0)
    for view, fov in (("front", 40.0), ("left", 42.0)):
        true_f = 0.5 * 360 / np.tan(np.radians(0.5 * fov))
        assert abs(result["cameras"][view].f / true_f - 1) < 0.03, view
    s = result["side_frames"]["left"]
    both = (s >= 0) & (s <= len(tracks["left"].xy) - 1)           # the frames both filmed
    est, ref = result["joints"][both], truth["front"][both]
    left = [i for i, name in enumerate(LAMPS) if not name.endswith(".R")]
    scale = _span(ref[:, left]) / _span(est[:, left])      # the shape, whatever the scale
    assert np.median(rigid_error_cm(est[:, left] * scale, ref[:, left])) < 0.5
    assert abs(scale - 1) < 0.05       # the base frame filmed by the front only: 4% measured
    assert np.median(rigid_error_cm(est, ref)) < 3.0     # the right side on the front's rays


def test_a_mirror_length_longer_than_the_rays_show_is_capped():
    """A lamp only one camera sees, its segment never triangulated: its mirror's length 10%
    too long would force it 8 cm out of its parent's plane in every frame; capped by how far
    its parent lies from its rays, it stays near that plane, as the truth does (0-3 cm behind;
    which side, one view cannot tell)."""
    from lampcap.core.multiview.calibrate import Cam
    from lampcap.core.multiview.rays import fill_single_view
    n = 60
    neck, right, left = LAMPS.index("neck"), LAMPS.index("shoulder.R"), LAMPS.index("shoulder.L")
    points = np.full((n, len(LAMPS), 3), np.nan)
    points[:, neck] = [0.0, -0.4, 3.0]
    behind = 0.03 * np.sin(np.linspace(0, np.pi, n)) ** 2          # 0-3 cm behind the neck
    true = points[:, neck] + np.stack([-np.sqrt(0.18 ** 2 - behind ** 2), 0 * behind, behind], -1)
    points[:, left] = points[:, neck] + [0.2, 0.0, 0.0]            # its mirror: 0.20 m
    cam = Cam(np.eye(3), np.zeros(3), 500.0, (320.0, 180.0))
    xy = np.full((n, len(LAMPS), 2), np.nan)
    xy[:, right] = cam.project(true)
    seen = np.where(np.isfinite(points[..., 0]), 2, 0)
    seen[:, right] = 1
    weights = np.where(np.isfinite(xy[..., 0]), 1.0, 0.0)
    filled, _ = fill_single_view(points, [cam], [xy], [weights], seen)
    out = np.abs(filled[:, right, 2] - points[:, neck, 2])
    assert out.max() < 0.05 and np.median(np.abs(out - behind)) < 0.025


def test_a_one_ray_shoulder_takes_the_root_its_elbow_allows():
    """A torso turning from facing the camera to 40 degrees away, arms out to the side, its
    right shoulder seen by that camera only (neck, left shoulder and both elbows
    triangulated): of its two places on the ray at its length from the neck, the one nearer
    its partner is in front of the neck, the truth behind it. The elbow, at the upper arm's
    length from the shoulder, tells them apart."""
    from lampcap.core.multiview.calibrate import Cam
    from lampcap.core.multiview.rays import fill_single_view
    n = 40
    neck, right, left, elbow, elbow_left = (LAMPS.index(name) for name in (
        "neck", "shoulder.R", "shoulder.L", "elbow.R", "elbow.L"))
    turn = np.radians(np.linspace(0, 40, n))
    across = np.stack([np.cos(turn), 0 * turn, -np.sin(turn)], -1)    # right to left
    truth = np.full((n, len(LAMPS), 3), np.nan)
    truth[:, neck] = [0.0, -0.4, 3.0]
    truth[:, left] = truth[:, neck] + 0.18 * across
    truth[:, right] = truth[:, neck] - 0.18 * across
    truth[:, elbow] = truth[:, right] - 0.28 * across
    truth[:, elbow_left] = truth[:, left] + 0.28 * across         # the upper arm's length
    points = truth.copy()
    points[:, right] = np.nan
    cam = Cam(np.eye(3), np.zeros(3), 500.0, (320.0, 180.0))
    xy = np.full((n, len(LAMPS), 2), np.nan)
    xy[:, right] = cam.project(truth[:, right])
    seen = np.where(np.isfinite(points[..., 0]), 2, 0)
    seen[:, right] = 1
    weights = np.where(np.isfinite(xy[..., 0]), 1.0, 0.0)
    filled, _ = fill_single_view(points, [cam], [xy], [weights], seen)
    assert np.linalg.norm(filled[:, right] - truth[:, right], axis=-1).max() < 0.02   # 24 cm without
