"""One-ray lamps, their depths along the rays fitted at once (depths.fit_depths)."""
import numpy as np

from lampcap.core.lamps import LAMPS
from lampcap.core.multiview.calibrate import Cam
from lampcap.core.multiview.depths import fit_depths, single_rays
from lampcap.core.multiview.rays import fill_single_view, interpolate_unseen, segment_lengths


def _angles(points, truth, child, parent):
    a, b = points[:, child] - points[:, parent], truth[:, child] - truth[:, parent]
    cos = (a * b).sum(-1) / np.linalg.norm(a, axis=-1) / np.linalg.norm(b, axis=-1)
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def test_a_forearm_across_the_ray_is_held_by_its_motion():
    """A forearm swinging in the camera's image plane (the jacks' arms in the front view), its
    wrist seen by one camera: its depth at its length from the elbow is ill-conditioned (0.3 px
    of noise across the ray puts it 10 degrees out of the plane). Fitted over the take with
    its acceleration held small, the bone stays within a few degrees of the truth."""
    rng = np.random.default_rng(3)
    n, length = 90, 0.26
    elbow, wrist = LAMPS.index("elbow.L"), LAMPS.index("wrist.L")
    theta = np.linspace(-1.2, 1.2, n)
    depth = 0.02 + 0.02 * np.sin(np.linspace(0, 2 * np.pi, n))   # 0-4 cm behind the elbow
    truth = np.full((n, len(LAMPS), 3), np.nan)
    truth[:, elbow] = [0.3, 0.0, 3.0]
    across = np.sqrt(length ** 2 - depth ** 2)
    truth[:, wrist] = truth[:, elbow] + np.stack([across * np.cos(theta), across * np.sin(theta),
                                                  depth], -1)
    cam = Cam(np.eye(3), np.zeros(3), 500.0, (320.0, 240.0))
    xy = np.full((n, len(LAMPS), 2), np.nan)
    xy[:, wrist] = cam.project(truth[:, wrist]) + rng.normal(0, 0.3, (n, 2))
    points = truth.copy()
    points[10:, wrist] = np.nan                 # triangulated in the first frames only
    seen = np.where(np.isfinite(points[..., 0]), 2, 0)
    seen[10:, wrist] = 1
    weights = np.where(np.isfinite(xy[..., 0]), 1.0, 0.0)
    filled, _ = fill_single_view(points, [cam], [xy], [weights], seen)
    origin, ray = single_rays([cam], [xy], [weights], seen)
    fitted = fit_depths(filled, points, origin, ray, segment_lengths(filled))
    before = _angles(filled, truth, wrist, elbow)[10:]
    after = _angles(fitted, truth, wrist, elbow)[10:]
    on_ray = np.cross(fitted[10:, wrist] - origin[10:, wrist], ray[10:, wrist])
    assert np.abs(on_ray).max() < 1e-9                       # still on its ray
    assert np.percentile(after, 95) < 0.5 * np.percentile(before, 95)


def test_a_knee_no_camera_saw_keeps_both_its_bones():
    """A knee hidden from every camera while the leg bends (hip and ankle triangulated):
    interpolated in time (rays.interpolate_unseen) it keeps its thigh but not its shin; moved
    freely in the fit it keeps both, near the truth."""
    n = 60
    hip, knee, ankle = LAMPS.index("hip.L"), LAMPS.index("knee.L"), LAMPS.index("ankle.L")
    bend = np.radians(70) * np.sin(np.linspace(0, np.pi, n)) ** 2       # 0-70 degrees
    truth = np.full((n, len(LAMPS), 3), np.nan)
    truth[:, hip] = [0.1, 0.0, 1.0]
    thigh = np.stack([0 * bend, -np.sin(bend), -np.cos(bend)], -1)       # the knee comes forward
    truth[:, knee] = truth[:, hip] + 0.43 * thigh
    truth[:, ankle] = truth[:, knee] + 0.43 * np.stack([0 * bend, 0 * bend, -np.ones(n)], -1)
    points = truth.copy()
    points[15:45, knee] = np.nan
    seen = np.where(np.isfinite(points[..., 0]), 2, 0)
    held, _ = interpolate_unseen(points)
    nowhere = np.full(points.shape, np.nan)
    fitted = fit_depths(held, points, nowhere, nowhere, segment_lengths(points), seen == 0)
    before = np.linalg.norm(held[15:45, knee] - truth[15:45, knee], axis=-1)
    after = np.linalg.norm(fitted[15:45, knee] - truth[15:45, knee], axis=-1)
    shin = np.linalg.norm(fitted[:, ankle] - fitted[:, knee], axis=-1)
    assert np.abs(shin - 0.43).max() < 0.01
    assert after.max() < 0.01 and before.max() > 0.2         # 0.3 mm; 28 cm


def test_a_lamp_nothing_holds_stays_where_it_was():
    """No segment length known and too few frames for an acceleration: the fit has no terms
    and leaves the points as they came."""
    points = np.zeros((2, len(LAMPS), 3))
    origin = np.full(points.shape, np.nan)
    origin[:, 0] = 0.0
    ray = np.full(points.shape, np.nan)
    ray[:, 0] = [0.0, 0.0, 1.0]
    out = fit_depths(points, points, origin, ray, np.full(14, np.nan))
    assert np.array_equal(out, points)
