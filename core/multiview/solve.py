"""The simultaneous mode: takes filmed at once by two or three cameras, solved as one rig.

joints_simultaneous syncs each side camera with the front one (core.multiview.timing, then
refined by the 3D fit), calibrates the cameras from the lamps (core.multiview.calibrate),
triangulates every lamp from every camera that sees it (weighted by its confidence), places a
lamp seen by one camera only on its ray at its bone's length from its parent lamp
(core.multiview.rays), then fits the depths of all of them at once, with the lamps no camera
saw (core.multiview.depths), and expresses the joints in lampcap's world frame (Z up, the subject
facing -Y, +X the subject's left) from the base frame's standing pose, scaled by the performer's
height (its head-to-ankles span is HEAD_TO_ANKLE_FRACTION of it, as in core.reconstruct). The
field of view fov_deg (the front phone's) starts every camera and holds the front camera's
focal length softly (FOCAL_WEIGHT).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from . import calibrate, timing
from .depths import fit_depths, single_rays
from .rays import fill_single_view, interpolate_unseen, segment_lengths
from ..lamps import AXES, CHILDREN, LAMP_INDEX, LAMPS, MEASURED, SEGMENTS, SPLIT
from ..reconstruct.perspective import ANKLE_HEIGHT_FRACTION, HEAD_TO_ANKLE_FRACTION
from ..values import Track

#: At most this many frames, spread through the take, enter the bundle adjustment.
BA_FRAMES = 160
#: A triangulated lamp this share of its bone's length off that length from its parent is
#: mislabelled.
BONE_TOLERANCE = 0.25
#: A triangulated lamp whose offset from its parent is both this share of its bone's length
#: and STEADY_TYPICAL times the segment's median such distance from the offset its
#: neighbouring frames give (_keep_steady) is mislabelled: at its bone's length, turned for a
#: frame or two and back, farther than that bone moves in the take.
STEADY_TOLERANCE = 0.4
STEADY_TYPICAL = 20.0
#: _keep_steady's neighbours: this many triangulated frames each side, within STEADY_SPAN.
STEADY_NEAR = 3
STEADY_SPAN = 15
#: Rounds of (sync refinement, bundle adjustment with the side cameras' clocks).
ROUNDS = 3
#: An observation this many times the loss scale (px) from the lamp the other cameras place
#: is a mislabelled lamp: it is left out.
INCONSISTENT = 6.0
#: Once the cameras are settled, an observation this many times the loss scale from the lamp
#: the other cameras place is left out too (a lamp partly merged with another, a label off by
#: a few pixels): a two-camera lamp's error is shared by both views and pulls its depth.
SETTLED = 2.5
#: The 3D fit moves a side camera's coarse offset by at most this many frames.
OFFSET_SEARCH = 2.0
#: A lamp farther than this (px at 240 rows) from its epipolar line disagrees with a side
#: camera's pose from the essential matrix; the offset with most lamps agreeing is chosen
#: among the correlation's peaks.
EPIPOLAR_PX = 3.0
#: The pull of the front camera's focal length toward the one Settings.fov_deg gives (the
#: user's phone; the side phones may be others and are left free), in pixels (at 240 rows)
#: per unit of log focal length: 10% off costs as much as 1 px on 100 lamps. Where the zoom
#: and the distance trade almost freely (the arms across the front's view in the jacks) it
#: holds the zoom; the data outweighs it where it decides.
FOCAL_WEIGHT = 100.0
_HEAD, _ANKLES = LAMP_INDEX["head"], [LAMP_INDEX["ankle.R"], LAMP_INDEX["ankle.L"]]


def observed(track: Track) -> tuple[np.ndarray, np.ndarray]:
    """A take's pixels (F, 15, 2) and weights (F, 15): its confidence (1 where it has none),
    0 where the lamp was not measured in that frame (predicted, interpolated or missing: the
    other cameras place it in 3D better than a guess in 2D)."""
    xy = np.asarray(track.xy, float)
    w = np.ones(xy.shape[:2]) if track.confidence is None else np.asarray(track.confidence, float)
    measured = np.isin(track.state, (MEASURED, SPLIT))
    w = np.where(measured & np.isfinite(xy[..., 0]), np.clip(w, 0, 1), 0.0)
    return np.where(w[..., None] > 0, xy, np.nan), w


def at_front_times(xy: np.ndarray, w: np.ndarray, s: np.ndarray):
    """A side take's pixels and weights read at fractional side frames s (N,)."""
    p = timing.resample(np.where(w[..., None] > 0, xy, np.nan), s)
    k = np.clip(np.rint(s).astype(int), 0, len(w) - 1)
    ww = np.where(np.isfinite(p[..., 0]), w[k], 0.0)
    return p, ww


