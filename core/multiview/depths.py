"""Lamps seen by one camera only: every depth along its ray fitted at once (and the lamps no
camera saw, anywhere).

rays.fill_single_view places each such lamp on its ray one bone at a time, at its length from
its parent; where the bone lies across the ray the depth is ill-conditioned (a length 1% long
puts a forearm 8 degrees out of the plane). fit_depths refines all of them together, one
unknown per lamp-frame (the distance along its ray), against every segment it belongs to (its
parent's and its children's, SEGMENTS at their lengths), the torso's distances that do not
change with the pose (TORSO_PAIRS, from the frames where both lamps were triangulated, else
their mirror's) and its acceleration over three frames relative to its parent (the motion is
smooth where a bone is across the ray and well placed on either side of it). A lamp-frame no
camera saw (interpolated in time by rays.interpolate_unseen) has three unknowns, its
position, held by the same terms. The lamps triangulated by two cameras or more are held; a
scipy.optimize.least_squares over the unknowns with an exact sparse Jacobian.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import coo_matrix

from .torso import TORSO_PAIR_INDEX, pair_distances
from ..lamps import AXES, CHILDREN, LAMPS

#: A segment's length may differ from its median by this share of it (one standard deviation).
LENGTH_SIGMA = 0.015
#: The same for the torso's fixed distances (shoulders and hips shift a little with the arms
#: and legs).
TORSO_SIGMA = 0.06
#: A lamp's acceleration over three frames relative to its parent (the whole body's, a jump's,
#: cancels), one standard deviation, as a share of the torso's length per frame squared.
ACCELERATION_SIGMA = 0.008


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


def fit_depths(points: np.ndarray, triangulated: np.ndarray, origin: np.ndarray,
               ray: np.ndarray, lengths: np.ndarray, free: np.ndarray | None = None
               ) -> np.ndarray:
    """Points (F, 15, 3) with every lamp-frame that has a ray (origin, ray (F, 15, 3), NaN
    elsewhere: single_rays) moved along it, and every one in `free` (F, 15) (no camera saw it)
    moved anywhere, to where they best keep their segments at `lengths` (14,), the torso's
    TORSO_PAIRS at their distances in `triangulated` (the points two cameras or more placed,
    NaN elsewhere) and their acceleration relative to their parent small. points: every lamp
    placed (rays.fill_single_view, then rays.interpolate_unseen): the start, and the held
    lamps."""
    known = np.isfinite(points).all(-1)
    on_ray = np.isfinite(ray).all(-1) & known
    loose = (np.zeros_like(known) if free is None else free) & known & ~on_ray
    var = on_ray | loose
    if not var.any():
        return points
    basis = np.zeros(points.shape + (3,))        # (F, 15, 3 axes, 3 unknowns)
    basis[on_ray, :, 0] = ray[on_ray]
    basis[loose] = np.eye(3)
    count = np.where(on_ray, 1, np.where(loose, 3, 0))
    first = np.cumsum(count).reshape(count.shape) - count
    column = np.where(np.arange(3) < count[..., None], first[..., None] + np.arange(3), -1)
    base = np.where(on_ray[..., None], origin, points)
    start = np.zeros(int(count.sum()))
    start[first[on_ray]] = ((points - base) * basis[..., 0])[on_ray].sum(-1)
    measured = lengths[np.isfinite(lengths)]
    torso = float(lengths[0] if np.isfinite(lengths[0]) else
                  np.median(measured) if measured.size else np.nan)
    pairs = TORSO_PAIR_INDEX
    distances = pair_distances(triangulated, pairs)
    links = ([(c, a, L, LENGTH_SIGMA * L) for c, a, L in zip(CHILDREN, AXES, lengths)]
             + [(i, j, D, TORSO_SIGMA * D) for (i, j), D in zip(pairs, distances)])
    frames = np.arange(len(points))
    terms = [(frames[(var[:, i] | var[:, j]) & known[:, i] & known[:, j]], i, j, L, sigma)
             for i, j, L, sigma in links if np.isfinite(L) and L > 0]
    acc_sigma = ACCELERATION_SIGMA * torso
    mid = (var[1:-1] | var[:-2] | var[2:]) & known[1:-1] & known[:-2] & known[2:]
    acc_f, acc_l = np.nonzero(mid)
    acc_f = acc_f + 1
    parent_of = np.full(len(LAMPS), -1)
    parent_of[CHILDREN] = AXES
    acc_p = np.maximum(parent_of[acc_l], 0)
    rel = (parent_of[acc_l] >= 0) & known[acc_f - 1, acc_p] & known[acc_f, acc_p] \
        & known[acc_f + 1, acc_p]             # relative to a parent known in all three frames

    def placed(x):
        p = points.copy()
        c = column[var]
        p[var] = base[var] + np.einsum("nak,nk->na", basis[var], np.where(c >= 0, x[c], 0.0))
        return p

    def residuals(x):
        p = placed(x)
        out = [(np.linalg.norm(p[f, i] - p[f, j], axis=-1) - L) / sigma
               for f, i, j, L, sigma in terms]
        acc = p[acc_f - 1, acc_l] - 2 * p[acc_f, acc_l] + p[acc_f + 1, acc_l]
        acc -= np.where(rel[:, None], p[acc_f - 1, acc_p] - 2 * p[acc_f, acc_p]
                        + p[acc_f + 1, acc_p], 0.0)     # an unknown parent: no NaN
        acc /= acc_sigma
        return np.concatenate(out + [acc.ravel()])

    def jacobian(x):
        p = placed(x)
        rows, cols, vals, row = [], [], [], 0

        def add(r, f, lamp, value):             # value (N, 3): d residual / d position
            for k in range(3):
                c = column[f, lamp, k]
                ok = c >= 0
                rows.append(r[ok])
                cols.append(c[ok])
                vals.append((value[ok] * basis[f[ok], lamp[ok], :, k]).sum(-1))

        for f, i, j, L, sigma in terms:
            u = p[f, i] - p[f, j]
            u /= np.maximum(np.linalg.norm(u, axis=-1, keepdims=True), 1e-12) * sigma
            r = row + np.arange(len(f))
            add(r, f, np.full(len(f), i), u)
            add(r, f, np.full(len(f), j), -u)
            row += len(f)
        for axis in range(3):
            unit = np.zeros((len(acc_f), 3))
            unit[:, axis] = 1.0 / acc_sigma
            r = row + 3 * np.arange(len(acc_f)) + axis
            for shift, weight in ((-1, 1.0), (0, -2.0), (1, 1.0)):
                add(r, acc_f + shift, acc_l, weight * unit)
                add(r[rel], acc_f[rel] + shift, acc_p[rel], -weight * unit[rel])
        return coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(row + 3 * len(acc_f), len(start))).tocsr()

    if not np.isfinite(acc_sigma) or not (len(acc_f) or any(len(t[0]) for t in terms)):
        return points                                               # nothing holds them
    fit = least_squares(residuals, start, jac=jacobian, method="trf", loss="soft_l1",
                        x_scale="jac", max_nfev=50)
    return placed(fit.x)
