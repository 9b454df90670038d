"""The fused mode's pieces: side-take readings, and lamps hidden from the front placed."""
import dataclasses
from unittest import mock

import numpy as np
import pytest
from front_view import projected_takes, turning_body

from lampcap.core.lamps import AXES, BONE_INDEX, CHILDREN, LAMP_INDEX, SEGMENTS
from lampcap.core.metrics import bone_direction_errors
from lampcap.core.reconstruct import fused
from lampcap.core.reconstruct.foreshortening import foreshortened
from lampcap.core.reconstruct.fused import side_positions
from lampcap.core.reconstruct.signs import (PARTNER, consistent_signs, lone_child_signs,
                                            trunk_signs)


def test_a_segment_the_front_misses_is_foreshortened_along_its_placed_direction():
    """upper_arm.L's elbow placed from a side take (the front only holds its pixel): near and
    far both take the placed direction at the segment's length; a hip keeps its own."""
    frames = 2
    points = np.zeros((frames, 15, 3))
    shoulder, elbow = LAMP_INDEX["shoulder.L"], LAMP_INDEX["elbow.L"]
    points[:, elbow] = points[:, shoulder] + [0.12, -0.16, -0.0]
    points[:, LAMP_INDEX["hip.L"]] = points[:, LAMP_INDEX["waist"]] + [0.1, 0.05, -0.1]
    hidden = np.zeros((frames, 15), bool)
    hidden[1, [elbow, LAMP_INDEX["hip.L"]]] = True
    lengths = np.full(14, 0.4)
    near, far = np.ones((frames, 14, 3)), -np.ones((frames, 14, 3))
    near, far = fused.placed_foreshortening(points, hidden, lengths, near, far)
    s = next(k for k, seg in enumerate(SEGMENTS) if seg.child == "elbow.L")
    hip = next(k for k, seg in enumerate(SEGMENTS) if seg.child == "hip.L")
    assert near[1, s] == pytest.approx([0.24, -0.32, 0.0])
    assert far[1, s] == pytest.approx(near[1, s])
    assert near[0, s] == pytest.approx([1, 1, 1]) and far[1, hip] == pytest.approx([-1, -1, -1])


def test_a_limb_lamp_the_near_side_take_misses_is_read_from_the_far_one():
    """ankle.L out of the left take's frame but seen past the legs by the right take: its depth
    comes from the right take; a centre lamp averages both takes."""
    frames = 3
    ankle, waist = LAMP_INDEX["ankle.L"], LAMP_INDEX["waist"]
    readings = {v: (np.zeros((frames, 15)), np.zeros((frames, 15))) for v in ("left", "right")}
    readings["left"][0][:, ankle] = [0.10, np.nan, np.nan]     # forward, m
    readings["right"][0][:, ankle] = [0.30, 0.12, np.nan]
    readings["left"][0][:, waist] = 0.02
    readings["right"][0][:, waist] = 0.04
    forward, _ = side_positions(readings)
    assert forward[:2, ankle] == pytest.approx([0.10, 0.12])
    assert np.isnan(forward[2, ankle])
    assert forward[:, waist] == pytest.approx([0.03] * frames)


def _blind_side(view: str, frames: int):
    """A side take that sees no lamp at all (every lamp missing)."""
    from lampcap.core.lamps import MISSING
    from lampcap.core.values import Track, VideoInfo
    return Track(view, VideoInfo(f"{view}.mp4", 30.0, 320, 240, frames),
                 np.full((frames, 15, 2), np.nan), np.full((frames, 15), MISSING, np.uint8),
                 np.zeros(15))


