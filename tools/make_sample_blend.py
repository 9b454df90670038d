"""Build sample_blend/lamp_rig.blend: a performer wearing lampcap's 15 lamps, and its 3 cameras.

Open the file, pick a camera (front, left or right), render the animation: that is one take for
lampcap. Run with the ``bpy`` module or with Blender::

    python tools/make_sample_blend.py                        # writes sample_blend/lamp_rig.blend
    blender -b -P tools/make_sample_blend.py                 # the same with Blender itself
    python tools/make_sample_blend.py --bvh sample_blend/mocap/13_29_twist_clip.bvh \\
        --out /tmp/twist.blend --render-takes /tmp/twist     # another action, and its 3 takes
    blender -b -P tools/make_sample_blend.py -- --out /tmp/x.blend   # arguments after ``--``

What the file holds (lampcap's world frame: metres, Z up, the subject faces -Y, +X is the
subject's LEFT; DESIGN.md):

- ``performer``: the armature and action of the BVH (default: the committed CMU clip of jumping
  jacks, ``sample_blend/mocap/13_29_clip.bvh``), imported by Blender's own BVH importer at
  0.056444 m per unit and played at the scene's 20 frames/s. It is turned about Z and moved so
  that, like ``core.synth.motion.motion_from_bvh``, at the BVH's first frame the hips'
  right-to-left vector points along +X, their midpoint is at X = Y = 0 and the floor (Z = 0) is
  8 cm below the lowest ankle.
- A calibration lead-in, as every take of the committed sample starts: frames 1-21 hold
  ``core.synth.motion.calibration_pose`` (standing, arms straight 30 degrees below horizontal,
  legs straight), then the performer eases into the BVH's first frame, which scene frame 33
  shows (the armature's custom property ``lampcap_bvh_first_frame``; frame F shows second
  (F - 33) / 20 of the BVH). lampcap identifies the lamps in that pose (paper 3.6, 3.7).
  ``--hold-s`` and ``--calibration-s`` change the lead-in; ``--calibration-s 0`` drops it.
- ``lamps``: 15 emissive UV spheres ``lamp.<name>`` (radius 2.8 cm), coloured HSV(hue, 1, 1) in
  the rendered image with the hue of ``core.lamps.DEFAULT_PALETTE``, each parented to the bone of
  its joint (``core.synth.motion.CMU_LAMP_JOINTS``); the waist lamp rides on the root bone on a
  belt 10 cm above the hips' midpoint, the neck lamp 5 cm in front of the neck joint, exactly where
  ``motion_from_bvh`` puts them. Each has custom properties ``lampcap_lamp`` and ``hue_deg``.
- ``body``: a dark matte body of ellipsoids (the parts and radii of ``core.synth.render``'s
  ``BODY_PARTS``), each parented to the bone that carries it and stopping short of the lamps it
  carries, so lamps sit in the open on it and hide behind other parts, as on a body.
- ``cameras``: ``front``, ``left`` and ``right``, placed like
  ``core.synth.camera.standard_rig(320, 240)``: level, 40 degrees vertical field of view, 2.92 m
  from the origin at 0.85 m; front on -Y looking +Y, left on +X looking -X, right on -X looking
  +X. A little depth of field (focused 1.5 m in front of the camera, f/1.4) blurs the lamps as
  the paper's deliberately defocused camera does (4).
- A black world and the Workbench engine (flat lighting, material colours, depth of field),
  which renders headless with the bpy module (about half a second a frame on a CPU);
  320x240 at 20 frames/s, the paper's format. EEVEE
  and Cycles render the same scene too (the lamps have an Emission shader, the body a black
  Principled BSDF), only slower.

``--render-takes DIR`` then renders the three takes (``DIR/front.mp4``, ``left.mp4``,
``right.mp4``, H.264; a few minutes) from the cameras, ready for ``lampcap_addon/batch.py``.
The three takes are one performance seen three times, so they are in step frame for frame.

The motion is real motion capture from the CMU Graphics Lab Motion Capture Database
(mocap.cs.cmu.edu; see sample_blend/mocap/CREDITS.txt).
"""
from __future__ import annotations