def _spread(n: int, ok: np.ndarray, base: int) -> np.ndarray:
    """Up to BA_FRAMES frames with enough lamps seen twice, spread evenly, the base among them."""
    frames = np.flatnonzero(ok)
    if len(frames) > BA_FRAMES:
        frames = frames[np.linspace(0, len(frames) - 1, BA_FRAMES).round().astype(int)]
    return np.union1d(frames, [base]) if base < n else frames


def joints_simultaneous(tracks: dict[str, Track], subject_height: float, fov_deg: float,
                        base_frame: int = 0) -> dict:
    """3D joints per front frame of takes filmed at once.

    tracks: "front" and one or both of "left", "right". Returns a dict: joints (F, 15, 3)
    metres, maps (view -> nearest side frame per front frame), side_frames (view -> fractional
    side frame per front frame), cameras (view -> calibrate.Cam in the world frame),
    reprojection (view -> _reprojection's dict), rate and offset_frames per side view, single_view
    (share of lamp-frames placed on one camera's ray), unseen (share interpolated in time).
    """
    views = ["front"] + [v for v in ("left", "right") if v in tracks]
    front_xy, front_w = observed(tracks["front"])
    n = len(front_xy)
    raw = {v: observed(tracks[v]) for v in views}
    sizes = {v: (tracks[v].info.width, tracks[v].info.height) for v in views}
    span_m = HEAD_TO_ANKLE_FRACTION * subject_height
    cams = [calibrate.layout_guess(v, sizes[v], timing.body_span_px(raw[v][0]), fov_deg, span_m)
            for v in views]
    loss = max(1.0, sizes["front"][1] / 240.0)
    expected = [c.f for c in cams]                      # from fov_deg: a soft prior
    timings = {}
    for k, v in enumerate(views[1:], start=1):
        rate = tracks[v].info.fps / tracks["front"].info.fps
        offset, cam = _first_offset(v, rate, (front_xy, front_w), raw[v], cams[0], cams[k],
                                    EPIPOLAR_PX * loss)
        timings[v] = np.array([rate, offset])
        cams[k] = cam or cams[k]

    def observations(frames, timing_of):
        xy, w = [front_xy[frames]], [front_w[frames]]
        for v in views[1:]:
            s = timing.side_frames(n, *timing_of[v])[frames]
            p, ww = at_front_times(*raw[v], s)
            xy.append(p)
            w.append(ww)
        return xy, w

    xy, w = observations(np.arange(n), timings)
    seen = sum((ww > 0).astype(int) for ww in w)
    frames = _spread(n, (seen >= 2).sum(1) >= 6, base_frame)
    for _ in range(2):                                     # resection from the layout guess
        pts, _ = calibrate.triangulate(cams, [p[frames] for p in xy], [q[frames] for q in w])
        cams = [cams[0]] + [calibrate.resect(c, pts.reshape(-1, 3), p[frames].reshape(-1, 2))
                            for c, p in zip(cams[1:], xy[1:])]
    for round_ in range(ROUNDS):
        if round_:                  # the bundle adjustment's clocks, freed from a local minimum
            for k, v in enumerate(views[1:], start=1):
                timings[v] = _refine_timing(cams, views, k, frames, timings, observations, loss)
        sub_xy, sub_w = observations(frames, timings)
        sub_w = calibrate.drop_inconsistent(cams, sub_xy, sub_w, INCONSISTENT * loss)
        flat = ([p.reshape(-1, 2) for p in sub_xy], [q.ravel() for q in sub_w])
        cams, _, shifts = calibrate.bundle_adjust(
            cams, *flat, loss_px=loss, bones=_bones(len(frames)), focal_prior=expected,
            focal_weight=FOCAL_WEIGHT * loss * (np.arange(len(cams)) == 0),
            shifted={k: _reader(k, v, frames, timings, observations)
                     for k, v in enumerate(views[1:], start=1)})
        for k, v in enumerate(views[1:], start=1):
            timings[v] = timings[v] + [0.0, shifts[k]]
    xy, measured = observations(np.arange(n), timings)
    w = calibrate.drop_inconsistent(cams, xy, measured, INCONSISTENT * loss)
    points, seen = calibrate.triangulate(cams, xy, w)
    w = _keep_bones(points, w)
    w = calibrate.drop_inconsistent(cams, xy, w, SETTLED * loss)
    points, seen = calibrate.triangulate(cams, xy, w)
    steady = _keep_steady(points, w)
    if any((a != b).any() for a, b in zip(steady, w)):
        w = steady
        points, seen = calibrate.triangulate(cams, xy, w)
    filled, single = fill_single_view(points, cams, xy, w, seen)
    on_side_ray = (seen == 1) & (w[0] <= 0)          # judged where the one-ray fill put it
    steady = _keep_steady(filled, w, on_side_ray)
    if any((a != b).any() for a, b in zip(steady, w)):
        w = steady
        points, seen = calibrate.triangulate(cams, xy, w)
        filled, single = fill_single_view(points, cams, xy, w, seen)
    complete, unseen = interpolate_unseen(filled)
    origin, ray = single_rays(cams, xy, w, seen)
    complete = fit_depths(complete, points, origin, ray, segment_lengths(filled), seen == 0)
    placed = (np.isfinite(filled) | np.isfinite(ray)).all(-1)
    errors = _reprojection(cams, points, np.where(placed[..., None], complete, np.nan), xy,
                           measured, w)
    joints, to_world = _world(complete, seen, front_xy, base_frame, subject_height, span_m)
    maps = {v: np.clip(np.rint(timing.side_frames(n, *timings[v])), 0,
                       len(raw[v][0]) - 1).astype(int) for v in views[1:]}
    return {"joints": joints, "maps": maps,
            "side_frames": {v: timing.side_frames(n, *timings[v]) for v in views[1:]},
            "cameras": {v: to_world(c) for v, c in zip(views, cams)},
            "reprojection": dict(zip(views, errors)),
            "rate": {v: float(timings[v][0]) for v in views[1:]},
            "offset_frames": {v: float(timings[v][1]) for v in views[1:]},
            "single_view": single, "unseen": unseen}