def test_a_segment_no_side_take_signs_takes_the_meeting_nearer_the_image_plane():
    """A body standing in the image plane, 2.7 m from a camera at 0.7 m, that no side take
    sees. Through the pinhole, the ray of a lamp above or beside its axis meets the segment's
    sphere at two depths straddling the axis' unevenly: the nearer meeting (the old default
    sign, +1) put bones up to 39 degrees off (spine 31, head 39); the meeting nearer the image
    plane puts every bone within 1 degree of the truth."""
    from front_view import front_pixels, turning_body

    from lampcap.core.metrics import bone_direction_errors
    from lampcap.core.reconstruct import perspective
    from lampcap.core.reconstruct.fused import fused_joints, sign_evidence, smooth_warp

    frames = 12
    truth = turning_body(np.zeros(frames))
    truth[..., 1] = 0.0                             # every lamp in one frontal plane
    front = perspective.View(focal=330.0, centre=(159.5, 119.5), distance=2.7, across0=159.5,
                             camera_z=0.7)
    xy = front_pixels(front, truth)
    sides = {v: _blind_side(v, frames) for v in ("left", "right")}
    views = {"front": front, "left": front, "right": front}
    warps = {v: smooth_warp(np.arange(frames)) for v in ("left", "right")}
    result = fused_joints(xy, sides, views, warps, base_frame=0)
    errors = bone_direction_errors(result["joints"], truth)
    assert np.nanmax(errors) < 1.0                  # measured 0.0
    # no side evidence anywhere; with one, the interval it falls in has it
    offsets = {v: np.full((frames, 14), np.nan) for v in ("left", "right")}
    angle = np.full((frames, 14), 30.0)
    assert not sign_evidence(angle, offsets, warps_int := {v: np.arange(frames)
                                                           for v in offsets}).any()
    offsets["right"][5, 0] = 2.0                    # torso: its child (neck) is read right
    got = sign_evidence(angle, offsets, warps_int)
    assert got[:, 0].all() and not got[:, 1:].any()


def test_a_waist_the_front_take_hides_is_placed_where_the_side_takes_read_it():
    """The body walks 60 cm toward the front camera while the front take loses the waist (as
    behind the thighs in a squat, frames 10-19): its pixel held where last seen, the pelvis
    and spine hang from a stale root (up to 24.9 degrees off); put back where the side takes
    read its forward and height, every bone stays within 3 degrees (measured 2.1)."""
    from unittest import mock

    from lampcap.core.lamps import MEASURED
    from lampcap.core.metrics import bone_direction_errors
    from lampcap.core.reconstruct import fused
    from lampcap.core.reconstruct.modes import hold_missing
    from front_view import turning_body

    frames = 20
    truth = turning_body(np.zeros(frames))
    truth[..., 1] -= np.linspace(0.0, 0.6, frames)[:, None]
    tracks, views, warps, sides = projected_takes(truth, {"front": ("waist", 10)})
    front_xy, _ = hold_missing(tracks["front"].xy)
    seen = tracks["front"].state == MEASURED
    worst = {}
    for placed in (True, False):
        keep = fused.place_hidden_waist if placed else (lambda xy, hidden, *a: (xy, hidden))
        with mock.patch.object(fused, "place_hidden_waist", keep):
            joints = fused.fused_joints(front_xy, sides, views, warps, 0, seen)["joints"]
        worst[placed] = np.nanmax(bone_direction_errors(joints, truth))
    assert worst[True] < 3.0
    assert worst[False] > 15.0


def _forward_raises(frames: int) -> np.ndarray:
    """A body raising its straight arms forward (0 to 120 degrees from hanging, a little out to
    the side) and lowering them, twice."""
    truth = turning_body(np.zeros(frames))
    lift = np.radians(60.0 * (1 - np.cos(np.linspace(0, 4 * np.pi, frames))))
    for side, sign in (("R", -1.0), ("L", 1.0)):
        shoulder = truth[0, LAMP_INDEX[f"shoulder.{side}"]]
        for k, a in enumerate(lift):
            out = np.array([0.1 * sign, -np.sin(a), -np.cos(a)])
            out /= np.linalg.norm(out)
            truth[k, LAMP_INDEX[f"elbow.{side}"]] = shoulder + 0.28 * out
            truth[k, LAMP_INDEX[f"wrist.{side}"]] = shoulder + 0.54 * out
    return truth


def test_a_side_take_showing_another_moment_of_an_arm_gives_way_to_foreshortening():
    """The left take's elbow.L and wrist.L run 10 frames ahead of the rest of it (its arm
    synced wrong, or another performance's). Where it reads their heights more than
    HEIGHT_AGREEMENT_M off the front's, their depth is not used: the left arm's bones stay
    within 21 degrees (measured 20.9, median 3.7); read through the side take, up to 26 (159
    before consistent_signs outvoted the side take's crossings where the front's arm cannot
    cross, 42 before the depth of a bone off its length was blended with foreshortening)."""
    frames = 60
    truth = _forward_raises(frames)
    tracks, views, warps, sides = projected_takes(truth, {})
    arm = [LAMP_INDEX["elbow.L"], LAMP_INDEX["wrist.L"]]
    xy = sides["left"].xy.copy()
    xy[:, arm] = np.roll(xy[:, arm], -10, axis=0)
    sides = {**sides, "left": dataclasses.replace(sides["left"], xy=xy)}
    bones = [BONE_INDEX["upper_arm.L"], BONE_INDEX["forearm.L"]]
    errors = {}
    for tolerance in (fused.HEIGHT_AGREEMENT_M, np.inf):
        with mock.patch.object(fused, "HEIGHT_AGREEMENT_M", tolerance):
            out = fused.fused_joints(tracks["front"].xy, sides, views, warps, base_frame=0)
        errors[tolerance] = bone_direction_errors(out["joints"], truth)[:, bones]
    assert np.nanmax(errors[fused.HEIGHT_AGREEMENT_M]) < 22.0
    assert np.nanmedian(errors[fused.HEIGHT_AGREEMENT_M]) < 4.0
    assert np.nanmax(errors[np.inf]) > 25.0


