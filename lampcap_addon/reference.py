"""The front take as a reference: a camera aligned with the front view, the video behind it.
In the simultaneous mode every camera the capture solved, each with its take behind it.

Looking through the camera ``<rig>_front`` shows the armature over the front video, frame by
frame: scene frame ``frame_start + k`` shows video frame k, the same mapping the keys use. Each
rig has its own camera (``walk_front``, ``walk.001_front``): two rigs of one take, from two
calibrations or heights, are fitted to the front view apart.

The camera is core's pinhole model of the front view (core.perspective): level, looking along
+Y, at the distance and height fitted to the base frame, with the capture's vertical field of
view. The fit is stored on the armature when it is keyed (custom properties ``lampcap_*``), so
the camera can be set up later from the rig alone.
"""
from __future__ import annotations

import math
import os

import bpy
import numpy as np
from mathutils import Euler, Matrix, Vector

from ..core.errors import LampcapError

#: Custom properties on the armature: the front take and its fitted camera.
FRONT_PROP = "lampcap_front"
CAMERA_PROP = "lampcap_camera"
#: Custom property on the armature: the side cameras the simultaneous mode solved, by view.
SIDES_PROP = "lampcap_side_cameras"
#: Custom property on a reference camera object: the name of the rig it was set up for.
REFERENCE_PROP = "lampcap_reference"


def camera_fit(capture, settings=None) -> dict | None:
    """The front camera of a capture: location (armature space), vertical field of view,
    frame size and length (and its matrix where the simultaneous mode solved it: solved_fits);
    None if the capture has no front track."""
    from ..core.reconstruct import perspective
    from ..core.reconstruct.modes import hold_missing
    from ..core.settings import Settings

    track = capture.tracks.get("front") if capture.tracks else None
    if track is None:
        return None
    solved = solved_fits(capture)
    if "front" in solved:
        return solved["front"]
    settings = settings or Settings()
    base = min(settings.base_frame, track.xy.shape[0] - 1)
    filled, _ = hold_missing(track.xy[:base + 1])
    info = track.info
    view = perspective.fit_view(filled[base], info.width, info.height, settings.fov_deg,
                                settings.subject_height)
    x = -(view.across0 - view.centre[0]) * view.distance / view.focal
    return {"location": (float(x), float(-view.distance), float(view.camera_z)),
            "fov_deg": float(settings.fov_deg), "width": int(info.width),
            "height": int(info.height), "frames": int(track.xy.shape[0])}


def solved_fits(capture) -> dict[str, dict]:
    """view -> the camera the simultaneous mode solved for that take (report.json's
    ``cameras``): its matrix (camera to armature space, Blender's axes: looking along -Z, +Y
    up, as 16 floats by rows), vertical field of view, frame size, length, the take's frame
    showing the front's frame 0 (``offset``) and its video; empty in the other modes."""
    cameras = (capture.report or {}).get("cameras") or {}
    fits = {}
    for view, cam in cameras.items():
        track = capture.tracks.get(view)
        if track is None:
            continue
        to_world = np.array(cam["rotation"], float).T @ np.diag([1.0, -1.0, -1.0])
        matrix = np.eye(4)
        matrix[:3, :3], matrix[:3, 3] = to_world, cam["position_m"]
        fits[view] = {"location": [float(v) for v in cam["position_m"]],
                      "matrix": [float(v) for v in matrix.ravel()],
                      "fov_deg": float(cam["fov_deg"]), "width": int(track.info.width),
                      "height": int(track.info.height), "frames": int(track.xy.shape[0]),
                      "offset": float(cam.get("offset_frames", 0.0)),
                      "path": os.path.abspath(track.info.path)}
    return fits


def store_fit(armature: bpy.types.Object, capture, settings=None) -> None:
    """Remember the capture's front take and camera on the armature (custom properties), and
    the side cameras the simultaneous mode solved (SIDES_PROP)."""
    fit = camera_fit(capture, settings)
    if fit is None:
        return
    armature[FRONT_PROP] = os.path.abspath(capture.tracks["front"].info.path)
    armature[CAMERA_PROP] = {key: fit[key] for key in
                             ("location", "matrix", "fov_deg", "width", "height", "frames")
                             if key in fit}
    sides = {v: f for v, f in solved_fits(capture).items() if v != "front"}
    if sides:
        armature[SIDES_PROP] = sides
    elif SIDES_PROP in armature:
        del armature[SIDES_PROP]