import argparse
import colorsys
import math
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:  # `blender -P` does not put the script's folder on sys.path
    sys.path.insert(0, str(HERE))

import bpy  # noqa: E402  (before bmesh: the bpy module brings bmesh with it)
import bmesh  # noqa: E402
import numpy as np  # noqa: E402
from mathutils import Matrix, Vector  # noqa: E402
from package import ROOT, load_lampcap  # noqa: E402

load_lampcap()
from lampcap.core.lamps import DEFAULT_PALETTE, LAMPS, VIEWS  # noqa: E402
from lampcap.core.synth import bvh as bvh_io  # noqa: E402
from lampcap.core.synth import camera as rig  # noqa: E402
from lampcap.core.synth import motion as motion_io  # noqa: E402

FPS = 20
WIDTH, HEIGHT = 320, 240
LAMP_RADIUS_M = 0.028
#: Emission strength of the lamps (EEVEE/Cycles): far above the room, so they read as lamps.
LAMP_STRENGTH = 30.0
#: Linear RGB of the body: near black, 1 of 255 in the image (Standard view transform). Not
#: brighter: core.detect's curvature threshold lands at 2 on a noiseless black room, so a body
#: at 7 of 255 (0.002) would be foreground and join every lamp into a few blobs.
BODY_RGB = (0.0003, 0.0003, 0.0003)
#: Depth of field of every camera: focus distance (m) and f-number.
FOCUS_M, FSTOP = 1.5, 1.4

#: The dark body, like the paper's joined ellipses (Fig. 3): (name, from, to, radius m, carrier).
#: Points are lamp names or "torso_mid" (halfway from the waist to the neck). Each part is an
#: ellipsoid from one point to the other, stopping short of a lamp at its end (LAMP_CLEARANCE), so
#: the lamps a part carries sit in the open on it while other parts can hide them, as in
#: core.synth.render (whose capsules never hide the lamps they carry). Radii are those of
#: core.synth.render.BODY_PARTS (tests/test_sample_blend.py checks they agree). The carrier names
#: the bone by the lamp whose bone carries the part; "chest" is the bone both shoulders and the
#: neck hang from (the upper spine), "pelvis" the root.
BODY: tuple[tuple[str, str, str, float, str], ...] = (
    ("head", "neck", "head", 0.095, "head"),
    ("torso.lower", "waist", "torso_mid", 0.11, "pelvis"),
    ("torso.upper", "torso_mid", "neck", 0.11, "chest"),
    ("chest", "shoulder.R", "shoulder.L", 0.06, "chest"),
    ("pelvis", "hip.R", "hip.L", 0.08, "pelvis"),
    *((f"upper_arm.{s}", f"shoulder.{s}", f"elbow.{s}", 0.045, f"shoulder.{s}") for s in "RL"),
    *((f"forearm.{s}", f"elbow.{s}", f"wrist.{s}", 0.035, f"elbow.{s}") for s in "RL"),
    *((f"thigh.{s}", f"hip.{s}", f"knee.{s}", 0.07, f"hip.{s}") for s in "RL"),
    *((f"shin.{s}", f"knee.{s}", f"ankle.{s}", 0.05, f"knee.{s}") for s in "RL"),
)
#: A part's ellipsoid ends this far from a lamp at its end (a lamp's radius and a little air).
LAMP_CLEARANCE = 1.3 * LAMP_RADIUS_M
#: Front-to-back half depth of the chest (shoulder to shoulder): flat, so the neck lamp worn
#: 5 cm in front of the neck joint, level with the shoulders, is not buried in it.
CHEST_DEPTH_M = 0.02


