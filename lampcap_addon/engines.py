"""Engine-ready exports: the presets in presets/engines/ (Unity, Unreal, Godot), the rig copy
they are exported from, and a BVH turned Y up.

A preset (JSON, "format": "lampcap-engine-preset") gives the formats it is for, the file's
axes (axis_up, axis_forward), the FBX scale option, whether leaf bones are added, the name the
armature object is exported under (Unreal: "root", which its importer makes the root bone),
where root motion goes ("root_bone": the travel stays on the root bone, pelvis or Hips) and
the bone names (lampcap bone -> engine bone). The rig itself is never renamed: the export is
made from a temporary copy (engine_rig) that is removed afterwards.
"""
from __future__ import annotations

import glob
import json
import os
import re
from contextlib import contextmanager

import bpy
import numpy as np
from scipy.spatial.transform import Rotation

from ..core.errors import LampcapError
from .rigs import in_view_layer

ENGINE_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "presets", "engines")

#: Blender's axes (Z up, the subject facing -Y) to a Y-up BVH's (the subject facing +Z), the
#: axes Blender's BVH importer assumes by default (Forward -Z, Up Y).
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def engines() -> dict[str, dict]:
    """The shipped engine presets by file stem (``unity``, ``unreal``, ``godot``)."""
    found = {}
    for path in sorted(glob.glob(os.path.join(ENGINE_DIR, "*.json"))):
        with open(path, encoding="utf-8") as f:
            preset = json.load(f)
        if preset.get("format") != "lampcap-engine-preset":
            raise LampcapError(f"{path}: not a lampcap engine preset")
        found[os.path.splitext(os.path.basename(path))[0]] = preset
    return found


def preset_for(engine: str, ext: str) -> dict:
    """The preset `engine` for a file with extension `ext`; a LampcapError naming the choices
    for an unknown engine or a format the preset is not for."""
    presets = engines()
    if engine not in presets:
        raise LampcapError(f"engine {engine!r}: use one of {', '.join(presets)}")
    preset = presets[engine]
    if ext not in preset["formats"]:
        raise LampcapError(f"the {preset['name']} preset writes {' or '.join(preset['formats'])}"
                           f" files, not {ext}")
    return preset


def _slot_like(action, slot):
    """The slot of `action` (a copy) with `slot`'s identifier (Blender 4.4+), else None."""
    if slot is None or not hasattr(action, "slots"):
        return None
    return next((s for s in action.slots if s.identifier == slot.identifier), None)


def _fcurves(obj: bpy.types.Object) -> list:
    """The F-curves of the object's action (its slot's channelbag on Blender 4.4+)."""
    from bpy_extras import anim_utils

    anim = obj.animation_data
    get = getattr(anim_utils, "action_get_channelbag_for_slot", None)
    if get is not None and hasattr(anim.action, "slots"):
        bag = get(anim.action, anim.action_slot)
        return list(bag.fcurves) if bag is not None else []
    return list(anim.action.fcurves)


def _rename_paths(fcurves, names: dict[str, str]) -> None:
    """Point F-curves of ``pose.bones["old"]`` at ``pose.bones[names[old]]``."""
    def renamed(match):
        return f'pose.bones["{names.get(match.group(1), match.group(1))}"]'

    for fcurve in fcurves:
        fcurve.data_path = re.sub(r'pose\.bones\["([^"]+)"\]', renamed, fcurve.data_path)


