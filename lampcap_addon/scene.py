"""Put a capture into the scene: armature, body, action and keys, all or nothing.

This is the one function both the operator and the batch script call.
"""
from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np

from ..core import rig
from ..core.errors import LampcapError
from ..core.types import Capture
from . import armature as armature_builder
from . import body as body_builder
from . import keys

#: The bpy.data collections apply_capture may add to; on failure, whatever it added is removed.
_DATA = ("objects", "meshes", "armatures", "actions", "collections", "materials")


@dataclass(frozen=True)
class Applied:
    """What apply_capture added to the scene."""

    armature: bpy.types.Object
    body: tuple[bpy.types.Object, ...]
    action: bpy.types.Action
    collection: bpy.types.Collection
    frame_start: int
    frame_end: int


def _snapshot() -> dict[str, set[int]]:
    return {kind: {id_.as_pointer() for id_ in getattr(bpy.data, kind)} for kind in _DATA}


def _remove_added(before: dict[str, set[int]]) -> None:
    """Remove every ID created since `before`; objects first so their data is free to go."""
    for kind in _DATA:
        data = getattr(bpy.data, kind)
        for id_ in [i for i in data if i.as_pointer() not in before[kind]]:
            data.remove(id_)


def apply_capture(context: bpy.types.Context, capture: Capture) -> Applied:
    """Build the capture's armature, body and keyed action in the scene, atomically.

    A new collection named after the take (in the scene's master collection) gets an armature
    named after the take with the 13 bones of ``lamps.BONES`` built from ``capture.rest_joints``,
    one ellipsoid per bone, and a NEW action ``<take>_capture`` (``.001``... if taken) keying
    every front frame: scene ``frame_start + k`` shows front frame k. The scene's fps and
    frame_end follow the capture. If anything fails, everything created is removed and the
    scene's settings are restored, then the error is raised again.

    Raises
    ------
    LampcapError
        If the capture cannot be posed (bad shapes, missing joints) or Blender is not in Object
        Mode.
    """
    if context.mode != 'OBJECT':
        raise LampcapError("switch to Object Mode before applying a capture")
    if capture.frame_count < 1:
        raise LampcapError(f"{capture.name}: the capture has no frames")
    rig.check_rest_joints(capture.rest_joints, f"{capture.name}: rest joints")
    rig.check_joints(capture.joints, f"{capture.name}: joints")
    scene = context.scene
    view_layer = context.view_layer
    saved = (scene.frame_start, scene.frame_end, scene.render.fps, scene.render.fps_base,
             view_layer.objects.active, [o for o in view_layer.objects if o.select_get()])
    before = _snapshot()
    try:
        collection = bpy.data.collections.new(capture.name)
        scene.collection.children.link(collection)
        arm = armature_builder.build_armature(context, capture.name, capture.rest_joints,
                                              collection)
        body = body_builder.build_body(arm, collection)
        channels = rig.pose_channels(armature_builder.rest_matrices(arm),
                                     np.asarray(capture.rest_joints), np.asarray(capture.joints))
        action = keys.key_pose(arm, channels, f"{capture.name}_capture", scene.frame_start)
        keys.set_timeline(scene, capture.fps, capture.frame_count)
        for obj in view_layer.objects:
            obj.select_set(False)
        arm.select_set(True)
        view_layer.objects.active = arm
    except BaseException:
        _restore(context, before, saved)
        raise
    return Applied(armature=arm, body=tuple(body), action=action, collection=collection,
                   frame_start=scene.frame_start, frame_end=scene.frame_end)


def _restore(context: bpy.types.Context, before: dict[str, set[int]], saved: tuple) -> None:
    if context.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    _remove_added(before)
    scene = context.scene
    frame_start, frame_end, fps, fps_base, active, selected = saved
    scene.frame_start, scene.frame_end = frame_start, frame_end
    scene.render.fps, scene.render.fps_base = fps, fps_base
    view_layer = context.view_layer
    view_layer.update()  # drop the removed objects from the layer's object list
    view_layer.objects.active = active
    for obj in view_layer.objects:
        if obj is not None:
            obj.select_set(obj in selected)
