"""The reference camera with real bpy and the sample capture: through <rig>_front the rig's
joints land on the front video's lamps, and each rig of a take has its own camera."""
from __future__ import annotations

import os

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from scene_state import fresh  # noqa: E402

from lampcap.core.lamps import BONES, LAMP_INDEX, LAMPS  # noqa: E402
from lampcap.lampcap_addon import capture_scene, reference  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.usefixtures("registered")]


def _bone_ends(arm) -> dict:
    """The posed rig's bone ends in the world, by the lamp (or point) each sits on."""
    points = {}
    for b in arm.pose.bones:
        spec = next(s for s in BONES if s.name == b.name)
        points[spec.head] = arm.matrix_world @ b.head
        points[spec.tail] = arm.matrix_world @ b.tail
    return points


def test_the_reference_camera_shows_the_rig_over_the_front_take(sample_capture, sample_takes):
    """Through the camera <take>_front, the rig's joints land on the front video's lamps."""
    fresh()
    scene = bpy.context.scene
    applied = capture_scene.apply_capture(bpy.context, sample_capture, reference_camera=True)
    camera = applied.camera
    assert camera.name == "jumping_jacks_front" and scene.camera == camera
    background = camera.data.background_images[0]
    assert camera.data.show_background_images
    assert background.image.source == 'MOVIE'
    assert os.path.samefile(bpy.path.abspath(background.image.filepath), sample_takes[0])
    assert background.image_user.frame_start == scene.frame_start
    assert background.image_user.frame_duration == sample_capture.frame_count
    assert (scene.render.resolution_x, scene.render.resolution_y) == (320, 240)
    arm = applied.armature
    front = sample_capture.tracks["front"].xy
    errors = []
    for k in (0, 30, 65, 100, sample_capture.frame_count - 1):
        scene.frame_set(scene.frame_start + k)
        points = _bone_ends(arm)
        lamps = [n for n in LAMPS if n in points and np.isfinite(front[k, LAMP_INDEX[n]]).all()]
        px = reference.project(camera, scene, [points[n] for n in lamps])
        errors += list(np.linalg.norm(px - front[k, [LAMP_INDEX[n] for n in lamps]], axis=-1))
    errors = np.array(errors)
    assert np.median(errors) < 2.0 and np.percentile(errors, 95) < 6.0, errors
    # Again: the camera is updated in place, not duplicated.
    cameras = len(bpy.data.cameras)
    bpy.context.view_layer.objects.active = arm
    assert bpy.ops.lampcap.reference_camera() == {'FINISHED'}
    assert len(bpy.data.cameras) == cameras


def test_each_rig_of_a_take_gets_its_own_reference_camera(sample_capture):
    """Two rigs of one take (jumping_jacks, jumping_jacks.001): each has its camera
    <rig>_front, and setting up the second does not move the first's."""
    fresh()
    first = capture_scene.apply_capture(bpy.context, sample_capture, reference_camera=True)
    second = capture_scene.apply_capture(bpy.context, sample_capture, new_rig=True)
    second.armature.location.x = 2.0
    bpy.context.view_layer.update()
    where = first.camera.matrix_world.copy()
    camera = reference.set_up_camera(bpy.context, second.armature)
    assert first.camera.name == "jumping_jacks_front"
    assert camera != first.camera and camera.name == "jumping_jacks.001_front"
    assert first.camera.matrix_world == where
    assert camera.matrix_world.translation.x == pytest.approx(where.translation.x + 2.0)
    assert reference.set_up_camera(bpy.context, second.armature) == camera


def test_a_simultaneous_capture_gets_every_solved_camera_over_its_take(tmp_path):
    """Takes filmed at once: <rig>_front, <rig>_left and <rig>_right at the solved poses, each
    with its own take behind it from the frame that shows the front's first; through each,
    the rig's joints land on that camera's lamps (median under 1 px of 360 rows)."""
    from simultaneous_rig import rig_tracks

    from lampcap.core.multiview import timing
    from lampcap.core.reconstruct.modes import joints_from_tracks
    from lampcap.core.reconstruct.perspective import HEAD_TO_ANKLE_FRACTION
    from lampcap.core.settings import Settings
    from lampcap.core.values import Capture

    tracks, truth = rig_tracks({"front": 0.0, "left": 0.52, "right": -0.41},
                               {"front": 30.0, "left": 30.0, "right": 30.0}, folder=tmp_path)
    first = truth["front"][0]
    height = (first[0, 2] - first[[13, 14], 2].mean()) / HEAD_TO_ANKLE_FRACTION
    settings = Settings(mode="simultaneous", subject_height=height, smoothing_hz=0.0,
                        ground_contact=False)
    joints, rest, maps, details = joints_from_tracks(tracks, settings)
    capture = Capture("sim", 30.0, joints, rest, tracks, maps,
                      {"cameras": details["cameras"]})
    fresh()
    scene = bpy.context.scene
    applied = capture_scene.apply_capture(bpy.context, capture, settings=settings,
                                          reference_camera=True)
    assert scene.camera == applied.camera and applied.camera.name == "sim_front"
    arm = applied.armature
    for view in ("front", "left", "right"):
        camera = bpy.data.objects[f"sim_{view}"]
        user = camera.data.background_images[0].image_user
        offset = details["cameras"][view].get("offset_frames", 0.0)
        assert user.frame_start - scene.frame_start == max(0, -round(offset))
        assert user.frame_offset == max(0, round(offset))
        s = details["side_frames"].get(view, np.arange(capture.frame_count, dtype=float))
        at = timing.resample(tracks[view].xy, s)          # the take at the front's instants
        errors = []
        for k in range(5, capture.frame_count, 15):
            scene.frame_set(scene.frame_start + k)
            points = _bone_ends(arm)
            seen = at[k]
            lamps = [n for n in points
                     if n in LAMP_INDEX and np.isfinite(seen[LAMP_INDEX[n]]).all()]
            if not lamps:                     # this camera was not filming then
                continue
            px = reference.project(camera, scene, [points[n] for n in lamps])
            errors += list(np.linalg.norm(px - seen[[LAMP_INDEX[n] for n in lamps]], axis=-1))
        assert len(errors) > 20 and np.median(errors) < 1.0, (view, np.median(errors))
