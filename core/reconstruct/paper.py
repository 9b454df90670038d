"""The paper's method exactly (the paper mode): from the paper's angles to 3D joints, in metres.

Base sizes are the base frame's segment lengths in the front view (3.7). Each segment's
direction is rebuilt from its front-view vector (the left-right part) and its forward-back
angle (3.9.2, orthographic foreshortening) with the sign from the side takes (3.10): out of the
image plane by base length * sin(t), toward the camera when the part is in front of the body.
Joints are then chained from the waist with every segment at its base size, so the skeleton
keeps its lengths; the body's root reads no depth.

World frame (docs/DESIGN.md): Z up, the subject faces -Y, +X is the subject's left. The front
camera looks along +Y, so image x is world +X, image y is world -Z and toward the camera is
world -Y.
"""
from __future__ import annotations

import numpy as np

from . import sync
from .angles import base_sizes, forward_back_angles, segment_vectors
from .chain import chain_joints
from .signs import forward_signs
from ..lamps import LAMP_INDEX
from .perspective import ANKLE_HEIGHT_FRACTION, HEAD_TO_ANKLE_FRACTION


def pixels_per_metre(base_xy: np.ndarray, subject_height: float) -> float:
    """Scale of the front view's base frame, from the head-to-ankles span and the height."""
    head = base_xy[LAMP_INDEX["head"]]
    ankles = base_xy[[LAMP_INDEX["ankle.R"], LAMP_INDEX["ankle.L"]]].mean(axis=0)
    return float(np.linalg.norm(ankles - head)) / (HEAD_TO_ANKLE_FRACTION * subject_height)


def segment_directions(xy: np.ndarray, sizes: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """Unit world direction of every segment per frame, (F, 14, 3).

    xy (F, 15, 2) front positions, sizes (14,) base lengths in pixels, signs (F, 14) +1 in front
    of the body, -1 behind. A segment longer than its base lies in the image plane.
    """
    v = segment_vectors(xy)
    length2 = (v * v).sum(axis=-1)
    depth = np.sqrt(np.maximum(sizes * sizes - length2, 0.0))
    world = np.stack([v[..., 0], -signs * depth, -v[..., 1]], axis=-1)
    norm = np.linalg.norm(world, axis=-1, keepdims=True)
    return world / np.where(norm > 0, norm, 1.0)


def root_positions(xy: np.ndarray, base_xy: np.ndarray, ppm: float,
                   subject_height: float) -> np.ndarray:
    """World position of the waist per frame from its front-view position, (F, 3).

    X = 0 at the base frame's waist, Z measured up from the floor under the base frame's ankles;
    depth (Y) is 0: the paper reads no depth for the body's root.
    """
    waist = LAMP_INDEX["waist"]
    ankles_y = base_xy[[LAMP_INDEX["ankle.R"], LAMP_INDEX["ankle.L"]], 1].mean()
    floor_y = ankles_y + ANKLE_HEIGHT_FRACTION * subject_height * ppm
    x = (xy[:, waist, 0] - base_xy[waist, 0]) / ppm
    z = (floor_y - xy[:, waist, 1]) / ppm
    return np.stack([x, np.zeros_like(x), z], axis=-1)


def paper_joints(front_xy: np.ndarray, side_xy: dict[str, np.ndarray],
                 maps: dict[str, np.ndarray], base_frame: int, subject_height: float) -> dict:
    """3D joints per front frame by the paper's method.

    front_xy (F, 15, 2): the front take's positions, every lamp known (held where unseen);
    side_xy: "left" and "right" -> that take's positions; maps: "left" and "right" -> the side
    frame of every front frame (sync.sync_map). Scaled to metres from subject_height, the
    head-to-ankles span of the base frame.

    Returns a dict with joints (F, 15, 3), pixels_per_metre, signs (F, 14) and
    forward_back_degrees (F, 14, signed).
    """
    base = front_xy[base_frame]
    sizes = base_sizes(base)
    ppm = pixels_per_metre(base, subject_height)
    fb = forward_back_angles(front_xy, sizes)
    offsets = {v: sync.forward_offsets(side_xy[v], v) for v in ("left", "right")}
    signs = forward_signs(fb, offsets, maps)
    directions = segment_directions(front_xy, sizes, signs)
    root = root_positions(front_xy, base, ppm, subject_height)
    joints = chain_joints(root, directions, sizes / ppm)
    return {"joints": joints, "pixels_per_metre": ppm, "signs": signs,
            "forward_back_degrees": fb * signs}
