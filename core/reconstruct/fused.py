"""3D joints from the three takes fused (the default mode).

After the time warp, each lamp's forward-back position is read directly from the side take that
sees it best (the left take for left-side lamps, the right take for the right side, both for the
centre line; the far take where the near one misses a lamp), scaled to metres through that
view's pinhole model, and fused with the front take's left-right and height coordinates,
through the front camera's pinhole model, into 3D points. Segments whose lamps a side take does
not show at that moment fall back to foreshortening (paper 3.9.2) through the pinhole: the child
on its pixel's ray at the segment's length from the axis, in front or behind as the side takes
say (paper 3.10), as its child's own side depth says where a side take hides only its axis, and
for a shoulder or hip as the rigid trunk holds it. A lamp the front take does not see is placed
from its side take (its offset from its axis lamp there) and its bone's length, on the side of
its axis where the rigid trunk (shoulders, hips) or its own motion relative to its axis (limbs)
puts it, its X solved together with the side reading it changes (hidden.py), and its segment
is foreshortened along that placed direction, not from the front's held pixel (but the hips').
The skeleton keeps constant bone lengths: each segment's direction is
taken from the points and its length is the median of its measured 3D lengths, at most the
front's own estimate of it, its longest projection (LENGTH_CAP). A limb lamp's side depth is
used only where that side take reads its height as the front does (HEIGHT_AGREEMENT_M): where
they disagree the take shows another moment (mis-synced, or a different performance's arm),
and the segment falls back to foreshortening. A side take's depth also says on which side of
the image plane each segment lies (signs.py): a shoulder or hip no side take shows at a moment
takes the rigid trunk's; the readings are taken together over time (consistent_signs), so a
few frames of another performance's arm on the other side are outvoted and their depth is not
used. What each side
take was trusted with, per segment and frame, is returned (side_trust) for the report.
"""
from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np

from . import perspective, sync
from .azimuth import side_azimuth
from .carry import carried_track
from .angles import base_sizes
from .foreshortening import (foreshortened, joints_from_segments, longest_lengths,
                             nearer_than_middle)
from .hidden import LIMB_LAMPS, place_hidden
from .signs import (SIGN_MIN_DEGREES, TRUNK_SEGMENTS, consistent_signs, crossings,
                    forward_signs, lone_child_signs, trunk_signs)
from ..lamps import (AXES, CHILDREN, INTERPOLATED, LAMP_INDEX, LAMPS, MEASURED, MISSING,
                     SEGMENTS, SIDE_VIEW_OF, SPLIT)

#: Half-width (front frames) of the moving average that smooths the time warp before it is used
#: at sub-frame precision.
WARP_SMOOTHING = 3
#: A segment's length is at most this multiple of the front's own estimate of it (its longest
#: projected length: the segment seen in its image plane): an error in a side take's depth
#: (a lamp mis-synced or lost there, another performance's pose) only ever lengthens a bone,
#: and a bone too long foreshortens into depth it does not have.
LENGTH_CAP = 1.0
#: A limb lamp's depth is taken from a side take only where that take reads its height within
#: this many metres of the front's: elsewhere it shows another moment (mis-synced, or a
#: different performance's arm), and the segment falls back to foreshortening.
HEIGHT_AGREEMENT_M = 0.10
#: Where neither side take shows the neck (behind the near shoulder) or the waist (behind the
#: near hip), each take carries it by a partner seen with it at most this many seconds away.
SIDE_CARRY_S = 2.0
SIDE_CARRIED = ("neck", "waist")
#: The hips keep foreshortening from their held front pixel where the front misses them
#: (placed_foreshortening): a hip sits ~0.12 m from the waist and moves rigidly with it, so
#: the tracker's held or predicted pixel stays near, while the side takes' depth of waist and
#: hip, a few centimetres apart, is within their offsets from each other (walk: 0.1-0.25 m).
HELD_PIXEL_SEGMENTS = np.array([seg.child in ("hip.L", "hip.R") for seg in SEGMENTS])


def smooth_warp(path: np.ndarray, half: int = WARP_SMOOTHING) -> np.ndarray:
    """The time warp as a smooth, non-decreasing map to fractional side frames, (F,) float."""
    if len(path) < 3:
        return path.astype(float)
    kernel = np.ones(2 * half + 1) / (2 * half + 1)
    padded = np.pad(path.astype(float), half, mode="edge")
    return np.maximum.accumulate(np.convolve(padded, kernel, mode="valid"))


