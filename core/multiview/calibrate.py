"""Cameras calibrated by the lamps themselves: focal lengths and poses, no board.

A camera is a pinhole with square pixels and its principal point at the image centre:
x_cam = R @ x_world + t, pixel = f * x_cam[:2] / x_cam[2] + centre (OpenCV pixels). The first
guess is the layout a lampcap session asks for (the front camera on -Y looking +Y, the left
one on +X, the right one on -X, each at the distance its head-to-ankles span gives for the
field of view Settings.fov_deg); the side cameras are then resected (cv2.solvePnP) against the
lamps triangulated from the guess, and everything is refined by a bundle adjustment
(scipy.optimize.least_squares, sparse Jacobian) over frames spread through the take. The front
camera's pose is held (it fixes the world); its focal length is free. The scale is fixed later
by the performer's height (core.multiview.solve).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import csr_matrix

#: Where each view's camera stands around the performer, as (x, y) of its unit position.
LAYOUT = {"front": (0.0, -1.0), "left": (1.0, 0.0), "right": (-1.0, 0.0)}
#: A side camera relative_pose aims more than this many degrees off where the layout aims it
#: is a degenerate solution (jacks2_640 with fov_deg 40: the left camera 14 degrees from the
#: front's axis, not 99): the layout guess starts it instead.
LAYOUT_TOLERANCE_DEG = 60.0
#: relative_pose needs at least this many lamp-frames seen by both cameras.
MIN_PAIRS = 12


@dataclass
class Cam:
    """One solved camera: rotation R (3, 3), translation t (3,), focal f px, centre (cx, cy)."""

    R: np.ndarray
    t: np.ndarray
    f: float
    centre: tuple[float, float]

    @property
    def position(self) -> np.ndarray:
        """The centre of projection in the world."""
        return -self.R.T @ self.t

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixels (..., 2) of world points (..., 3); NaN behind the camera."""
        cam = points @ self.R.T + self.t
        z = np.where(cam[..., 2] > 1e-6, cam[..., 2], np.nan)
        return self.f * cam[..., :2] / z[..., None] + np.asarray(self.centre)

    def rays(self, xy: np.ndarray) -> np.ndarray:
        """Unit world directions (..., 3) through pixels (..., 2)."""
        d = np.concatenate([(xy - np.asarray(self.centre)) / self.f,
                            np.ones(xy.shape[:-1] + (1,))], axis=-1) @ self.R
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def matrix(self) -> np.ndarray:
        """(3, 4) projection matrix K [R | t]."""
        K = np.array([[self.f, 0, self.centre[0]], [0, self.f, self.centre[1]], [0, 0, 1.0]])
        return K @ np.hstack([self.R, self.t[:, None]])


