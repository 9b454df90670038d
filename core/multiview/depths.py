"""Lamps seen by one camera only: every depth along its ray fitted at once.

rays.fill_single_view places each such lamp on its ray one bone at a time, at its length from
its parent; where the bone lies across the ray the depth is ill-conditioned (a length 1% long
puts a forearm 8 degrees out of the plane). fit_depths refines all of them together, one
unknown per lamp-frame (the distance along its ray), against every segment it belongs to (its
parent's and its children's, SEGMENTS at their lengths), the torso's distances that do not
change with the pose (TORSO_PAIRS, from the frames where both lamps were triangulated, else
their mirror's) and its acceleration over three frames (the motion is smooth where a bone is
across the ray and well placed on either side of it). The lamps triangulated by two cameras or
more are held; a scipy.optimize.least_squares over the depths with an exact sparse Jacobian.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import coo_matrix

from ..lamps import AXES, CHILDREN, LAMP_INDEX

#: A segment's length may differ from its median by this share of it (one standard deviation).
LENGTH_SIGMA = 0.015
#: The same for the torso's fixed distances (shoulders and hips shift a little with the arms
#: and legs).
TORSO_SIGMA = 0.06
#: A lamp's acceleration over three frames, one standard deviation, as a share of the torso's
#: length per frame squared.
ACCELERATION_SIGMA = 0.01
#: Pairs of torso lamps whose distance stays about the same in any pose (not the segments:
#: those are held by their own terms): across the shoulders and the hips, each shoulder to the
#: waist and the same side's hip, each hip to the neck.
TORSO_PAIRS: tuple[tuple[str, str], ...] = (
    ("shoulder.R", "shoulder.L"), ("hip.R", "hip.L"),
    ("shoulder.R", "waist"), ("shoulder.L", "waist"),
    ("shoulder.R", "hip.R"), ("shoulder.L", "hip.L"),
    ("hip.R", "neck"), ("hip.L", "neck"),
)


def single_rays(cams: list, xy: list[np.ndarray], weights: list[np.ndarray],
                seen: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(origin, direction), each (F, 15, 3), of the ray of every lamp-frame seen by exactly one
    camera (seen (F, 15)), NaN elsewhere."""
    origin = np.full(seen.shape + (3,), np.nan)
    ray = np.full(seen.shape + (3,), np.nan)
    for cam, p, w in zip(cams, xy, weights):
        mine = (seen == 1) & (w > 0) & np.isfinite(p[..., 0])
        origin[mine] = cam.position
        ray[mine] = cam.rays(p[mine])
    return origin, ray


def _mirror(name: str) -> str:
    return name[:-1] + ("L" if name.endswith("R") else "R") if name[-2:] in (".R", ".L") else name


def pair_distances(points: np.ndarray, pairs: list[tuple[int, int]]) -> np.ndarray:
    """Each pair's median distance over the frames where both its lamps are known (points
    (F, 15, 3)), its mirror pair's where it never was (NaN if neither was)."""
    def median(i, j):
        d = np.linalg.norm(points[:, i] - points[:, j], axis=-1)
        return np.nanmedian(d) if np.isfinite(d).any() else np.nan
    from ..lamps import LAMPS
    out = np.array([median(i, j) for i, j in pairs])
    for k, (i, j) in enumerate(pairs):
        if not np.isfinite(out[k]):
            mi, mj = LAMP_INDEX[_mirror(LAMPS[i])], LAMP_INDEX[_mirror(LAMPS[j])]
            out[k] = median(mi, mj)
    return out


def fit_depths(points: np.ndarray, triangulated: np.ndarray, origin: np.ndarray,
               ray: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Points (F, 15, 3) with every lamp-frame that has a ray (origin, ray (F, 15, 3), NaN
    elsewhere: single_rays) moved along it to the depth that best keeps its segments at
    `lengths` (14,), the torso's TORSO_PAIRS at their distances in `triangulated` (the points
    two cameras or more placed, NaN elsewhere) and its acceleration small. points: every lamp
    placed (rays.fill_single_view, then rays.interpolate_unseen): the start, and the held
    lamps."""
    var = np.isfinite(ray).all(-1) & np.isfinite(points).all(-1)
    if not var.any():
        return points
    index = np.full(var.shape, -1)
    index[var] = np.arange(var.sum())
    d = np.where(var[..., None], ray, 0.0)
    o = np.where(var[..., None], origin, 0.0)
    start = ((points - o) * d).sum(-1)[var]
    torso = float(lengths[0]) if np.isfinite(lengths[0]) else np.nanmedian(lengths)
    pairs = [(LAMP_INDEX[a], LAMP_INDEX[b]) for a, b in TORSO_PAIRS]
    distances = pair_distances(triangulated, pairs)
    links = ([(c, a, L, LENGTH_SIGMA * L) for c, a, L in zip(CHILDREN, AXES, lengths)]
             + [(i, j, D, TORSO_SIGMA * D) for (i, j), D in zip(pairs, distances)])
    links = [link for link in links if np.isfinite(link[2]) and link[2] > 0]
    frames = np.arange(len(points))
    terms = []                                # (frames, lamp i, lamp j, length, sigma)
    for i, j, L, sigma in links:
        f = frames[(var[:, i] | var[:, j]) & np.isfinite(points[:, i]).all(-1)
                   & np.isfinite(points[:, j]).all(-1)]
        terms.append((f, i, j, L, sigma))
    acc_sigma = ACCELERATION_SIGMA * torso
    mid = var[1:-1] | var[:-2] | var[2:]
    known = np.isfinite(points).all(-1)
    mid &= known[1:-1] & known[:-2] & known[2:]
    acc_f, acc_l = np.nonzero(mid)
    acc_f = acc_f + 1

    def placed(s):
        p = points.copy()
        p[var] = origin[var] + s[:, None] * ray[var]
        return p

    def residuals(s):
        p = placed(s)
        out = [(np.linalg.norm(p[f, i] - p[f, j], axis=-1) - L) / sigma
               for f, i, j, L, sigma in terms]
        acc = (p[acc_f - 1, acc_l] - 2 * p[acc_f, acc_l] + p[acc_f + 1, acc_l]) / acc_sigma
        return np.concatenate(out + [acc.ravel()])

    def jacobian(s):
        p = placed(s)
        rows, cols, vals, row = [], [], [], 0
        for f, i, j, L, sigma in terms:
            u = p[f, i] - p[f, j]
            u /= np.maximum(np.linalg.norm(u, axis=-1, keepdims=True), 1e-12)
            r = row + np.arange(len(f))
            for lamp, sign in ((i, 1.0), (j, -1.0)):
                c = index[f, lamp]
                ok = c >= 0
                rows.append(r[ok])
                cols.append(c[ok])
                vals.append(sign * (u[ok] * d[f[ok], lamp]).sum(-1) / sigma)
            row += len(f)
        r = row + 3 * np.arange(len(acc_f))
        for shift, weight in ((-1, 1.0), (0, -2.0), (1, 1.0)):
            c = index[acc_f + shift, acc_l]
            ok = c >= 0
            for axis in range(3):
                rows.append(r[ok] + axis)
                cols.append(c[ok])
                vals.append(weight * d[acc_f[ok] + shift, acc_l[ok], axis] / acc_sigma)
        return coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(row + 3 * len(acc_f), len(start))).tocsr()

    fit = least_squares(residuals, start, jac=jacobian, method="trf", loss="soft_l1",
                        x_scale="jac", max_nfev=50)
    return placed(fit.x)