def sample(xy: np.ndarray, state: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Lamp positions (F, 15, 2) at fractional frames `at`, linear between the two frames around.

    Only seen or interpolated positions are used; NaN where either neighbour is unknown.
    """
    good = np.isin(state, (MEASURED, SPLIT, INTERPOLATED))
    known = np.where(good[..., None], xy, np.nan)
    at = np.clip(at, 0, len(xy) - 1)
    low = np.floor(at).astype(int)
    high = np.minimum(low + 1, len(xy) - 1)
    w = (at - low)[:, None, None]
    return (1 - w) * known[low] + w * known[high]


def side_readings(front_world: np.ndarray, sides: dict, views: dict, warps: dict,
                  carried: dict | None = None) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """World Y and Z of every lamp per front frame as each side take reads it: view ->
    (forward (F, 15), height (F, 15)), NaN where unseen. front_world gives each lamp's lateral
    X, which sets its distance to a side camera; warps: view -> fractional side frame per front
    frame (smooth_warp). carried: view -> the track with hidden lamps carried by partners
    (carry.carried_track), read for the SIDE_CARRIED lamps where neither side take sees them."""
    xy = {v: sample(sides[v].xy, sides[v].state, warps[v]) for v in ("left", "right")}
    if carried is not None:
        lamps = [LAMP_INDEX[n] for n in SIDE_CARRIED]
        neither = np.isnan(xy["left"][:, lamps, 0]) & np.isnan(xy["right"][:, lamps, 0])
        for view in xy:
            filled = sample(carried[view].xy, carried[view].state, warps[view])[:, lamps]
            xy[view][:, lamps] = np.where(neither[..., None], filled, xy[view][:, lamps])
    readings = {}
    for view in ("left", "right"):
        lateral = front_world[..., 0]
        readings[view] = (perspective.side_forward(views[view], view, xy[view], lateral),
                          perspective.side_height(views[view], xy[view], lateral, view))
    return readings


def side_slopes(front_world: np.ndarray, sides: dict, views: dict, warps: dict,
                carried: dict | None = None) -> np.ndarray:
    """(F, 15, 2): how each lamp's side reading of forward and height (side_positions) changes
    per metre of its lateral X (they are linear in it)."""
    shifted = front_world.copy()
    shifted[..., 0] += 1.0
    at = np.stack(side_positions(side_readings(front_world, sides, views, warps, carried)), -1)
    moved = np.stack(side_positions(side_readings(shifted, sides, views, warps, carried)), -1)
    return moved - at


def side_positions(readings: dict) -> tuple[np.ndarray, np.ndarray]:
    """World Y and Z of every lamp per front frame from the side takes, (F, 15) each.

    NaN where unseen (readings: see side_readings; which view reads a lamp: _combine).
    """
    lamps = np.arange(len(LAMPS))
    forward, height = (_combine({v: readings[v][k] for v in readings}, lamps) for k in (0, 1))
    return forward, height


def side_offsets(readings: dict) -> np.ndarray:
    """Each segment's child relative to its axis, forward and up, as one side take sees both
    lamps (which take: _combine, for the child), (F, 14, 2); NaN where no take shows both.
    Free of the offsets between views."""
    return np.stack([_combine({v: readings[v][k][:, CHILDREN] - readings[v][k][:, AXES]
                               for v in readings}, CHILDREN) for k in (0, 1)], axis=-1)


def _combine(per_view: dict[str, np.ndarray], lamps: np.ndarray) -> np.ndarray:
    """One array (F, n) from both side views' readings (F, n) of `lamps` (n,): a limb lamp's
    from the view on its side, else (hidden there, or out of its frame) the far view's, which
    may see it past the body; a centre-line lamp's averaged over both. NaN where neither view
    reads it."""
    names = [LAMPS[i] for i in lamps]
    limb = np.array([name.endswith((".L", ".R")) for name in names])
    on_left = np.array([SIDE_VIEW_OF[name] == "left" for name in names])
    left, right = per_view["left"], per_view["right"]
    own, far = np.where(on_left, left, right), np.where(on_left, right, left)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a centre lamp neither side sees
        both = np.nanmean([left, right], axis=0)
    return np.where(limb, np.where(np.isfinite(own), own, far), both)


def place_hidden_waist(front_xy: np.ndarray, hidden: np.ndarray, forward: np.ndarray,
                       height: np.ndarray, front: perspective.View
                       ) -> tuple[np.ndarray, np.ndarray]:
    """The waist, the root every segment hangs from, where the front take hides it (behind
    the thighs in a squat) but the side takes read its forward and height: its X from the
    hips' midpoint where the front sees both, else from its held front pixel; put back into
    the front image (perspective.front_pixels) and counted as seen. Returns (front_xy,
    hidden), copied where changed."""
    w, hips = LAMP_INDEX["waist"], [LAMP_INDEX["hip.R"], LAMP_INDEX["hip.L"]]
    todo = hidden[:, w] & np.isfinite(forward[:, w]) & np.isfinite(height[:, w])
    if not todo.any():
        return front_xy, hidden
    held_x = perspective.front_to_world(front, front_xy[:, w], forward[:, w])[:, 0]
    hip_x = perspective.front_to_world(front, front_xy[:, hips],
                                       np.repeat(forward[:, w, None], 2, axis=1))[..., 0]
    both = ~hidden[:, hips].any(-1)
    x = np.where(both, hip_x.mean(-1), held_x)
    point = np.stack([x, forward[:, w], height[:, w]], axis=-1)
    front_xy, hidden = front_xy.copy(), hidden.copy()
    front_xy[todo, w] = perspective.front_pixels(front, point[todo])
    hidden[todo, w] = False
    return front_xy, hidden


def side_sources(readings: dict) -> dict[str, np.ndarray]:
    """Per side view, (F, 14) bool: the frames where that take's reading of each segment's child
    is the one _combine takes (a limb lamp: its own side's, else the far one's; a centre-line
    lamp: both, where each reads it)."""
    names = [LAMPS[i] for i in CHILDREN]
    limb = np.array([name.endswith((".L", ".R")) for name in names])
    on_left = np.array([SIDE_VIEW_OF[name] == "left" for name in names])
    reads = {v: np.isfinite(readings[v][0][:, CHILDREN]) for v in ("left", "right")}
    own = np.where(on_left, reads["left"], reads["right"])
    left = np.where(limb, np.where(on_left, reads["left"], reads["left"] & ~own), reads["left"])
    right = np.where(limb, np.where(on_left, reads["right"] & ~own, reads["right"]),
                     reads["right"])
    return {"left": left, "right": right}


def side_trust(sources: dict, measured: np.ndarray, side_signs: np.ndarray,
               interval_signs: np.ndarray, evidence: np.ndarray, signs: np.ndarray
               ) -> dict[str, dict[str, np.ndarray]]:
    """How far each side take was trusted, per view: "depth" (F, 14), the frames whose segment
    direction is that take's depth (measured, read from that take: side_sources); "sign"
    (F, 14), the frames foreshortened on the side that take says: its depth's side of the
    image plane (side_signs: +1, -1, 0 where its depth is unknown) where it reads one, else its
    sign between crossings (interval_signs where evidence: the take of the child's side,
    signs.forward_signs), where the final `signs` kept it."""
    out = {}
    read = side_signs != 0
    for view, source in sources.items():
        own = np.array([SIDE_VIEW_OF[LAMPS[c]] == view for c in CHILDREN])
        by_depth = read & source & (side_signs == signs)
        by_interval = ~read & evidence & own & (interval_signs == signs)
        out[view] = {"depth": measured & source, "sign": ~measured & (by_depth | by_interval)}
    return out


def sign_evidence(fb_degrees: np.ndarray, offsets: dict[str, np.ndarray],
                  maps: dict[str, np.ndarray]) -> np.ndarray:
    """(F, 14) bool: whether the side take that reads a segment's sign (signs.forward_signs)
    shows it, at SIGN_MIN_DEGREES or more, somewhere between the crossings around each frame."""
    frames = fb_degrees.shape[0]
    out = np.zeros((frames, len(SEGMENTS)), bool)
    for s, (segment, events) in enumerate(zip(SEGMENTS, crossings(fb_degrees))):
        view = SIDE_VIEW_OF[segment.child]
        usable = np.isfinite(offsets[view][maps[view], s]) \
            & (fb_degrees[:, s] >= SIGN_MIN_DEGREES)
        bounds = np.concatenate([[0], events, [frames]])
        for a, b in zip(bounds[:-1], bounds[1:]):
            out[a:b, s] = usable[a:b].any()
    return out


def robust_lengths(points: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Median 3D length of each segment over the frames where both its lamps are known, (14,),
    at most LENGTH_CAP times fallback (the front's own estimate, used where none is known)."""
    lengths = np.linalg.norm(points[:, CHILDREN] - points[:, AXES], axis=-1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # a segment never known
        median = np.nanmedian(lengths, axis=0)
    return np.minimum(np.where(np.isfinite(median), median, fallback), LENGTH_CAP * fallback)


def height_disagrees(points: np.ndarray, height: np.ndarray) -> np.ndarray:
    """(F, 15) bool: limb lamps (LIMB_LAMPS) whose height a side take reads (height, world Z)
    more than HEIGHT_AGREEMENT_M from the front's (points (F, 15, 3))."""
    out = np.zeros(height.shape, bool)
    with np.errstate(invalid="ignore"):
        out[:, LIMB_LAMPS] = np.abs(height[:, LIMB_LAMPS] - points[:, LIMB_LAMPS, 2]) \
            > HEIGHT_AGREEMENT_M
    return out


def _fill(values: np.ndarray) -> np.ndarray:
    """Unknown entries of a 1-D series filled by linear interpolation (held at the ends)."""
    known = np.isfinite(values)
    if not known.any():
        return values
    frames = np.arange(len(values))
    return np.interp(frames, frames[known], values[known])



def side_azimuths(front_xy: np.ndarray, sides: dict, views: dict, warps: dict,
                  front_seen: np.ndarray | None) -> dict[str, float]:
    """Each side camera's azimuth off its 90 degrees, radians (azimuth.side_azimuth), from the
    lamp positions the front take and that side take saw (not predicted, interpolated or
    held)."""
    seen_front = np.ones(front_xy.shape[:2], bool) if front_seen is None else front_seen
    front = np.where(seen_front[..., None], front_xy, np.nan)
    out = {}
    for view in ("left", "right"):
        track = sides[view]
        state = np.where(np.isin(track.state, (MEASURED, SPLIT)), track.state, MISSING)
        out[view] = side_azimuth(front, views["front"], sample(track.xy, state, warps[view]),
                                 views[view], view)
    return out


def placed_foreshortening(points: np.ndarray, hidden: np.ndarray, lengths: np.ndarray,
                          near: np.ndarray, far: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """near and far (F, 14, 3, see foreshortened) with a segment whose child the front take
    does not see but place_hidden placed (points (F, 15, 3), hidden (F, 15)) set, both, to
    the placed direction at the segment's length: the front pixel of a lamp it misses is only
    held or predicted, and its foreshortening says little. Not for the hips
    (HELD_PIXEL_SEGMENTS)."""
    vectors = points[:, CHILDREN] - points[:, AXES]
    placed = hidden[:, CHILDREN] & np.isfinite(vectors).all(-1) & ~HELD_PIXEL_SEGMENTS
    with np.errstate(invalid="ignore", divide="ignore"):
        direction = lengths[:, None] * vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)
    return (np.where(placed[..., None], direction, near),
            np.where(placed[..., None], direction, far))


def fused_joints(front_xy: np.ndarray, sides: dict, views: dict, warps: dict,
                 base_frame: int, front_seen: np.ndarray | None = None) -> dict:
    """3D joints per front frame, fused with the side takes.

    front_xy (F, 15, 2): the front take's positions, every lamp known (held where unseen);
    sides: "left" and "right" -> Track; views: "front", "left", "right" -> perspective.View;
    warps: "left" and "right" -> the time warp to fractional side frames (smooth_warp), (F,);
    base_frame: the front frame of the base pose (Settings.base_frame). front_seen (F, 15)
    marks the front positions that were seen (not predicted or held): a lamp the front take
    does not see is placed from its side take (place_hidden) where it can be. A side take's
    hidden neck and waist are carried by their partners there where neither side take
    shows them (SIDE_CARRIED, side_readings).

    Each side camera's azimuth off its 90 degrees is found first (side_azimuths).

    Returns a dict with joints (F, 15, 3), lengths (14,), measured (F, 14) bool (segment from
    side-view depth), signs (F, 14), forward_back_degrees (F, 14, signed), side_trust (view
    -> "depth" and "sign" -> (F, 14) bool: what each side take decided, see side_trust) and
    side_azimuth_degrees (view -> degrees).
    """
    front = views["front"]
    azimuths = side_azimuths(front_xy, sides, views, warps, front_seen)
    views = {v: replace(view, azimuth=azimuths.get(v, view.azimuth)) for v, view in views.items()}
    carried = {v: carried_track(t, SIDE_CARRIED, SIDE_CARRY_S * t.info.fps)
               for v, t in sides.items()}
    flat = perspective.front_to_world(front, front_xy, np.zeros(front_xy.shape[:2]))
    forward, _ = side_positions(side_readings(flat, sides, views, warps, carried))
    # Depth changes each lamp's ray distance; one more pass with the better lateral X.
    first = perspective.front_to_world(front, front_xy, np.nan_to_num(forward))
    readings = side_readings(first, sides, views, warps, carried)
    hidden = np.zeros(front_xy.shape[:2], bool) if front_seen is None else ~front_seen
    forward, height = side_positions(readings)
    front_xy, hidden = place_hidden_waist(front_xy, hidden, forward, height, front)
    points = perspective.front_to_world(front, front_xy, forward)
    points[np.isnan(forward) | hidden | height_disagrees(points, height)] = np.nan
    lengths = robust_lengths(points, np.maximum(base_sizes(flat[base_frame]),
                                                longest_lengths(flat)))
    slopes = side_slopes(first, sides, views, warps, carried)
    placed = place_hidden(points, hidden, forward, height, side_offsets(readings), lengths, first,
                          slopes)
    # A hidden lamp's placed X sets its distance to its side camera: read that take again.
    placed = np.where(np.isfinite(placed), placed, first)
    readings = side_readings(placed, sides, views, warps, carried)
    again_forward, again_height = side_positions(readings)
    forward = np.where(hidden, again_forward, forward)
    height = np.where(hidden, again_height, height)
    offsets_3d = side_offsets(readings)
    points = place_hidden(points, hidden, forward, height, offsets_3d, lengths, placed, slopes)
    # Where the side takes miss an axis lamp, it stands at the waist's depth (the waist's own
    # depth interpolated over the frames where they miss it).
    root_forward = np.nan_to_num(_fill(forward[:, LAMP_INDEX["waist"]]))
    axis_forward = np.where(np.isfinite(forward[:, AXES]), forward[:, AXES], root_forward[:, None])
    near, far, angle = foreshortened(front_xy, front, axis_forward, lengths, pinhole=True)
    near, far = placed_foreshortening(points, hidden, lengths, near, far)
    offsets = {v: sync.forward_offsets(sides[v].xy, v) for v in ("left", "right")}
    frames_of = {v: np.round(warps[v]).astype(int) for v in ("left", "right")}
    signs = interval_signs = forward_signs(angle, offsets, frames_of)
    # Where the side take says nothing about a sign, the meeting nearer the image plane: near
    # it, the perspective ray's two meetings straddle the axis' depth unevenly.
    flatter = np.where(np.abs(near[..., 1]) <= np.abs(far[..., 1]), 1.0, -1.0)
    evidence = sign_evidence(angle, offsets, frames_of)
    signs = trunk_signs(points, near, far, lengths, np.where(evidence, signs, flatter), evidence)
    joints, _ = joints_from_segments(front_xy, front, points, near, far, signs, lengths,
                                     root_forward)     # then limbs by their chained axis' depth
    axis_depth = np.where(np.isfinite(points[:, AXES, 1]), axis_forward, joints[:, AXES, 1])
    at_axis = foreshortened(front_xy, front, axis_depth, lengths, pinhole=True)[:2]
    signs = lone_child_signs(points, *at_axis, axis_depth, signs, evidence | TRUNK_SEGMENTS)
    signs = consistent_signs(points, near, far, angle, lengths, signs,
                             np.isfinite(offsets_3d).all(-1))
    joints, measured = joints_from_segments(front_xy, front, points, near, far, signs, lengths,
                                            root_forward, signs_final=True)
    side_signs = np.nan_to_num(np.sign(nearer_than_middle(points, near, far)))
    trust = side_trust(side_sources(readings), measured, side_signs, interval_signs, evidence,
                       signs)
    return {"joints": joints, "lengths": lengths, "measured": measured, "signs": signs,
            "forward_back_degrees": angle * signs, "side_trust": trust,
            "side_azimuth_degrees": {v: float(np.degrees(a)) for v, a in azimuths.items()}}
