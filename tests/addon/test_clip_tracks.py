"""Fixing a lamp with Blender's own tracker (clip_tracks.py): a capture's tracks go to Movie
Clips and come back unchanged; a marker the user moves changes that lamp's joints and nothing
before it; a missing clip changes nothing and says so."""
from __future__ import annotations

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from scene_state import channelbag_fcurves, datablocks, direction_errors_deg, fresh  # noqa: E402

from lampcap.core import pipeline  # noqa: E402
from lampcap.core.files import clip_markers  # noqa: E402
from lampcap.core.lamps import LAMP_INDEX, LAMPS, MEASURED, MISSING  # noqa: E402
from lampcap.lampcap_addon import capture_ops, clip_tracks, properties  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.usefixtures("registered")]

#: The front frame whose wrist.L marker the tests move, and by how much (pixels, x and y).
FRAME, SHIFT = 70, (8.0, 10.0)  # across the forearm there


def _captured(takes, mode="fused"):
    """A fresh scene with the takes captured (the Capture operator) in this mode, without
    smoothing or ground contact, and their tracks sent to clips; returns (rig, the capture
    core makes of them)."""
    fresh()
    props = bpy.context.scene.lampcap
    props.front_path, props.left_path, props.right_path = takes
    props.mode, props.smoothing_hz, props.ground_contact = mode, 0.0, False
    assert bpy.ops.lampcap.capture() == {'FINISHED'}
    rig = bpy.context.active_object
    assert bpy.ops.lampcap.send_tracks_to_clips() == {'FINISHED'}
    capture = pipeline.capture(*props.video_paths(), capture_ops.capture_settings(bpy.context),
                               cache_dir=properties.cache_dir())
    return rig, capture


def _clip(rig, view):
    return bpy.data.movieclips[rig[clip_tracks.CLIPS_PROP][view]]


def test_pixels_and_markers_convert_both_ways():
    """Pixel (x, y) of a w x h take, origin at the top-left pixel's centre, y down, is marker
    ((x + 0.5) / w, 1 - (y + 0.5) / h); a missing lamp is disabled at its last position."""
    xy = np.array([[[-0.5, -0.5]], [[319.5, 239.5]], [[np.nan, np.nan]], [[100.0, 60.0]]])
    state = np.array([[MEASURED], [3], [MISSING], [MEASURED]], np.uint8)
    co, enabled = clip_markers.to_markers(xy, state, 320, 240)
    np.testing.assert_allclose(co[:, 0], [[0, 1], [1, 0], [1, 0], [100.5 / 320, 1 - 60.5 / 240]])
    assert enabled[:, 0].tolist() == [True, True, False, True]
    back = clip_markers.from_markers(co, enabled, 320, 240)
    np.testing.assert_allclose(back, xy)


def test_round_trip_keeps_every_position_and_state(jj_takes):
    """Every take's track read back from its clip is the capture's: positions within 0.01 px,
    every state (split, predicted, interpolated too), missing where disabled; the solve from
    the untouched clips is the capture's."""
    rig, capture = _captured(jj_takes)
    assert set(rig[clip_tracks.CLIPS_PROP].keys()) == {"front", "left", "right"}
    for view, sent in capture.tracks.items():
        clip = _clip(rig, view)
        assert clip.frame_start == bpy.context.scene.frame_start
        assert [t.name for t in clip.tracking.tracks] == list(LAMPS)
        marker = clip.tracking.tracks["head"].markers.find_frame(1, exact=True)
        x, y = sent.xy[0, LAMP_INDEX["head"]]
        assert tuple(marker.co) == pytest.approx(((x + 0.5) / 320, 1 - (y + 0.5) / 240),
                                                 abs=1e-6)
        track, edited = clip_tracks.read_track(clip)
        assert edited == 0
        np.testing.assert_array_equal(track.state, sent.state)
        np.testing.assert_array_equal(np.isnan(track.xy), np.isnan(sent.xy))
        assert np.nanmax(np.abs(track.xy - sent.xy)) < 0.01
        np.testing.assert_array_equal(track.confidence, sent.confidence)
    states = np.concatenate([t.state.ravel() for t in capture.tracks.values()])
    assert {MEASURED, MISSING} < set(states.tolist())  # the sample has more than these two
    solved, edited = clip_tracks.solve_from_clips(rig, capture_ops.capture_settings(bpy.context))
    assert edited == {"front": 0, "left": 0, "right": 0}
    np.testing.assert_allclose(solved.joints, capture.joints, atol=1e-4)
    np.testing.assert_allclose(solved.rest_joints, capture.rest_joints, atol=1e-4)
    assert len(capture.report["doubtful"]["right"]) == 4             # the sample's
    assert solved.report["doubtful"] == capture.report["doubtful"]   # nothing edited
    assert [w for w in solved.warnings if w.startswith("doubtful identity")] == \
        [w for w in capture.warnings if w.startswith("doubtful identity")]