def _first_offset(view: str, rate: float, front, side, front_cam, side_cam,
                  threshold_px: float):
    """A side view's first offset (its frame showing the front's frame 0) and its camera from
    the essential matrix (None where it cannot be found): of the correlation's peaks
    (timing.offset_candidates), the one with the most lamp-frames agreeing with the side pose
    calibrate.relative_pose finds there. front, side: (pixels, weights) of the two takes."""
    n = len(front[0])
    tried = []
    for offset, _ in timing.offset_candidates(front[0], side[0], view, rate):
        p, ww = at_front_times(*side, timing.side_frames(n, rate, offset))
        both = (front[1] > 0) & (ww > 0)
        cam, agree = calibrate.relative_pose(
            front_cam, side_cam, np.where(both[..., None], front[0], np.nan).reshape(-1, 2),
            p.reshape(-1, 2), threshold_px)
        tried.append((agree, offset, cam))
    _, offset, cam = max(tried, key=lambda t: t[0])
    return offset, cam


def _reader(k: int, view: str, frames, timings, observations):
    """Side camera k's (view's) pixels (P, 2) at `frames` with its clock shifted by a number
    of frames (bundle_adjust's shifted)."""
    def read(shift: float) -> np.ndarray:
        moved = {**timings, view: timings[view] + [0.0, shift]}
        xy, _ = observations(frames, moved)
        return xy[k].reshape(-1, 2)
    return read