def has_fit(armature) -> bool:
    return armature is not None and FRONT_PROP in armature and CAMERA_PROP in armature


def set_up_camera(context: bpy.types.Context, armature: bpy.types.Object) -> bpy.types.Object:
    """Create (or update) the camera ``<rig>_front`` with the front video as its background,
    and, for a simultaneous capture, ``<rig>_left`` / ``<rig>_right`` where the side cameras
    were solved, each with its take behind it from the frame that shows the front's first.

    The cameras are linked to the armature's collection and placed relative to the armature
    (if the rig was moved, they move with it). The scene's render size becomes the front
    video's, so the camera frame matches it; the front camera becomes the scene camera only if
    the scene has none. Returns the front camera object.

    Raises
    ------
    LampcapError
        If the armature has no stored front take, or a video cannot be loaded.
    """
    if not has_fit(armature):
        raise LampcapError(f"{armature.name}: no front take is known for this rig; capture it "
                           "with LampCap first")
    path = armature[FRONT_PROP]
    fit = armature[CAMERA_PROP].to_dict()
    if not os.path.isfile(path):
        raise LampcapError(f"{path}: the front take is no longer there; it is the reference "
                           "video of the camera")
    scene = context.scene
    camera = _camera(context, armature, "front", fit, path)
    for view, side in (armature[SIDES_PROP].to_dict() if SIDES_PROP in armature else {}).items():
        if os.path.isfile(side["path"]):
            _camera(context, armature, view, side, side["path"])
    scene.render.resolution_x = int(fit["width"])
    scene.render.resolution_y = int(fit["height"])
    scene.render.resolution_percentage = 100
    if scene.camera is None:
        scene.camera = camera
    return camera


def _camera(context, armature, view: str, fit: dict, path: str) -> bpy.types.Object:
    """The camera ``<rig>_<view>`` (made, or the one set up before, updated) at `fit`, with
    the video `path` as its background from the frame showing the front's first."""
    name = f"{armature.name}_{view}"
    scene = context.scene
    camera = bpy.data.objects.get(name)
    if camera is None or camera.type != 'CAMERA' or camera.get(REFERENCE_PROP) != armature.name \
            or camera.library is not None:
        data = bpy.data.cameras.new(name)
        camera = bpy.data.objects.new(name, data)
        camera[REFERENCE_PROP] = armature.name
        collection = armature.users_collection[0] if armature.users_collection \
            else scene.collection
        collection.objects.link(camera)
    data = camera.data
    data.sensor_fit = 'VERTICAL'
    data.angle_y = math.radians(float(fit["fov_deg"]))
    data.clip_start, data.clip_end = 0.05, 100.0
    if "matrix" in fit:
        local = Matrix(np.reshape(fit["matrix"], (4, 4)).tolist())
    else:
        local = Matrix.Translation(Vector(fit["location"])) @ Euler(
            (math.pi / 2, 0.0, 0.0)).to_matrix().to_4x4()
    camera.matrix_world = armature.matrix_world @ local
    try:
        image = bpy.data.images.load(path, check_existing=True)
    except RuntimeError as e:
        raise LampcapError(f"{path}: Blender cannot load the {view} take as a movie ({e})") from e
    if image.source != 'MOVIE':
        image.source = 'MOVIE'
    data.show_background_images = True
    background = data.background_images[0] if len(data.background_images) else \
        data.background_images.new()
    background.source = 'IMAGE'
    background.image = image
    background.alpha = 1.0
    background.display_depth = 'BACK'
    background.frame_method = 'FIT'
    user = background.image_user
    first = int(round(float(fit.get("offset", 0.0))))        # the take's frame at front 0
    user.frame_start = scene.frame_start + max(0, -first)
    user.frame_offset = max(0, first)
    user.frame_duration = int(fit["frames"])
    user.use_auto_refresh = True
    return camera


def project(camera: bpy.types.Object, scene: bpy.types.Scene, points) -> np.ndarray:
    """Pixel coordinates (OpenCV's: origin at the centre of the top-left pixel, y down) of
    world points seen through `camera` with the scene's render size."""
    from bpy_extras.object_utils import world_to_camera_view

    w, h = scene.render.resolution_x, scene.render.resolution_y
    out = []
    for p in points:
        ndc = world_to_camera_view(scene, camera, Vector(p))
        out.append((ndc.x * w - 0.5, (1.0 - ndc.y) * h - 0.5))
    return np.array(out)