def parse_args(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="make_sample_blend.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--bvh", type=Path, default=ROOT / "sample_blend/mocap/13_29_clip.bvh",
                   help="the performance (a CMU BVH conversion; default: the committed clip)")
    p.add_argument("--out", type=Path, default=ROOT / "sample_blend/lamp_rig.blend",
                   help="the .blend to write")
    p.add_argument("--hold-s", type=float, default=1.0,
                   help="seconds the performer stands in the calibration pose first (default 1)")
    p.add_argument("--calibration-s", type=float, default=0.6,
                   help="seconds to ease from the calibration pose into the BVH's first frame "
                        "(default 0.6); 0: no calibration pose, the BVH from frame 1")
    p.add_argument("--render-takes", type=Path, metavar="DIR",
                   help="also render DIR/front.mp4, left.mp4 and right.mp4 from the cameras")
    return p.parse_args(argv)


def script_args(argv: list[str]) -> list[str]:
    """The script's own arguments: those after ``--``; without it, none under Blender (whose
    own arguments run the script with -P/--python), else all but the program."""
    if "--" in argv:
        return argv[argv.index("--") + 1:]
    return [] if any(a in ("-P", "--python") for a in argv) else argv[1:]


def srgb_to_linear(c: float) -> float:
    """One sRGB-encoded channel (0-1) to linear light, as Blender stores colours."""
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def lamp_rgb(hue_deg: float) -> tuple[float, float, float]:
    """Linear RGB whose image through the Standard view transform is HSV(hue, 1, 1)."""
    return tuple(srgb_to_linear(c) for c in colorsys.hsv_to_rgb((hue_deg % 360) / 360, 1, 1))


def _collection(name: str) -> bpy.types.Collection:
    collection = bpy.data.collections.new(name)
    bpy.context.scene.collection.children.link(collection)
    return collection


def setup_scene(scene: bpy.types.Scene) -> None:
    """20 frames/s, 320x240, a black world, Workbench with flat material colours and DOF."""
    scene.render.fps, scene.render.fps_base = FPS, 1.0
    scene.render.resolution_x, scene.render.resolution_y = WIDTH, HEIGHT
    scene.render.resolution_percentage = 100
    scene.render.engine = 'BLENDER_WORKBENCH'
    shading = scene.display.shading
    shading.light, shading.color_type, shading.use_dof = 'FLAT', 'MATERIAL', True
    shading.show_specular_highlight = False
    scene.view_settings.view_transform = 'Standard'   # colours as they are: hues stay put
    scene.view_settings.look = 'None'
    world = bpy.data.worlds.new("dark_room")
    world.color = (0.0, 0.0, 0.0)
    background = world.node_tree.nodes.get("Background")
    if background is not None:
        background.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        background.inputs["Strength"].default_value = 0.0
    scene.world = world
    scene.render.image_settings.file_format = 'PNG'
    scene.render.filepath = "//takes/frame_"


def import_performer(bvh_path: Path, scene: bpy.types.Scene, collection) -> bpy.types.Object:
    """Blender's BVH import: Y up, facing +Z in the file -> Z up, facing -Y; 0.056444 m/unit."""
    before = set(bpy.data.objects)
    result = bpy.ops.import_anim.bvh(
        filepath=str(bvh_path), global_scale=motion_io.CMU_UNIT_M, axis_forward='-Z',
        axis_up='Y', rotate_mode='NATIVE', use_fps_scale=True, frame_start=1,
        update_scene_fps=False, update_scene_duration=False)
    if 'FINISHED' not in result:
        raise RuntimeError(f"{bvh_path}: Blender's BVH importer failed")
    (arm,) = [o for o in bpy.data.objects if o not in before]
    for c in arm.users_collection:
        c.objects.unlink(arm)
    collection.objects.link(arm)
    arm.name = arm.data.name = "performer"
    arm.animation_data.action.name = bvh_path.stem
    arm.animation_data.action.use_fake_user = True
    first, last = arm.animation_data.action.frame_range
    scene.frame_start, scene.frame_end = 1, int(round(last))
    return arm