def test_a_shoulder_no_side_take_signs_is_put_behind_the_neck_as_the_trunk_holds_it():
    """The neck lamp is worn on the throat, so the shoulders sit behind it. With no side
    take's evidence of shoulder.L's sign (sign_evidence False), the default (in front) is
    replaced by where the rigid trunk puts it (its direction in the torso's axes over the
    frames that show it in 3D): behind, in every frame whose torso is known."""
    frames = 20
    truth = turning_body(np.linspace(-10.0, 10.0, frames))
    tracks, views, _, _ = projected_takes(truth, {})
    front_xy = tracks["front"].xy
    points = truth.copy()
    shoulder = LAMP_INDEX["shoulder.L"]
    points[10:, shoulder] = np.nan                        # no side depth for it from frame 10
    s = next(k for k, seg in enumerate(SEGMENTS) if seg.name == "shoulder.L")
    lengths = np.linalg.norm(truth[0, CHILDREN] - truth[0, AXES], axis=-1)
    near, far, _ = foreshortened(front_xy, views["front"], truth[:, AXES, 1], lengths)
    signs = np.ones((frames, len(SEGMENTS)))
    evidence = np.zeros((frames, len(SEGMENTS)), bool)
    out = trunk_signs(points, near, far, lengths, signs, evidence)
    assert (out[:, s] == -1).all()
    others = [k for k in range(len(SEGMENTS)) if k not in PARTNER]
    assert (out[:, others] == 1).all()


def test_a_shoulder_neither_side_take_shows_with_its_partner_is_put_behind_the_neck():
    """Both shoulders behind the throat's neck lamp; the left take never shows shoulder.L, the
    right take shows shoulder.R in a few frames only (fewer than TEMPLATE_FRAMES with both in
    3D: no trunk template). With no evidence of either sign, both go behind the neck, where
    shoulder.R's direction from the torso (mirrored for shoulder.L) puts them."""
    frames = 20
    truth = turning_body(np.linspace(-10.0, 10.0, frames))
    tracks, views, _, _ = projected_takes(truth, {})
    points = truth.copy()
    right, left = LAMP_INDEX["shoulder.R"], LAMP_INDEX["shoulder.L"]
    points[:, left] = np.nan
    points[3:, right] = np.nan
    lengths = np.linalg.norm(truth[0, CHILDREN] - truth[0, AXES], axis=-1)
    near, far, _ = foreshortened(tracks["front"].xy, views["front"], truth[:, AXES, 1], lengths)
    evidence = np.zeros((frames, len(SEGMENTS)), bool)
    out = trunk_signs(points, near, far, lengths, np.ones((frames, len(SEGMENTS))),
                            evidence)
    shoulders = [k for k, seg in enumerate(SEGMENTS) if seg.name.startswith("shoulder")]
    assert (out[:, shoulders] == -1).all()


def test_a_limb_whose_axis_its_side_take_hides_takes_the_sign_of_its_childs_depth():
    """upper_arm.L: the left take hides shoulder.L (behind the raised arm) but reads the
    elbow's depth, 20 cm in front of the shoulder: with no evidence of the segment's sign, the
    nearer meeting is taken; where the elbow's depth is unknown the given sign stays."""
    frames = 4
    truth = turning_body(np.zeros(frames))
    elbow, shoulder = LAMP_INDEX["elbow.L"], LAMP_INDEX["shoulder.L"]
    truth[:, elbow] = truth[:, shoulder] + [0.2, -0.2, 0.0]
    tracks, views, _, _ = projected_takes(truth, {})
    lengths = np.linalg.norm(truth[0, CHILDREN] - truth[0, AXES], axis=-1)
    near, far, _ = foreshortened(tracks["front"].xy, views["front"], truth[:, AXES, 1], lengths)
    points = truth.copy()
    points[:, shoulder] = np.nan
    points[3, elbow] = np.nan
    s = next(k for k, seg in enumerate(SEGMENTS) if seg.name == "upper_arm.L")
    signs = -np.ones((frames, len(SEGMENTS)))
    evidence = np.zeros((frames, len(SEGMENTS)), bool)
    out = lone_child_signs(points, near, far, truth[:, AXES, 1], signs, evidence)
    assert out[:3, s].tolist() == [1.0, 1.0, 1.0]
    assert out[3, s] == -1.0
    evidence[:, s] = True                                   # the side take's own sign wins
    assert (lone_child_signs(points, near, far, truth[:, AXES, 1], signs,
                                   evidence)[:, s] == -1).all()