@contextmanager
def engine_rig(context: bpy.types.Context, armature: bpy.types.Object, preset: dict):
    """For the block, a copy of `armature` (its data, action and body meshes) with the preset's
    bone names and object name, linked to the scene; yields (copy, [copy, *its meshes]).
    Everything copied is removed afterwards; the original is not touched."""
    rig = armature.copy()
    rig.data = armature.data.copy()
    made_action = None
    anim = armature.animation_data
    if anim is not None and anim.action is not None:
        made_action = anim.action.copy()
        rig.animation_data.action = made_action
        slot = _slot_like(made_action, getattr(anim, "action_slot", None))
        if slot is not None:
            rig.animation_data.action_slot = slot
    collection = context.scene.collection
    collection.objects.link(rig)
    pairs = [(armature, rig)]
    for child in armature.children:
        if child.type == 'MESH' and in_view_layer(child, context.view_layer):
            mesh = child.copy()
            mesh.parent = rig
            collection.objects.link(mesh)
            pairs.append((child, mesh))
    names = [(original, original.name) for original, _ in pairs]
    try:
        for original, copy in pairs:     # the copies are written under the originals' names
            name = original.name
            original.name = f"{name} (exporting)"
            copy.name = name
        for bone in rig.data.bones:
            bone.name = preset["bones"].get(bone.name, bone.name)
        if made_action is not None:     # Blender 4.2 does not rename a copied action's paths
            _rename_paths(_fcurves(rig), preset["bones"])
        if preset.get("armature_name"):
            rig.name = preset["armature_name"]
        context.view_layer.update()
        yield rig, [copy for _, copy in pairs]
    finally:
        data = rig.data
        for _, copy in pairs:
            bpy.data.objects.remove(copy)
        for original, name in names:
            original.name = name
        bpy.data.armatures.remove(data)
        if made_action is not None:
            bpy.data.actions.remove(made_action)


def remove_travel(rig: bpy.types.Object) -> None:
    """Key `rig`'s root bone in place: its travel over the floor (world X and Y) taken out, its
    height kept, so that the clip walks on the spot, as game engines' "in place" clips do. The
    root stays where it is on the action's first key; the rest of the pose is untouched."""
    root = next(b for b in rig.data.bones if b.parent is None)
    path = f'pose.bones["{root.name}"].location'
    curves = {fc.array_index: fc for fc in _fcurves(rig) if fc.data_path == path}
    if sorted(curves) != [0, 1, 2]:
        return
    frames = sorted({round(k.co[0], 6) for fc in curves.values() for k in fc.keyframe_points})
    local = np.array([[curves[axis].evaluate(f) for axis in range(3)] for f in frames])
    to_world = np.array(rig.matrix_world.to_3x3().normalized()) @ np.array(
        root.matrix_local.to_3x3())
    world = local @ to_world.T
    world[:, :2] = world[0, :2]
    kept = dict(zip(frames, world @ np.linalg.inv(to_world).T))
    for axis, fcurve in curves.items():
        for key in fcurve.keyframe_points:
            value = kept[round(key.co[0], 6)][axis]
            shift = value - key.co[1]
            key.co[1] = value
            key.handle_left[1] += shift
            key.handle_right[1] += shift
        fcurve.update()


def bvh_to_y_up(path: str) -> None:
    """Rewrite the BVH file `path`, written by Blender's exporter in Blender's axes (Z up), in
    Y-up axes (Z_UP_TO_Y_UP): offsets and positions turned, each rotation R written as
    M R M^T in the joint's own channel order."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    m = Z_UP_TO_Y_UP
    channels, start = [], None
    for i, line in enumerate(lines):
        words = line.split()
        if words[:1] == ["OFFSET"]:
            turned = m @ np.array([float(w) for w in words[1:4]])
            lines[i] = line[:line.index("OFFSET")] + "OFFSET " + " ".join(
                f"{v:.6f}" for v in turned)
        elif words[:1] == ["CHANNELS"]:
            channels.append(words[2:])
        elif line.startswith("Frame Time:"):
            start = i + 1
            break
    if start is None:
        raise LampcapError(f"{path}: not a BVH file (no MOTION section)")
    rows = [i for i in range(start, len(lines)) if lines[i].strip()]
    motion = np.array([[float(w) for w in lines[i].split()] for i in rows]).reshape(len(rows), -1)
    column = 0
    for names in channels:
        positions = [k for k, n in enumerate(names) if n.endswith("position")]
        turns = [k for k, n in enumerate(names) if n.endswith("rotation")]
        if positions:
            cols = [column + k for k in positions]
            motion[:, cols] = motion[:, cols] @ m.T
        if turns:
            cols = [column + k for k in turns]
            order = "".join(names[k][0].upper() for k in turns)
            r = Rotation.from_euler(order, motion[:, cols], degrees=True).as_matrix()
            motion[:, cols] = Rotation.from_matrix(m @ r @ m.T).as_euler(order, degrees=True)
        column += len(names)
    for i, values in zip(rows, motion):
        lines[i] = " ".join(f"{v:.6f}" for v in values) + " "
    text = re.sub(r"\n+$", "\n", "\n".join(lines))
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)