def _bone_of(joint: str) -> tuple[str, str]:
    """(bone, 'head' or 'tail') where a BVH joint lies: an End Site is its parent's tail."""
    return (joint[:-len(" End")], "tail") if joint.endswith(" End") else (joint, "head")


def _world_point(arm, joint: str) -> np.ndarray:
    bone, end = _bone_of(joint)
    return np.array(arm.matrix_world @ getattr(arm.pose.bones[bone], end))


def place_performer(arm, lamps0: np.ndarray, joint_map: dict[str, str]) -> float:
    """Turn about Z and move the armature so its joints at frame 1 sit on `lamps0`.

    lamps0 (15, 3) are core.synth.motion's lamp positions at time 0; returns the largest
    remaining distance (m) over the lamps worn on a BVH joint (all but the waist's belt and the
    neck's throat lamp), which must be tiny.
    """
    bpy.context.scene.frame_set(1)
    names = [n for n in LAMPS if n in joint_map and n != "neck"]
    got = np.array([_world_point(arm, joint_map[n]) for n in names])
    want = lamps0[[LAMPS.index(n) for n in names]]
    gc, wc = got.mean(axis=0), want.mean(axis=0)
    a, b = got[:, :2] - gc[:2], want[:, :2] - wc[:2]          # best turn about Z (2D Kabsch)
    angle = math.atan2((a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum(), (a * b).sum())
    turn = Matrix.Rotation(angle, 4, 'Z')
    shift = Vector(wc) - turn @ Vector(gc)
    arm.matrix_world = Matrix.Translation(shift) @ turn @ arm.matrix_world
    bpy.context.view_layer.update()
    placed = np.array([_world_point(arm, joint_map[n]) for n in names])
    return float(np.linalg.norm(placed - want, axis=1).max())


def _attach(obj, arm, bone: str, world: Matrix) -> None:
    """Parent obj to arm's bone, keeping it at `world` in the current (frame 1) pose."""
    obj.parent, obj.parent_type, obj.parent_bone = arm, 'BONE', bone
    bpy.context.view_layer.update()
    obj.matrix_world = world
    bpy.context.view_layer.update()


def _lamp_material(name: str, hue: float) -> bpy.types.Material:
    material = bpy.data.materials.new(f"lamp.{name}")
    rgb = lamp_rgb(hue)
    material.diffuse_color = (*rgb, 1.0)          # what Workbench shows
    material.roughness, material.metallic = 1.0, 0.0
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    emission = nodes.new("ShaderNodeEmission")
    emission.inputs["Color"].default_value = (*rgb, 1.0)
    emission.inputs["Strength"].default_value = LAMP_STRENGTH
    output = nodes.new("ShaderNodeOutputMaterial")
    links.new(emission.outputs["Emission"], output.inputs["Surface"])
    return material


def add_lamps(arm, lamps0: np.ndarray, joint_map: dict[str, str], collection) -> list:
    """The 15 lamps at their frame-1 places, each riding on the bone of its joint."""
    mesh = bpy.data.meshes.new("lamp")
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=8, radius=LAMP_RADIUS_M)
    bm.to_mesh(mesh)
    bm.free()
    for polygon in mesh.polygons:
        polygon.use_smooth = True
    mesh.materials.append(None)                   # one slot; each lamp links its own colour
    root = next(b.name for b in arm.data.bones if b.parent is None)
    objects = []
    for i, name in enumerate(LAMPS):
        obj = bpy.data.objects.new(f"lamp.{name}", mesh)
        collection.objects.link(obj)
        slot = obj.material_slots[0]
        slot.link = 'OBJECT'                      # one shared sphere, a colour per lamp
        slot.material = _lamp_material(name, DEFAULT_PALETTE[name])
        obj["lampcap_lamp"], obj["hue_deg"] = name, float(DEFAULT_PALETTE[name])
        bone = root if name == "waist" else _bone_of(joint_map[name])[0]
        _attach(obj, arm, bone, Matrix.Translation(Vector(lamps0[i])))
        objects.append(obj)
    return objects


