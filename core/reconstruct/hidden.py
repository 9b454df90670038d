"""Lamps the front take hides, placed from the side takes and their segments' lengths.

A lamp the front cannot see (behind a crossing arm, the chin, the turned trunk) but a side take
can gets its forward and up offset from its axis lamp from that side take; what the front
would have given, its X, follows from the segment's length, on the side its motion, its
partner across the rigid trunk, or the front's held pixel says (place_hidden). A side camera
turned off its 90 degrees reads part of a lamp's X as forward, so the reading depends on the X
it is read at; both are linear in it, and X is solved with them together (reach_roots): read
once at the front's held X and then at the placed one, the old way, a wrong X fed back into
the reading (twist: a forearm pointing at the front camera was placed 0.19 m out, and read at
that X it seemed to point 0.09 m less forward, which held it there).
"""
from __future__ import annotations

import numpy as np

from .signs import PARTNER, trunk_expectation
from ..lamps import AXES, CHILDREN, LAMP_INDEX, LAMPS, TRUNK_LAMPS

#: The lamps on the limbs (fused.HEIGHT_AGREEMENT_M applies to them: the trunk moves too little
#: for a mis-sync to show).
LIMB_LAMPS = np.flatnonzero(~np.isin(LAMPS, TRUNK_LAMPS))
#: The centre-line lamps (head, neck) a front take hides keep its held or predicted X, within
#: the reach their segment's length leaves: from a length the X of a segment lying mostly along
#: the side's forward and up is ill-conditioned (a side take reading the torso 2 cm short puts
#: the neck 0.11 m beside the waist), and these lamps stay near the waist's vertical line.
#: Hard set (tools/bench_real_takes.py): twist 3.1/22.8 -> 2.8/20.2 degrees, the rest alike.
HELD_X_LAMPS = np.array([LAMP_INDEX[n] for n in ("head", "neck")])
#: While a lamp is hidden from the front, its sideways velocity fades by this factor per frame.
HIDDEN_VELOCITY_DECAY = 0.9


def place_hidden(points: np.ndarray, hidden: np.ndarray, forward: np.ndarray,
                 height: np.ndarray, offsets: np.ndarray, lengths: np.ndarray,
                 front_world: np.ndarray, slopes: np.ndarray | None = None) -> np.ndarray:
    """3D points for lamps the front take cannot see but a side take can, in place of NaN.

    Parents before children: the side take gives the hidden lamp's Y and Z, as its offset from
    its axis lamp where that take shows both (offsets, see fused.side_offsets), else from
    forward and height (fused.side_positions), read at its X in front_world; its X follows from
    its segment's length, on one side of its axis or the other, solved together with the
    readings where slopes (F, 15, 2) says how they change with it (fused.side_slopes: a side
    camera turned off 90 degrees reads a lamp's X as forward); without slopes, as read. The head
    and neck keep the front's X, within that reach (HELD_X_LAMPS). A shoulder or hip takes the
    side where the rigid trunk puts it (trunk_expectation: a trunk turned past 90 degrees
    carries the far shoulder across the neck), against its partner's position (seen, or placed
    before it); a trunk lamp whose partner is not known at all takes the side that continues its
    own motion across the image, a limb lamp the side that continues its motion relative to its
    axis lamp: a limb swings about its joint, so a hidden elbow stays outside its shoulder as
    the shoulder moves or is itself placed afresh; a limb lamp hidden since the take began, with
    no motion to continue, hangs nearest its axis' vertical line (the solved X offsets of a
    turned side camera need not lie on either side of the axis: walk, a foot hidden from the
    start). points (F, 15, 3) is returned with those lamps filled where possible.
    """
    seen = points.copy()
    points = points.copy()
    for s, (axis, child) in enumerate(zip(AXES, CHILDREN)):
        own = np.isfinite(offsets[:, s]).all(-1)
        dy = np.where(own, offsets[:, s, 0], forward[:, child] - points[:, axis, 1])
        dz = np.where(own, offsets[:, s, 1], height[:, child] - points[:, axis, 2])
        todo = hidden[:, child] & np.isfinite(points[:, axis]).all(-1) & np.isfinite(dy + dz)
        if not todo.any():
            continue
        read_at = front_world[:, child, 0] - points[:, axis, 0]
        k = np.zeros((len(points), 2)) if slopes is None else np.nan_to_num(slopes[:, child])
        shift = k * np.nan_to_num(read_at)[:, None]
        py, pz = dy - shift[:, 0], dz - shift[:, 1]                 # as read at X offset 0
        roots = reach_roots(py, pz, k, lengths[s])
        default = 1.0 if LAMPS[child].endswith(".L") else -1.0
        expected = trunk_expectation(seen, points, s, lengths[s])[:, 0] if s in PARTNER \
            else np.full(len(points), np.nan)
        if child in LIMB_LAMPS:     # it swings about its joint: continue its offset from it
            off = _continue_across(
                front_world[:, child, 0] - points[:, axis, 0], hidden[:, child], todo,
                np.zeros(len(points)), roots, 0.0, expected)
        elif child in HELD_X_LAMPS:     # near its axis' line: the front's X, within reach
            middle = 0.5 * (roots[:, 0] + roots[:, 1])
            off = np.clip(np.where(np.isfinite(read_at), read_at, middle), roots[:, 1], roots[:, 0])
        else:
            off = _continue_across(front_world[:, child, 0], hidden[:, child], todo,
                                   points[:, axis, 0], roots, default, expected) \
                - points[:, axis, 0]
        placed = np.stack([points[:, axis, 0] + off, points[:, axis, 1] + py + k[:, 0] * off,
                           points[:, axis, 2] + pz + k[:, 1] * off], -1)
        points[todo, child] = placed[todo]
    return points


