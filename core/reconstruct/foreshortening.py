"""Foreshortening through the front camera, what the fused and front-only modes share.

Paper 3.9.2 in 3D: a segment's child lies on its pixel's ray at the segment's length from its
axis lamp, nearer the camera (the part in front) or farther (behind). A segment takes its
direction from 3D points where it has them (fused mode: depth read from the side takes) and
from foreshortening elsewhere, by a forward/back sign each mode finds its own way
(fused.fused_joints, front_only.front_only_joints); joints are then chained from the waist,
which stands on its pixel's ray, with every segment at its length.
"""
from __future__ import annotations

import numpy as np

from . import perspective
from ..lamps import AXES, CHILDREN, LAMP_INDEX
from .chain import chain_joints

#: Side-take depth is trusted where the segment's 3D length is within this share of its length.
DEPTH_AGREEMENT = 0.2
#: With final signs (directions_with_fallback), side depth on the other side of the image plane
#: is still used while it lies within this share of the segment's length of the plane (the
#: middle of the two foreshortened meetings): there the side take's own noise picks the side.
#: Without it the accuracy takes' fused p95 rose from 5.3 to 5.4 degrees (tools/bench_accuracy.py).
SIGN_SLACK = 0.05
#: With final signs, a side depth that keeps its segment's length only within DEPTH_AGREEMENT
#: is trusted less the more it is off: its direction is blended with the foreshortened one on
#: the same side, fully the side's up to BLEND_FROM of the length off, half at 0.2, none at
#: BLEND_TO (a bone stretched or shrunk by a side take showing another moment or performance).
#: On the hard set's different performances (tools/bench_real_takes.py) p95 18.1 -> 17.9
#: degrees, median 3.5 alike; 0.05-0.2 raised the single-performance takes' median 3.3 -> 3.7.
BLEND_FROM, BLEND_TO = 0.1, 0.3


def unit(v: np.ndarray) -> np.ndarray:
    """v scaled to unit length along its last axis (zero and NaN vectors unchanged)."""
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(norm > 0, norm, 1.0)


def frame_axes(up: np.ndarray, side: np.ndarray) -> np.ndarray:
    """Unit axes (..., 3, 3) as rows: up, side square to it, and their cross product."""
    up = unit(up)
    side = unit(side - (side * up).sum(-1, keepdims=True) * up)
    return np.stack([up, side, np.cross(up, side)], axis=-2)


def longest_lengths(flat: np.ndarray, percentile: float = 98.0) -> np.ndarray:
    """Robust base sizes: a high percentile of each segment's projected length over the take.

    A segment is seen at its full length whenever it lies in the image plane, so the longest
    projected lengths (not the first frame's) are its base size; a high percentile rather than
    the maximum ignores single-frame glitches.
    """
    lengths = np.linalg.norm(flat[:, CHILDREN] - flat[:, AXES], axis=-1)
    return np.nanpercentile(lengths, percentile, axis=0)