def _ellipsoid_mesh(name: str, semi_axes: tuple[float, float, float]) -> bpy.types.Mesh:
    """An ellipsoid centred on the origin with these semi-axes along local X, Y, Z."""
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=10, radius=1.0)
    bmesh.ops.scale(bm, vec=semi_axes, verts=bm.verts)
    mesh = bpy.data.meshes.new(name)
    bm.to_mesh(mesh)
    bm.free()
    for polygon in mesh.polygons:
        polygon.use_smooth = True
    return mesh


def _body_material() -> bpy.types.Material:
    material = bpy.data.materials.new("body")
    material.diffuse_color = (*BODY_RGB, 1.0)
    material.roughness, material.metallic = 1.0, 0.0
    bsdf = material.node_tree.nodes.get("Principled BSDF")
    if bsdf is not None:
        bsdf.inputs["Base Color"].default_value = (*BODY_RGB, 1.0)
        bsdf.inputs["Roughness"].default_value = 1.0
    return material


def _chest_bone(arm, joint_map: dict[str, str]) -> str:
    """The nearest bone both shoulders and the neck hang from (the upper spine)."""
    def chain(bone_name):
        bone, names = arm.data.bones[bone_name], []
        while bone is not None:
            names.append(bone.name)
            bone = bone.parent
        return names

    chains = [chain(_bone_of(joint_map[n])[0]) for n in ("shoulder.R", "shoulder.L", "neck")]
    common = set(chains[0]).intersection(*chains[1:])
    return next(name for name in chains[0] if name in common)


def add_body(arm, lamps0: np.ndarray, joint_map: dict[str, str], collection) -> list:
    """Ellipsoids between the frame-1 lamp places (BODY), each riding on its carrier's bone."""
    points = {n: Vector(p) for n, p in zip(LAMPS, lamps0)}
    points["torso_mid"] = (points["waist"] + points["neck"]) / 2
    bones = {n: _bone_of(joint_map[n])[0] for n in joint_map}
    bones["pelvis"] = next(b.name for b in arm.data.bones if b.parent is None)
    bones["chest"] = _chest_bone(arm, joint_map)
    material = _body_material()
    objects = []
    for name, a, b, radius, carrier in BODY:
        axis = (points[b] - points[a]).normalized()
        # Stop short of a lamp; overlap the neighbour part a little where no lamp is.
        start = points[a] + axis * (LAMP_CLEARANCE if a in LAMPS else -0.02)
        end = points[b] - axis * (LAMP_CLEARANCE if b in LAMPS else -0.02)
        # Local Z runs along the part, local Y as near world up as can be, local X front-back.
        depth = CHEST_DEPTH_M if name == "chest" else radius
        mesh = _ellipsoid_mesh(f"body.{name}", (depth, radius, (end - start).length / 2))
        mesh.materials.append(material)
        obj = bpy.data.objects.new(f"body.{name}", mesh)
        collection.objects.link(obj)
        turn = axis.to_track_quat('Z', 'Y').to_matrix().to_4x4()
        _attach(obj, arm, bones[carrier], Matrix.Translation((start + end) / 2) @ turn)
        objects.append(obj)
    return objects


def _fcurves(arm):
    """The F-curves of the armature's action (slotted actions in Blender 4.4+, or not)."""
    action = arm.animation_data.action
    if hasattr(action, "slots") and not hasattr(action, "fcurves"):
        from bpy_extras import anim_utils

        return anim_utils.action_get_channelbag_for_slot(
            action, arm.animation_data.action_slot).fcurves
    return action.fcurves