def reach_roots(forward: np.ndarray, up: np.ndarray, slopes: np.ndarray, length: float
                ) -> np.ndarray:
    """The two X offsets (F, 2: the larger first) of a child from its axis at which it lies
    `length` from it, its offset forward and up being forward + slopes[:, 0] * x and
    up + slopes[:, 1] * x (each (F,); slopes (F, 2)); both the offset nearest the axis where
    no X reaches that length (the side take reads the segment longer than it is)."""
    a = 1.0 + slopes[:, 0] ** 2 + slopes[:, 1] ** 2
    b = 2.0 * (slopes[:, 0] * forward + slopes[:, 1] * up)
    c = forward ** 2 + up ** 2 - length ** 2
    half = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0)) / (2.0 * a)
    return np.stack([-b / (2.0 * a) + half, -b / (2.0 * a) - half], -1)


def _continue_across(seen_x: np.ndarray, hidden: np.ndarray, todo: np.ndarray,
                     axis_x: np.ndarray, roots: np.ndarray, default: float,
                     expected_x: np.ndarray) -> np.ndarray:
    """X of a lamp per frame: where seen, the front's; where placed (todo), the one of
    axis_x + roots (F, 2: the +X side's, the -X side's) nearest to expected_x where that is
    known, else to the lamp's motion continued (its velocity fading by HIDDEN_VELOCITY_DECAY
    per frame), else the one `default` says (+1: the +X side's, -1: the -X side's, 0: the one
    nearest axis_x)."""
    x = np.where(hidden, np.nan, seen_x)
    last, velocity = np.nan, 0.0
    for k in range(len(x)):
        if not hidden[k] and np.isfinite(x[k]):
            velocity = x[k] - last if np.isfinite(last) else 0.0
            last = x[k]
            continue
        if not todo[k]:
            continue
        options = axis_x[k] + roots[k]
        fallback = axis_x[k] if default == 0 else options[0 if default > 0 else 1]
        expected = expected_x[k] if np.isfinite(expected_x[k]) else \
            last + velocity if np.isfinite(last) else fallback
        x[k] = options[np.argmin(np.abs(options - expected))]
        velocity = HIDDEN_VELOCITY_DECAY * (x[k] - last if np.isfinite(last) else 0.0)
        last = x[k]
    return x