def look_rotation(forward: np.ndarray, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """World-to-camera rotation of a camera looking along `forward` with `up` up."""
    forward = np.asarray(forward, float) / np.linalg.norm(forward)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    return np.stack([right, np.cross(forward, right), forward])


def layout_guess(view: str, size: tuple[int, int], span_px: float, fov_deg: float,
                 span_m: float) -> Cam:
    """The camera of `view` where the session layout puts it, level, aimed at mid-body."""
    width, height = size
    f = 0.5 * height / np.tan(np.radians(0.5 * fov_deg))
    distance = f * span_m / max(span_px, 1.0)
    x, y = LAYOUT[view]
    position = np.array([distance * x, distance * y, 0.5 * span_m])
    R = look_rotation(-np.array([x, y, 0.0]))
    return Cam(R, -R @ position, f, (0.5 * (width - 1), 0.5 * (height - 1)))


def triangulate(cams: list[Cam], xy: list[np.ndarray], weights: list[np.ndarray]
                ) -> tuple[np.ndarray, np.ndarray]:
    """Weighted linear (DLT) triangulation of every point from every camera that sees it.

    xy: per camera (..., 2) pixels, NaN unseen; weights: per camera (...,) >= 0. Returns points
    (..., 3) (NaN where fewer than two cameras see it) and the count of cameras seeing each.
    """
    rows, seen = [], 0
    for cam, p, w in zip(cams, xy, weights):
        P = cam.matrix()
        ok = np.isfinite(p[..., 0]) & (w > 0)
        ww = np.where(ok, np.sqrt(np.maximum(w, 0)), 0.0)[..., None] / cam.f
        pp = np.where(ok[..., None], p, 0.0)
        rows.append(ww * (pp[..., 0:1] * P[2] - P[0]))
        rows.append(ww * (pp[..., 1:2] * P[2] - P[1]))
        seen = seen + ok
    A = np.stack(rows, axis=-2)                                  # (..., 2C, 4)
    _, _, vt = np.linalg.svd(A)
    h = vt[..., -1, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        points = h[..., :3] / h[..., 3:4]
    points[seen < 2] = np.nan
    return points, seen


def relative_pose(front: Cam, side: Cam, front_xy: np.ndarray, side_xy: np.ndarray,
                  threshold_px: float) -> tuple[Cam | None, int]:
    """The side camera placed by the epipolar geometry of the lamps both cameras see, and how
    many of those lamp-frames agree with it (None, 0 with fewer than MIN_PAIRS of them, or with
    the side camera aimed over LAYOUT_TOLERANCE_DEG off where the layout puts it).

    front_xy, side_xy: (N, 2) pixels of the same lamp-frames (NaN unseen); front: the front
    camera (its pose fixes the world); side: its guess, whose focal length and centre are kept.
    The essential matrix (cv2.findEssentialMat, RANSAC: mislabelled lamps are outliers beyond
    threshold_px) gives the side's rotation and direction; its distance puts the lamps at the
    depth the front camera's guess has them at."""
    ok = np.isfinite(front_xy).all(-1) & np.isfinite(side_xy).all(-1)
    if ok.sum() < MIN_PAIRS:
        return None, 0
    a = ((front_xy[ok] - np.asarray(front.centre)) / front.f).astype(np.float64)
    b = ((side_xy[ok] - np.asarray(side.centre)) / side.f).astype(np.float64)
    scale = 2.0 / (front.f + side.f)
    E, mask = cv2.findEssentialMat(a, b, np.eye(3), method=cv2.RANSAC, prob=0.999,
                                   threshold=threshold_px * scale)
    if E is None or mask is None:
        return None, 0
    _, R, t, mask = cv2.recoverPose(E[:3], a, b, np.eye(3), mask=mask.copy())
    inliers = mask.ravel() > 0
    if inliers.sum() < MIN_PAIRS:
        return None, 0
    R_side = R @ front.R
    if R_side[2] @ side.R[2] < np.cos(np.radians(LAYOUT_TOLERANCE_DEG)):
        return None, 0        # off the layout: degenerate, it agrees with none
    cam = Cam(R_side, R @ front.t + t.ravel(), side.f, side.centre)
    points, _ = triangulate([front, cam], [front_xy[ok][inliers], side_xy[ok][inliers]],
                            [np.ones(inliers.sum())] * 2)
    depth = np.nanmedian((points @ front.R.T + front.t)[:, 2])
    wanted = float(np.linalg.norm(front.position[:2]))       # the guess: body at the origin
    if not np.isfinite(depth) or depth <= 0:
        return None, 0
    s = wanted / depth
    return Cam(R_side, R @ front.t + s * t.ravel(), side.f, side.centre), int(inliers.sum())


def drop_inconsistent(cams: list[Cam], xy: list[np.ndarray], weights: list[np.ndarray],
                      max_px: float, rounds: int = 2) -> list[np.ndarray]:
    """The weights with each observation that disagrees with the others set to 0: a lamp
    triangulated from every camera that sees it reprojects more than max_px from one of them
    (a lamp mislabelled in one view). The front camera's observation is kept (its labels are
    the surest): of the side cameras, the one without which the rest agree within max_px is
    left out (the best of them if several); where none is, every side camera is. Two side
    cameras agreeing without the front are no evidence against it: the left and right cameras
    face each other, and two rays from opposite sides meet, or nearly, for many a wrong pair
    of lamps (jacks3_320's wrist.L, labelled on another lamp in both side views, once
    outvoted the front's right one). The lamp is triangulated again and checked, `rounds`
    times."""
    weights = [np.array(w, float) for w in weights]

    def worst_error(points, use):
        errors = [np.where(w > 0, np.linalg.norm(c.project(points) - p, axis=-1), 0.0)
                  for c, p, w in zip(cams, xy, use)]
        return np.nan_to_num(np.max(errors, axis=0), nan=np.inf)

    for _ in range(rounds):
        points, seen = triangulate(cams, xy, weights)
        bad = (seen >= 2) & (worst_error(points, weights) > max_px)
        if not bad.any():
            break
        without = []
        for c in range(1, len(cams)):
            rest = [np.zeros_like(w) if j == c else w for j, w in enumerate(weights)]
            others, count = triangulate(cams, xy, rest)
            error = worst_error(others, rest)
            without.append(np.where((count >= 2) & (weights[c] > 0), error, np.inf))
        without = np.stack(without)
        agreeing = np.where(without <= max_px, without, np.inf)
        one = np.isfinite(agreeing).any(0)
        side = np.argmin(agreeing, axis=0) + 1
        for c, w in enumerate(weights[1:], start=1):
            w[bad & (~one | (side == c))] = 0.0
    return weights


def resect(cam: Cam, points: np.ndarray, xy: np.ndarray) -> Cam:
    """The camera's pose re-fitted to known points (N, 3) and their pixels (N, 2) (solvePnP
    from its current pose); unchanged with fewer than 6 points."""
    ok = np.isfinite(points).all(-1) & np.isfinite(xy).all(-1)
    if ok.sum() < 6:
        return cam
    K = np.array([[cam.f, 0, cam.centre[0]], [0, cam.f, cam.centre[1]], [0, 0, 1.0]])
    rvec, _ = cv2.Rodrigues(cam.R)
    done, rvec, tvec = cv2.solvePnP(points[ok].astype(np.float64), xy[ok].astype(np.float64),
                                    K, None, rvec.copy(), cam.t.reshape(3, 1).copy(),
                                    useExtrinsicGuess=True, flags=cv2.SOLVEPNP_ITERATIVE)
    if not done:
        return cam
    return Cam(cv2.Rodrigues(rvec)[0], tvec.ravel(), cam.f, cam.centre)


def bundle_adjust(cams: list[Cam], xy: list[np.ndarray], weights: list[np.ndarray],
                  loss_px: float = 1.0, bones: np.ndarray | None = None,
                  shifted: dict | None = None, focal_prior: np.ndarray | None = None,
                  focal_weight=0.0) -> tuple[list[Cam], np.ndarray, dict]:
    """Refine the cameras (all but the first's pose; every focal length) and the points seen by
    two cameras or more, minimising the weighted reprojection error (soft-L1 beyond loss_px).

    xy: per camera (P, 2) pixels of the same P points (NaN unseen); weights: per camera (P,).
    bones: optional (B, 3) rows (child point, parent point, segment) of the P points: a
    segment's length is the same in every row (a rigid bone), which fixes what pixels alone
    leave loose with two cameras (their focal lengths against their distance); a length error
    counts as many pixels as it spans at the points' mean depth in the first camera.
    shifted: optional camera index -> a function of a time shift (frames) giving that camera's
    (P, 2) pixels read that much later: its clock is refined with the rest (the shift found),
    so a side camera's offset does not stay where the cameras were fitted to it.
    focal_prior: optional (C,) focal lengths expected (the user's field of view): each camera's
    log focal length off it by d adds a residual focal_weight * d (pixel units; one weight or
    one per camera), which holds what the data leaves loose (a camera's zoom against its
    distance, the motion across its view) and yields where the data decides.
    The first camera's pose fixes the world; the mean depth of the points in it is held, which
    fixes the scale. Returns the cameras, the points (P, 3) (NaN for those left out) and each
    shifted camera's shift.
    """
    points, seen = triangulate(cams, xy, weights)
    use = (seen >= 2) & np.isfinite(points).all(-1)
    index = np.flatnonzero(use)
    nc, npt = len(cams), len(index)
    obs = [(c, np.flatnonzero(np.isfinite(xy[c][index, 0]) & (weights[c][index] > 0)))
           for c in range(nc)]
    depth0 = float(np.mean((points[index] @ cams[0].R.T + cams[0].t)[:, 2]))
    n_cam = 6 * (nc - 1) + nc
    slot = np.full(len(points), -1)
    slot[index] = np.arange(npt)
    if bones is None:
        bones = np.zeros((0, 3), int)
    bones = np.asarray(bones, int)
    bones = bones[(slot[bones[:, 0]] >= 0) & (slot[bones[:, 1]] >= 0)]
    child, parent = slot[bones[:, 0]], slot[bones[:, 1]]
    segments, segment_of = np.unique(bones[:, 2], return_inverse=True)
    n_len, n_bone = len(segments), len(bones)
    px_per_unit = cams[0].f / depth0
    clocks = sorted(shifted or {})
    n_shift = len(clocks)

    def unpack(x):
        out = [Cam(cams[0].R, cams[0].t, float(np.exp(x[6 * (nc - 1)])), cams[0].centre)]
        for c in range(1, nc):
            r = x[6 * (c - 1):6 * c]
            out.append(Cam(cv2.Rodrigues(r[:3])[0], r[3:], float(np.exp(x[6 * (nc - 1) + c])),
                           cams[c].centre))
        return (out, x[n_cam:n_cam + 3 * npt].reshape(npt, 3),
                x[n_cam + 3 * npt:len(x) - n_shift], x[len(x) - n_shift:])

    def read(c, shift):
        """Camera c's pixels of the points in use, its clock `shift` frames later."""
        if c not in clocks or shift == 0.0:
            return xy[c][index]
        moved = np.asarray(shifted[c](shift), float)[index]
        return np.where(np.isfinite(moved), moved, xy[c][index])

    def reprojections(now, pts, shifts=np.zeros(n_shift)):
        res = []
        at = dict(zip(clocks, shifts))
        for c, k in obs:
            diff = now[c].project(pts[k]) - read(c, at.get(c, 0.0))[k]
            res.append((np.sqrt(weights[c][index[k]])[:, None] * np.nan_to_num(diff, nan=1e3))
                       .ravel())
        return np.concatenate(res)

    def residuals(x):
        now, pts, lengths, shifts = unpack(x)
        span = np.linalg.norm(pts[child] - pts[parent], axis=-1)
        depth = np.mean((pts @ now[0].R.T + now[0].t)[:, 2])
        return np.concatenate([reprojections(now, pts, shifts),
                               px_per_unit * (span - lengths[segment_of]),
                               [1e3 * (depth / depth0 - 1.0)],
                               focal_weight * (x[6 * (nc - 1):n_cam] - logf0)])

    lengths0 = np.array([np.median(np.linalg.norm(
        points[index[child[segment_of == j]]] - points[index[parent[segment_of == j]]], axis=-1))
        for j in range(n_len)])
    focal_weight = focal_weight * np.ones(nc)
    logf0 = np.log([c.f for c in cams] if focal_prior is None else focal_prior)
    x0 = [np.concatenate([cv2.Rodrigues(cam.R)[0].ravel(), cam.t]) for cam in cams[1:]]
    x0 = np.concatenate(x0 + [np.log([cam.f for cam in cams]), points[index].ravel(), lengths0,
                              np.zeros(n_shift)])
    point_of_row = np.concatenate([np.repeat(k, 2) for _, k in obs])
    cam_rows = np.concatenate([np.full(2 * len(k), c) for c, k in obs])
    n_proj = len(point_of_row)
    rows = n_proj + n_bone + 1 + nc
    prior = 1e3 * cams[0].R[2] / (npt * depth0)
    bone_rows = n_proj + np.arange(n_bone)

    def jacobian(x):
        """Forward differences by blocks for the pixels: one residual call per camera parameter
        and clock, three for every point at once (each observation sees one point); the bones'
        and the prior's rows exactly."""
        now, pts, _, shifts = unpack(x)
        r0 = reprojections(now, pts, shifts)
        cols, lines, values = [], [], []
        clock_columns = [(len(x) - n_shift + i, c, 1e-3) for i, c in enumerate(clocks)]
        camera_columns = [(j, j // 6 + 1 if j < 6 * (nc - 1) else j - 6 * (nc - 1),
                           1e-7 * max(1.0, abs(x[j]))) for j in range(n_cam)]
        for j, c, h in camera_columns + clock_columns:
            xp = x.copy()
            xp[j] += h
            mine = np.flatnonzero(cam_rows == c)
            lines.append(mine)
            cols.append(np.full(len(mine), j))
            moved = unpack(xp)
            values.append((reprojections(moved[0], moved[1], moved[3])[mine] - r0[mine]) / h)
        along = pts[child] - pts[parent]
        along = px_per_unit * along / np.maximum(np.linalg.norm(along, axis=-1, keepdims=True),
                                                 1e-12)
        for axis in range(3):
            h = 1e-7 * max(1.0, float(np.abs(x[n_cam + axis:n_cam + 3 * npt:3]).max()))
            xp = x.copy()
            xp[n_cam + axis:n_cam + 3 * npt:3] += h
            lines.append(np.arange(n_proj))
            cols.append(n_cam + 3 * point_of_row + axis)
            values.append((reprojections(*unpack(xp)[:2], shifts) - r0) / h)
            lines += [bone_rows, bone_rows]
            cols += [n_cam + 3 * child + axis, n_cam + 3 * parent + axis]
            values += [along[:, axis], -along[:, axis]]
            lines.append(np.full(npt, rows - 1 - nc))
            cols.append(n_cam + 3 * np.arange(npt) + axis)
            values.append(np.full(npt, prior[axis]))
        lines.append(bone_rows)
        cols.append(n_cam + 3 * npt + segment_of)
        values.append(np.full(n_bone, -px_per_unit))
        lines.append(rows - nc + np.arange(nc))
        cols.append(6 * (nc - 1) + np.arange(nc))
        values.append(focal_weight * np.ones(nc))
        return csr_matrix((np.concatenate(values), (np.concatenate(lines),
                                                    np.concatenate(cols))), (rows, len(x)))

    fit = least_squares(residuals, x0, jac=jacobian, loss="soft_l1", f_scale=loss_px,
                        x_scale="jac", method="trf", tr_solver="lsmr", max_nfev=40)
    solved, pts, _, shifts = unpack(fit.x)
    full = np.full((len(points), 3), np.nan)
    full[index] = pts
    return solved, full, {c: float(d) for c, d in zip(clocks, shifts)}


def reprojection_rms(cam: Cam, points: np.ndarray, xy: np.ndarray) -> float:
    """RMS pixel distance between projected points (..., 3) and observed pixels (..., 2)."""
    d = np.linalg.norm(cam.project(points) - xy, axis=-1)
    d = d[np.isfinite(d)]
    return float(np.sqrt(np.mean(d ** 2))) if d.size else float("nan")