def test_a_moved_marker_changes_that_lamp_alone(jj_takes):
    """The user moves wrist.L's front marker on one frame (as fixing it with the tracker
    would): after Solve from Clips only wrist.L's joint on that frame moves, by about the shift
    in pixels (front-only mode: a wrist is the end of its chain), nothing before it changes,
    and the new action on the same rig follows the new joints."""
    rig, capture = _captured(jj_takes, mode="front_only")
    assert set(rig[clip_tracks.CLIPS_PROP].keys()) == {"front"}
    settings = capture_ops.capture_settings(bpy.context)
    untouched, _ = clip_tracks.solve_from_clips(rig, settings)  # markers are 32-bit floats
    np.testing.assert_allclose(untouched.joints, capture.joints, atol=1e-3)
    marker = _clip(rig, "front").tracking.tracks["wrist.L"].markers.find_frame(FRAME + 1,
                                                                                exact=True)
    marker.co = (marker.co[0] + SHIFT[0] / 320, marker.co[1] - SHIFT[1] / 240)
    track, edited = clip_tracks.read_track(_clip(rig, "front"))
    assert edited == 1 and track.state[FRAME, LAMP_INDEX["wrist.L"]] == MEASURED
    np.testing.assert_allclose(track.xy[FRAME, LAMP_INDEX["wrist.L"]]
                               - capture.tracks["front"].xy[FRAME, LAMP_INDEX["wrist.L"]],
                               SHIFT, atol=0.01)
    solved, _ = clip_tracks.solve_from_clips(rig, settings)
    moved = np.linalg.norm(solved.joints - untouched.joints, axis=-1)
    assert moved[:FRAME].max() < 1e-6 and moved[FRAME + 1:].max() < 1e-6
    others = np.delete(moved[FRAME], LAMP_INDEX["wrist.L"])
    assert others.max() < 1e-6
    assert moved[FRAME, LAMP_INDEX["wrist.L"]] > 0.08  # 12.8 px at about 100 px a metre
    before = rig.animation_data.action
    assert bpy.ops.lampcap.solve_from_clips() == {'FINISHED'}
    assert bpy.context.active_object == rig and rig.animation_data.action != before
    assert all(len(fc.keyframe_points) == capture.frame_count
               for fc in channelbag_fcurves(rig))
    start = bpy.context.scene.frame_start
    assert direction_errors_deg(rig, solved.joints, start, [0, FRAME - 1, FRAME]).max() < 0.1
    assert direction_errors_deg(rig, capture.joints, start, [FRAME]).max() > 1.0


def test_a_disabled_marker_is_missing(jj_takes):
    """A marker the user disables is a missing lamp on that frame; its neighbours keep their
    states."""
    rig, capture = _captured(jj_takes, mode="front_only")
    found = _clip(rig, "front").tracking.tracks["knee.R"]
    found.markers.find_frame(FRAME + 1, exact=True).mute = True
    track, edited = clip_tracks.read_track(_clip(rig, "front"))
    assert edited == 1
    lamp = LAMP_INDEX["knee.R"]
    assert track.state[FRAME, lamp] == MISSING and np.isnan(track.xy[FRAME, lamp]).all()
    sent = capture.tracks["front"].state.copy()
    sent[FRAME, lamp] = MISSING
    np.testing.assert_array_equal(track.state, sent)


def test_a_missing_clip_changes_nothing(jj_takes):
    """With one take's clip deleted, Solve from Clips says which and changes nothing."""
    rig, _ = _captured(jj_takes)
    name = rig[clip_tracks.CLIPS_PROP]["left"]
    bpy.data.movieclips.remove(bpy.data.movieclips[name])
    scene = bpy.context.scene
    before = (datablocks(), rig.animation_data.action.name, scene.frame_start, scene.frame_end,
              dict(rig.items()).keys())
    with pytest.raises(RuntimeError, match=rf"the left take's clip {name} is not in this file"):
        bpy.ops.lampcap.solve_from_clips()
    assert (datablocks(), rig.animation_data.action.name, scene.frame_start, scene.frame_end,
            dict(rig.items()).keys()) == before


def test_the_operators_need_a_captured_rig():
    """Without a captured LampCap rig active, both buttons are disabled and say why."""
    fresh()
    for op in (bpy.ops.lampcap.send_tracks_to_clips, bpy.ops.lampcap.solve_from_clips):
        assert not op.poll()
        with pytest.raises(RuntimeError, match="Make a captured LampCap rig active"):
            op()


def test_sending_again_reuses_the_clips(jj_takes):
    """Sending the tracks again rewrites the rig's own clips (no new ones) to the capture's
    tracks, undoing what was edited in them."""
    rig, _ = _captured(jj_takes, mode="front_only")
    names = rig[clip_tracks.CLIPS_PROP].to_dict()
    clip = _clip(rig, "front")
    clip.tracking.tracks["head"].markers.find_frame(FRAME + 1, exact=True).mute = True
    assert clip_tracks.read_track(clip)[1] == 1
    assert bpy.ops.lampcap.send_tracks_to_clips() == {'FINISHED'}
    assert rig[clip_tracks.CLIPS_PROP].to_dict() == names and len(bpy.data.movieclips) == 1
    assert clip_tracks.read_track(clip)[1] == 0
