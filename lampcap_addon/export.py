"""Export a LampCap armature (and its body) with Blender's own FBX, glTF and BVH exporters,
as they are or for a game engine (engines.py: Unity, Unreal, Godot) or a Y-up BVH."""
from __future__ import annotations

import os
from contextlib import contextmanager

import addon_utils
import bpy

from ..core.errors import LampcapError, error_line
from . import engines
from .rigs import in_view_layer

#: File extension -> (exporter add-on module, what the format is called).
FORMATS: dict[str, tuple[str, str]] = {
    ".fbx": ("io_scene_fbx", "FBX"),
    ".glb": ("io_scene_gltf2", "glTF binary"),
    ".gltf": ("io_scene_gltf2", "glTF"),
    ".bvh": ("io_anim_bvh", "BVH"),
}


def _ensure_exporter(module: str) -> None:
    """Enable Blender's bundled exporter add-on if it is not enabled."""
    loaded_default, loaded_state = addon_utils.check(module)
    if not loaded_state:
        addon_utils.enable(module, default_set=True)
        if not addon_utils.check(module)[1]:
            raise LampcapError(f"Blender's exporter add-on {module} could not be enabled")


@contextmanager
def _only_selected(context: bpy.types.Context, objects, active):
    """Select exactly `objects` and make `active` active for the block, then restore."""
    view_layer = context.view_layer
    was_active = view_layer.objects.active
    was_selected = {o.name for o in view_layer.objects if o.select_get()}
    try:
        for obj in view_layer.objects:
            obj.select_set(obj in objects)
        view_layer.objects.active = active
        with context.temp_override(active_object=active, object=active,
                                   selected_objects=list(objects)):
            yield
    finally:
        for obj in view_layer.objects:
            obj.select_set(obj.name in was_selected)
        view_layer.objects.active = was_active


def _frame_range(context: bpy.types.Context) -> tuple[int, int]:
    return context.scene.frame_start, context.scene.frame_end


@contextmanager
def _action_as_only_strip(armature: bpy.types.Object):
    """For the block, the armature's action is also its only unmuted NLA strip (the user's own
    tracks muted), then all is as it was.

    The FBX exporter writes a strip as a take of that name starting at time 0, so a take keyed
    from frame 1 re-imports on frame 1; its scene-wide take would start at frame 1 / fps, one
    frame late after Blender's importer (which puts time 0 on frame 1).
    """
    anim = armature.animation_data
    action = anim.action if anim else None
    if action is None:
        yield
        return
    slot = getattr(anim, "action_slot", None)       # Blender 4.4+: slotted actions
    muted = [(track, track.mute) for track in anim.nla_tracks]
    for track, _ in muted:
        track.mute = True
    track = anim.nla_tracks.new()
    try:
        strip = track.strips.new(action.name, int(action.frame_range[0]), action)
        if slot is not None:
            strip.action_slot = slot
        yield
    finally:
        anim.nla_tracks.remove(track)
        for track, mute in muted:
            track.mute = mute
        anim.action = action
        if slot is not None:
            anim.action_slot = slot