def foreshortened(front_xy: np.ndarray, view: perspective.View, axis_forward: np.ndarray,
                  lengths: np.ndarray, pinhole: bool = True
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per segment, the child on its pixel's ray at the segment's length from the axis.

    Paper 3.9.2 in 3D: the axis lamp sits at axis_forward (world Y) on its own ray; the child's
    ray meets the sphere of radius L around it twice, nearer the camera (the part in front)
    and farther (behind); where it passes farther than L, both are its point nearest the axis.
    pinhole: the camera's own rays (the axis' depth is known: fused mode); else rays parallel
    to the view axis through the child at the axis' depth, the paper's orthographic reading
    (front only: the pinhole's lopsided meetings would turn an error in the guessed depth or
    length into a lean). Returns the vectors from the axis to the nearer and the farther
    meeting, (F, 14, 3) each, and the forward-back angle in degrees (F, 14).
    """
    axis_points = perspective.front_to_world(view, front_xy[:, AXES], axis_forward)
    if pinhole:
        origin, ray = perspective.front_ray(view, front_xy[:, CHILDREN])
    else:
        origin = perspective.front_to_world(view, front_xy[:, CHILDREN], axis_forward)
        ray = np.broadcast_to([0.0, 1.0, 0.0], origin.shape)
    offset = origin - axis_points
    a = (ray * ray).sum(-1)
    middle = -(ray * offset).sum(-1) / a
    miss2 = ((offset + middle[..., None] * ray) ** 2).sum(-1)
    half = np.sqrt(np.maximum(lengths ** 2 - miss2, 0.0) / a)
    near, far = (offset + (middle + side)[..., None] * ray for side in (-half, half))
    angle = np.degrees(np.arcsin(np.clip(half * np.sqrt(a) / np.maximum(lengths, 1e-9), 0, 1)))
    return near, far, angle


def nearer_than_middle(points: np.ndarray, near: np.ndarray, far: np.ndarray) -> np.ndarray:
    """How far each segment's child lies on the near side of the middle of its two
    foreshortened meetings (near, far), metres, (F, 14): the side depth of points (F, 15, 3)
    says the nearer meeting where positive, the farther where negative; NaN where a side take
    gives no depth of the segment."""
    return 0.5 * (near[..., 1] + far[..., 1]) - (points[:, CHILDREN, 1] - points[:, AXES, 1])


def directions_with_fallback(points: np.ndarray, near: np.ndarray, far: np.ndarray,
                             signs: np.ndarray, lengths: np.ndarray, signs_final: bool = False
                             ) -> tuple[np.ndarray, np.ndarray]:
    """Unit direction of every segment, and where it came from the side takes' depth.

    A segment takes its direction from the 3D points where both its lamps have depth and the
    points keep the segment's length (within DEPTH_AGREEMENT of it: a side take that lost or
    swapped a lamp breaks the bone). Elsewhere it comes from foreshortening (near, far: see
    foreshortened): the meeting whose depth is nearer the side take's where that is known,
    else by `signs` (+1 in front: the nearer meeting, -1 the farther, 0 midway). signs_final:
    the signs were chosen with the side depth already (signs.consistent_signs), so side depth
    on the other side of the image plane (beyond SIGN_SLACK) is not used, foreshortening
    follows `signs` alone, and a side depth off its length is blended with it (BLEND_FROM).
    Returns (directions (F, 14, 3), measured (F, 14)).
    """
    measured_vec = points[:, CHILDREN] - points[:, AXES]
    known = np.isfinite(measured_vec).all(-1)
    length = np.linalg.norm(np.nan_to_num(measured_vec), axis=-1)
    measured = known & (np.abs(length - lengths) <= DEPTH_AGREEMENT * lengths)
    side_depth = measured_vec[..., 1]
    nearer = np.abs(near[..., 1] - side_depth) <= np.abs(far[..., 1] - side_depth)
    by_sign = np.where((signs > 0)[..., None], near,
                       np.where((signs < 0)[..., None], far, 0.5 * (near + far)))
    if signs_final:
        # the side on which the side depth lies (either, where the two meetings coincide)
        off = nearer_than_middle(points, near, far)
        measured &= (np.sign(off) * signs >= 0) | (far[..., 1] <= near[..., 1]) \
            | (np.abs(off) <= SIGN_SLACK * lengths)
        guessed = by_sign
        off_length = np.abs(length - lengths) / lengths
        weight = np.clip((BLEND_TO - off_length) / (BLEND_TO - BLEND_FROM), 0.0, 1.0)[..., None]
        measured_vec = weight * unit(np.nan_to_num(measured_vec)) + (1 - weight) * unit(by_sign)
    else:
        guessed = np.where(known[..., None], np.where(nearer[..., None], near, far), by_sign)
    return unit(np.where(measured[..., None], measured_vec, guessed)), measured


def joints_from_segments(front_xy: np.ndarray, view: perspective.View, points: np.ndarray,
                         near: np.ndarray, far: np.ndarray, signs: np.ndarray,
                         lengths: np.ndarray, root_forward: np.ndarray,
                         signs_final: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Joints per front frame, (F, 15, 3), and where a segment came from side-take depth.

    Each segment's direction comes from directions_with_fallback (points (F, 15, 3), NaN where
    a lamp has no depth; near, far: see foreshortened; signs (F, 14)); joints are chained from
    the waist, on its front pixel's ray at world Y root_forward (F,), with the segments at
    `lengths` (14,); signs_final: see directions_with_fallback. Returns (joints, measured
    (F, 14) bool).
    """
    directions, measured = directions_with_fallback(points, near, far, signs, lengths,
                                                    signs_final)
    waist = LAMP_INDEX["waist"]
    root = perspective.front_to_world(view, front_xy[:, waist], root_forward)
    return chain_joints(root, directions, lengths), measured