def _reprojection(cams, points, placed, xy, measured, kept) -> list[dict]:
    """Each camera's reprojection error, as calibration tools report it: rms_px, the RMS of the
    observations the solve kept (weights `kept` > 0) of the lamps triangulated from them
    (points); kept_share, the share of the lamps it measured (weights `measured` > 0) and the
    solve placed (placed: triangulated or on a ray) whose observation the solve kept;
    rms_all_px, the RMS of all those measured lamps against where the solve placed them, but
    those on this camera's own ray (which reproject onto themselves). What is left out is
    the mislabelled lamps (calibrate.drop_inconsistent, _keep_bones, _keep_steady): one 40 px
    off would outweigh thousands of good ones in the RMS."""
    out = []
    for cam, p, m, k in zip(cams, xy, measured, kept):
        shown = (m > 0) & np.isfinite(placed).all(-1)
        good = (k > 0) & np.isfinite(points).all(-1)
        judged = shown & ((k <= 0) | np.isfinite(points).all(-1))    # not on its own ray
        out.append({"rms_px": calibrate.reprojection_rms(cam, points[good], p[good]),
                    "kept_share": float((shown & (k > 0)).sum() / max(shown.sum(), 1)),
                    "rms_all_px": calibrate.reprojection_rms(cam, placed[judged], p[judged])})
    return out


def _keep_bones(points: np.ndarray, w: list[np.ndarray]) -> list[np.ndarray]:
    """The weights with the side cameras' observations of each lamp-frame that breaks a bone
    left out: triangulated (points (F, 15, 3)) more than BONE_TOLERANCE of its segment's
    median length away from that length off its parent (parents first, so a wrong parent is
    caught before its child). Such a lamp was mislabelled alike in two views; left to the
    front camera, it is placed on its ray at the bone's length (rays.fill_single_view)."""
    w = [q.copy() for q in w]
    points = points.copy()
    for k in range(len(SEGMENTS)):
        child, parent = CHILDREN[k], AXES[k]
        span = np.linalg.norm(points[:, child] - points[:, parent], axis=-1)
        if not np.isfinite(span).any():
            continue
        length = np.nanmedian(span)
        broken = np.abs(span - length) > BONE_TOLERANCE * length
        points[broken, child] = np.nan
        for q in w[1:]:
            q[broken, child] = 0.0
    return w


def _keep_steady(points: np.ndarray, w: list[np.ndarray], judged: np.ndarray | None = None
                 ) -> list[np.ndarray]:
    """The weights with the side cameras' observations of each lamp-frame that jumps against
    its neighbouring frames left out: its offset from its parent (points (F, 15, 3),
    triangulated or on one ray) farther (STEADY_TOLERANCE, STEADY_TYPICAL) from the offset
    interpolated between the medians of the STEADY_NEAR nearest placed frames before and after
    it (within STEADY_SPAN frames; parents first). Such a lamp was mislabelled in a side view
    along the front's ray: at its bone's length (_keep_bones passes it) but turned. Left to
    the front camera, it is placed on its ray (rays.fill_single_view). judged (F, 15): the
    lamp-frames that may be dropped (default all; the others are only neighbours), e.g. those
    a side camera alone placed on its ray (a jump there is its label's: the lamp is then
    unseen)."""
    w = [q.copy() for q in w]
    points = points.copy()
    for k in range(len(SEGMENTS)):
        child, parent = CHILDREN[k], AXES[k]
        offset = points[:, child] - points[:, parent]
        frames = np.flatnonzero(np.isfinite(offset).all(-1))
        placed, jump = [], []
        for j, f in enumerate(frames):
            before = frames[max(0, j - STEADY_NEAR):j]
            after = frames[j + 1:j + 1 + STEADY_NEAR]
            before, after = before[before >= f - STEADY_SPAN], after[after <= f + STEADY_SPAN]
            if len(before) and len(after):
                a = (f - before.mean()) / (after.mean() - before.mean())
                guess = (1 - a) * np.median(offset[before], 0) + a * np.median(offset[after], 0)
                placed.append(f)
                jump.append(np.linalg.norm(offset[f] - guess))
        if not placed:
            continue
        jump = np.array(jump)
        length = np.median(np.linalg.norm(offset[frames], axis=-1))
        broken = np.array(placed)[(jump > STEADY_TOLERANCE * length)
                                  & (jump > STEADY_TYPICAL * np.median(jump))]
        if judged is not None:
            broken = broken[judged[broken, child]]
        points[broken, child] = np.nan
        for q in w[1:]:
            q[broken, child] = 0.0
    return w