def export_armature(context: bpy.types.Context, armature: bpy.types.Object,
                    filepath: str, engine: str | None = None, y_up: bool = False,
                    in_place: bool = False) -> str:
    """Write `armature`, its body meshes and its animation to `filepath`; return the path.

    The format follows the extension: ``.fbx`` (armature + meshes, no leaf bones, the action
    baked as one take named after it, starting at time 0), ``.glb`` / ``.gltf`` (binary or
    separate glTF, the animation starting at time 0), ``.bvh`` (the armature's motion over the
    scene's frame range, in Blender's axes, Z up, or with `y_up` Y up as most BVH tools
    assume). `engine` (``unity``, ``unreal``, ``godot``: engines.engines()) exports for that
    engine: its axes, scale, leaf bones, bone names and root, from a temporary copy of the rig.
    `in_place` writes the clip on the spot (engines.remove_travel: the root's travel over the
    floor taken out, its height kept), also from a copy. Works headless.

    Raises
    ------
    LampcapError
        If the extension is not one of these (or not the engine's), the object is not an
        armature, the folder does not exist or the exporter fails.
    """
    if armature is None or armature.type != 'ARMATURE':
        raise LampcapError("select a LampCap armature to export")
    filepath = os.path.abspath(bpy.path.abspath(filepath))
    ext = os.path.splitext(filepath)[1].lower()
    if ext not in FORMATS:
        raise LampcapError(f"{filepath}: can export only {', '.join(FORMATS)} files")
    try:
        preset = engines.preset_for(engine, ext) if engine else None
    except LampcapError as e:
        raise LampcapError(f"{filepath}: {e}") from e
    folder = os.path.dirname(filepath)
    if not os.path.isdir(folder):
        raise LampcapError(f"{filepath}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK) or os.path.isdir(filepath):
        raise LampcapError(f"{filepath}: cannot write there (check the folder's permissions "
                           "and that no folder has this name)")
    module, _ = FORMATS[ext]
    _ensure_exporter(module)
    layer = context.view_layer
    if not in_view_layer(armature, layer):
        raise LampcapError(f"{armature.name} is not in the view layer; include its collection "
                           "to export it")
    try:
        if preset is None and not in_place:
            objects = [armature, *[c for c in armature.children_recursive
                                   if c.type == 'MESH' and in_view_layer(c, layer)]]
            result = _write(context, armature, objects, filepath, ext, {})
        else:
            with engines.engine_rig(context, armature, preset or {"bones": {}}) as (rig,
                                                                                   objects):
                if in_place:
                    engines.remove_travel(rig)
                result = _write(context, rig, objects, filepath, ext, preset or {})
        if ext == ".bvh" and y_up and 'FINISHED' in result:
            engines.bvh_to_y_up(filepath)
    except RuntimeError as e:
        raise LampcapError(f"{filepath}: the {FORMATS[ext][1]} exporter failed: "
                           f"{error_line(str(e)) or 'unknown error'}") from e
    if 'FINISHED' not in result or not os.path.isfile(filepath):
        raise LampcapError(f"{filepath}: the {FORMATS[ext][1]} exporter wrote nothing")
    return filepath


def _write(context, armature, objects, filepath: str, ext: str, preset: dict) -> set[str]:
    """Run Blender's exporter for `ext` on `objects` (`armature` active) with the preset's
    axes, scale and leaf bones (an empty preset: Blender's defaults, no leaf bones)."""
    start, end = _frame_range(context)
    with _only_selected(context, objects, armature):
        if ext == ".fbx":
            axes = ({"axis_up": preset["axis_up"], "axis_forward": preset["axis_forward"],
                     "apply_scale_options": preset["fbx_scale"]} if preset else {})
            with _action_as_only_strip(armature):
                return bpy.ops.export_scene.fbx(
                    filepath=filepath, check_existing=False, use_selection=True,
                    object_types={'ARMATURE', 'MESH'},
                    add_leaf_bones=bool(preset.get("leaf_bones", False)),
                    bake_anim=True, bake_anim_use_all_bones=True,
                    bake_anim_use_nla_strips=True, bake_anim_use_all_actions=False,
                    bake_anim_force_startend_keying=True, bake_anim_simplify_factor=0.0,
                    **axes)
        if ext in (".glb", ".gltf"):
            return bpy.ops.export_scene.gltf(
                filepath=filepath, check_existing=False,
                export_format='GLB' if ext == ".glb" else 'GLTF_SEPARATE',
                use_selection=True, export_animations=True,
                export_animation_mode='ACTIVE_ACTIONS',
                export_force_sampling=True, export_optimize_animation_size=False,
                export_anim_slide_to_zero=True, export_skins=True,
                export_materials='NONE', export_yup=True)
        return bpy.ops.export_anim.bvh(
            filepath=filepath, check_existing=False, frame_start=start,
            frame_end=end, rotate_mode='NATIVE', root_transform_only=False)