def test_a_side_take_crossing_the_plane_where_the_front_cannot_is_outvoted():
    """An arm the front's foreshortening shows 60 degrees out of the image plane all along but
    for frames 20-22 (5 degrees: where it can pass through). Its side take puts it in front,
    then behind for frames 8-10 (another performance's arm, or a mis-sync), then behind from
    frame 23 on. consistent_signs keeps it in front over 8-10 (three frames' full readings,
    6, against two changes at 60 degrees, 8) and turns it behind where it passes the plane;
    the side depth of frames 8-10 is then not used (directions_with_fallback, signs_final),
    elsewhere it is."""
    from lampcap.core.reconstruct.foreshortening import directions_with_fallback

    frames = 30
    s = next(k for k, seg in enumerate(SEGMENTS) if seg.name == "upper_arm.L")
    lengths = np.full(len(SEGMENTS), 0.3)
    near = np.zeros((frames, len(SEGMENTS), 3))
    far = np.zeros((frames, len(SEGMENTS), 3))
    near[..., 0], far[..., 0] = 0.22, 0.22
    near[..., 1], far[..., 1] = -0.2, 0.2               # in front: the nearer meeting
    angle = np.full((frames, len(SEGMENTS)), 60.0)
    angle[20:23, s] = 5.0
    points = np.full((frames, 15, 3), np.nan)
    points[:, AXES[s]] = 0.0
    depth = np.full(frames, -0.2)
    depth[8:11] = 0.2
    depth[23:] = 0.2
    points[:, CHILDREN[s]] = np.stack([np.full(frames, 0.22), depth, np.zeros(frames)], -1)
    signs = np.ones((frames, len(SEGMENTS)))
    out = consistent_signs(points, near, far, angle, lengths, signs)
    assert (out[:20, s] == 1).all() and (out[23:, s] == -1).all()
    others = [k for k in range(len(SEGMENTS)) if k != s]
    assert (out[:, others] == 1).all()                  # nothing read: the given signs
    _, measured = directions_with_fallback(points, near, far, out, lengths, signs_final=True)
    assert not measured[8:11, s].any()
    assert measured[:8, s].all() and measured[11:20, s].all() and measured[23:, s].all()


def test_a_sign_read_across_two_side_takes_gives_way_to_the_front_and_one_take():
    """shoulder.L well out of the plane (45 degrees) all along, in front. Its depth for frames
    10-21 comes from two takes (the left one misses the neck: walking) and puts it behind;
    elsewhere one take reads both lamps, in front. Counted fully, those 12 frames' readings
    (12) outweigh two changes at 45 degrees (5) and flip it; at CROSS_VIEW_WEIGHT they do not."""
    from lampcap.core.reconstruct.signs import CROSS_VIEW_WEIGHT

    frames = 30
    s = next(k for k, seg in enumerate(SEGMENTS) if seg.name == "shoulder.L")
    lengths = np.full(len(SEGMENTS), 0.2)
    near = np.zeros((frames, len(SEGMENTS), 3))
    far = np.zeros((frames, len(SEGMENTS), 3))
    near[..., 1], far[..., 1] = -0.14, 0.14
    angle = np.full((frames, len(SEGMENTS)), 45.0)
    points = np.full((frames, 15, 3), np.nan)
    points[:, AXES[s]] = 0.0
    depth = np.full(frames, -0.14)
    depth[10:22] = 0.12
    points[:, CHILDREN[s]] = np.stack([np.full(frames, 0.14), depth, np.zeros(frames)], -1)
    signs = np.ones((frames, len(SEGMENTS)))
    one_view = np.ones((frames, len(SEGMENTS)), bool)
    one_view[10:22, s] = False
    assert CROSS_VIEW_WEIGHT * 12 < 5
    assert (consistent_signs(points, near, far, angle, lengths, signs)[10:22, s] == -1).all()
    out = consistent_signs(points, near, far, angle, lengths, signs, one_view)
    assert (out[:, s] == 1).all()