def _aim(arm, bone: str, joint: str, child: str, direction: Vector) -> None:
    """Turn a pose bone about its joint so joint -> child points along world `direction`."""
    bpy.context.view_layer.update()
    to_arm = arm.matrix_world.inverted()
    a, b = (to_arm @ Vector(_world_point(arm, j)) for j in (joint, child))
    want = (arm.matrix_world.to_3x3().inverted() @ direction).normalized()
    turn = (b - a).rotation_difference(want).to_matrix().to_4x4()
    pose_bone = arm.pose.bones[bone]
    pose_bone.matrix = Matrix.Translation(a) @ turn @ Matrix.Translation(-a) @ pose_bone.matrix


def add_calibration(arm, joint_map: dict[str, str], hold_s: float, ease_s: float,
                    arm_angle_deg: float = 60.0) -> int:
    """Start the action with the calibration pose of core.synth.motion.calibration_pose.

    The BVH's keys move later by (hold_s + ease_s) seconds; the performer first stands for
    hold_s with each arm straight in the frontal plane at arm_angle_deg from vertical (30 degrees
    below horizontal, so no arm lamp lies in front of another in a side view) and each leg
    straight down, the ankles on the floor of the BVH's first frame; then eases (Bezier) into
    the BVH's first frame over ease_s. This is the pose lampcap identifies the lamps in (paper
    3.6, 3.7), as every take of the committed sample starts. Returns the shift in frames.
    """
    shift = int(round((hold_s + ease_s) * FPS))
    for fcurve in _fcurves(arm):
        for key in fcurve.keyframe_points:
            for point in (key.co, key.handle_left, key.handle_right):
                point.x += shift
        fcurve.update()
    scene = bpy.context.scene
    scene.frame_end += shift
    scene.frame_set(1 + shift)                      # the BVH's first frame
    ankles = [joint_map["ankle.R"], joint_map["ankle.L"]]
    floor = min(_world_point(arm, j)[2] for j in ankles)
    angle = math.radians(arm_angle_deg)
    for side, sign in (("R", -1.0), ("L", 1.0)):
        down_out = Vector((sign * math.sin(angle), 0.0, -math.cos(angle)))
        for upper, lower in (("shoulder", "elbow"), ("elbow", "wrist")):
            joint, child = joint_map[f"{upper}.{side}"], joint_map[f"{lower}.{side}"]
            _aim(arm, _bone_of(joint)[0], joint, child, down_out)
        for upper, lower in (("hip", "knee"), ("knee", "ankle")):
            joint, child = joint_map[f"{upper}.{side}"], joint_map[f"{lower}.{side}"]
            _aim(arm, _bone_of(joint)[0], joint, child, Vector((0.0, 0.0, -1.0)))
    bpy.context.view_layer.update()
    lift = floor - min(_world_point(arm, j)[2] for j in ankles)
    root = arm.pose.bones[next(b.name for b in arm.data.bones if b.parent is None)]
    root.matrix = Matrix.Translation(arm.matrix_world.to_3x3().inverted()
                                     @ Vector((0.0, 0.0, lift))) @ root.matrix
    bpy.context.view_layer.update()
    hold_end = 1 + int(round(hold_s * FPS))
    for frame in sorted({1, hold_end}):
        for pose_bone in arm.pose.bones:
            group = pose_bone.name
            for path in ("location", "rotation_euler", "rotation_quaternion"):
                keyed = any(fc.data_path == f'pose.bones["{group}"].{path}'
                            for fc in _fcurves(arm))
                if keyed:
                    pose_bone.keyframe_insert(path, frame=frame, group=group)
    scene.frame_set(1)
    return shift