def _bones(n_frames: int) -> np.ndarray:
    """(n_frames * 14, 3) every frame's segments as (child, parent, segment) rows of the
    frames' lamps flattened frame by frame (bundle_adjust's bones)."""
    base = np.arange(n_frames)[:, None] * len(LAMPS)
    return np.stack([(base + CHILDREN).ravel(), (base + AXES).ravel(),
                     np.broadcast_to(np.arange(len(SEGMENTS)), (n_frames, len(SEGMENTS))).ravel()],
                    axis=-1)


def _refine_timing(cams, views, k, frames, timings, observations, loss_px) -> np.ndarray:
    """Side view k's (rate, offset) with the offset moved (within OFFSET_SEARCH frames) to
    minimise the reprojection error of the lamps triangulated with it, mislabelled ones left
    out (calibrate.drop_inconsistent) and each lamp's squared error capped at (3 loss_px)^2 so
    that one left in cannot pull the clock; the other cameras, every camera's calibration and
    the rate (the videos' frame rates) held."""
    v = views[k]
    cap = (3.0 * loss_px) ** 2

    def cost(offset):
        trial = {**timings, v: np.array([timings[v][0], offset])}
        xy, w = observations(frames, trial)
        w = calibrate.drop_inconsistent(cams, xy, w, INCONSISTENT * loss_px)
        pts, seen = calibrate.triangulate(cams, xy, w)
        total, count = 0.0, 0
        for cam, p, ww in zip(cams, xy, w):
            d = cam.project(pts) - p
            good = np.isfinite(d).all(-1) & (seen >= 2)
            total += float((ww[good] * np.minimum((d[good] ** 2).sum(-1), cap)).sum())
            count += int(good.sum())
        return total / max(count, 1)

    start = float(timings[v][1])
    fit = minimize_scalar(cost, bounds=(start - OFFSET_SEARCH, start + OFFSET_SEARCH),
                          method="bounded", options={"xatol": 1e-3})
    best = fit.x if fit.fun <= cost(start) else start
    return np.array([timings[v][0], best])


def _world(points: np.ndarray, seen: np.ndarray, front_xy: np.ndarray, base: int,
           subject_height: float, span_m: float):
    """Points turned, moved and scaled into lampcap's world from the base frame's standing pose,
    and a function mapping a camera into the same frame. The pose is the base frame's if two
    cameras saw its head and an ankle (seen (F, 15): cameras per lamp-frame), else (a side
    camera started late) the one of the frame where the front camera (front_xy (F, 15, 2))
    saw the body span most nearly as many pixels, its span scaled by the two frames' ratio."""
    b = min(base, len(points) - 1)
    shown = np.flatnonzero((seen[:, _HEAD] >= 2) & (seen[:, _ANKLES] >= 2).any(-1))
    ratio = 1.0
    if len(shown) and b not in shown:
        pixels = np.nanmean(front_xy[:, _ANKLES, 1], axis=1) - front_xy[:, _HEAD, 1]
        if np.isfinite(pixels[b]) and np.isfinite(pixels[shown]).any():
            near = shown[np.nanargmin(np.abs(pixels[shown] - pixels[b]))]
            ratio = float(pixels[b] / pixels[near])
        else:
            near = shown[shown > b][0] if (shown > b).any() else shown[-1]
        b = int(near)
    head, ankles = points[b, _HEAD], np.nanmean(points[b, _ANKLES], axis=0)
    up = (head - ankles) / np.linalg.norm(head - ankles)
    across = sum(points[b, LAMP_INDEX[f"{p}.L"]] - points[b, LAMP_INDEX[f"{p}.R"]]
                 for p in ("shoulder", "hip"))
    x = across - (across @ up) * up
    x /= np.linalg.norm(x)
    W = np.stack([x, np.cross(up, x), up])                   # rows: world X, Y, Z
    scale = span_m / (ratio * float((head - ankles) @ up))
    turned = (points - points[b, LAMP_INDEX["waist"]]) @ W.T * scale
    floor = np.nanmin(turned[b, _ANKLES, 2]) - ANKLE_HEIGHT_FRACTION * subject_height
    shift = np.array([0.0, 0.0, floor])
    origin = points[b, LAMP_INDEX["waist"]]

    def to_world(cam: calibrate.Cam) -> calibrate.Cam:
        position = (cam.position - origin) @ W.T * scale - shift
        R = cam.R @ W.T
        return calibrate.Cam(R, -R @ position, cam.f, cam.centre)

    return turned - shift, to_world