def add_cameras(collection) -> list:
    """front, left, right as core.synth.camera.standard_rig(320, 240), with a little DOF."""
    objects = []
    for view, spec in rig.standard_rig(WIDTH, HEIGHT).items():
        data = bpy.data.cameras.new(view)
        data.sensor_fit = 'VERTICAL'
        data.angle_y = math.radians(spec.fov_y_deg)
        data.clip_start, data.clip_end = 0.1, 20.0
        data.dof.use_dof = True
        data.dof.focus_distance, data.dof.aperture_fstop = FOCUS_M, FSTOP
        obj = bpy.data.objects.new(view, data)
        collection.objects.link(obj)
        look = Vector(spec.look).normalized()
        obj.matrix_world = (Matrix.Translation(Vector(spec.position))
                            @ look.to_track_quat('-Z', 'Y').to_matrix().to_4x4())
        objects.append(obj)
    bpy.context.scene.camera = objects[0]
    return objects


def build(bvh_path: Path, hold_s: float = 1.0, ease_s: float = 0.6) -> bpy.types.Object:
    """The whole scene in an empty file; returns the armature. ease_s 0: no calibration."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    setup_scene(scene)
    performance = bvh_io.read_bvh(bvh_path)
    joint_map = motion_io.lamp_joint_map(performance)
    lamps0 = motion_io.motion_from_bvh(performance).lamps[0]
    arm = import_performer(bvh_path, scene, _collection("performer"))
    error = place_performer(arm, lamps0, joint_map)
    if error > 1e-3:
        raise RuntimeError(f"{bvh_path}: Blender's import and core.synth disagree by "
                           f"{error * 1000:.1f} mm at frame 1")
    add_lamps(arm, lamps0, joint_map, _collection("lamps"))
    add_body(arm, lamps0, joint_map, _collection("body"))
    add_cameras(_collection("cameras"))
    arm["lampcap_bvh_first_frame"] = 1
    if ease_s > 0:
        arm["lampcap_bvh_first_frame"] = 1 + add_calibration(arm, joint_map, hold_s, ease_s)
    scene.frame_set(1)
    return arm


def render_takes(folder: Path) -> list[Path]:
    """Render the animation from each camera to folder/<view>.mp4 (H.264, 20 frames/s)."""
    scene = bpy.context.scene
    folder.mkdir(parents=True, exist_ok=True)
    settings = scene.render.image_settings
    saved = (scene.camera, scene.render.filepath, scene.render.use_file_extension)
    if hasattr(settings, "media_type"):           # Blender 5.0: video is a media type
        settings.media_type = 'VIDEO'
    settings.file_format = 'FFMPEG'
    scene.render.ffmpeg.format, scene.render.ffmpeg.codec = 'MPEG4', 'H264'
    scene.render.ffmpeg.constant_rate_factor = 'HIGH'
    scene.render.use_file_extension = False
    written = []
    try:
        for view in VIEWS:
            scene.camera = bpy.data.objects[view]
            scene.render.filepath = str(folder / f"{view}.mp4")
            bpy.ops.render.render(animation=True)
            written.append(folder / f"{view}.mp4")
    finally:
        scene.camera, scene.render.filepath, scene.render.use_file_extension = saved
        if hasattr(settings, "media_type"):
            settings.media_type = 'IMAGE'
        settings.file_format = 'PNG'
    return written


def main(argv: list[str] | None = None) -> int:
    args = parse_args(script_args(sys.argv if argv is None else argv))
    arm = build(args.bvh, args.hold_s, args.calibration_s)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=str(args.out.resolve()), compress=True,
                                check_existing=False)
    scene = bpy.context.scene
    print(f"wrote {args.out} ({os.path.getsize(args.out) / 1024:.0f} KB): {arm.name} playing "
          f"{arm.animation_data.action.name}, frames {scene.frame_start}-{scene.frame_end} at "
          f"{scene.render.fps} fps, cameras {', '.join(VIEWS)}")
    if args.render_takes:
        for path in render_takes(args.render_takes):
            print(f"rendered {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
