"""Engine presets (Unity, Unreal, Godot) and the Y-up BVH, with real bpy: each file re-imports
with the engine's bone names and every bone head on its captured joint, frame for frame; the
file's own axes and units are the engine's; the rig exported from is left as it was."""
from __future__ import annotations

import numpy as np
import pytest
from synthetic_capture import make_capture

bpy = pytest.importorskip("bpy")

from scene_state import channelbag_fcurves, fresh  # noqa: E402

from lampcap.core.errors import LampcapError  # noqa: E402
from lampcap.core.lamps import BONES, LAMP_INDEX  # noqa: E402
from lampcap.lampcap_addon import capture_scene, engines, export  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.usefixtures("registered")]

FRAMES = 48
#: engine -> (file extension, the scene frame the take's first frame lands on after import).
CASES = {"unity": (".fbx", 1), "unreal": (".fbx", 1), "godot": (".glb", 0)}


@pytest.fixture(scope="module")
def capture():
    return make_capture("take", FRAMES, fps=20.0)


def _exported(capture, path, **options):
    """Export a fresh capture's rig with these options; return what the rig was before."""
    fresh()
    arm = capture_scene.apply_capture(bpy.context, capture).armature
    before = (sorted(arm.data.bones.keys()), sorted(fc.data_path for fc in
                                                    channelbag_fcurves(arm)),
              len(bpy.data.objects), len(bpy.data.actions), len(bpy.data.armatures))
    export.export_armature(bpy.context, arm, str(path), **options)
    after = (sorted(arm.data.bones.keys()), sorted(fc.data_path for fc in
                                                   channelbag_fcurves(arm)),
             len(bpy.data.objects), len(bpy.data.actions), len(bpy.data.armatures))
    assert after == before           # the rig, its action and the file's data are unchanged
    fresh()


def _heads_match(arm, capture, names, first_frame, atol):
    for k in (0, 1, 10, FRAMES - 1):
        bpy.context.scene.frame_set(first_frame + k)
        for spec in BONES:
            head = arm.matrix_world @ arm.pose.bones[names[spec.name]].head
            np.testing.assert_allclose(head, capture.joints[k, LAMP_INDEX[spec.head]],
                                       atol=atol, err_msg=f"{names[spec.name]}, frame {k}")


def _fbx_global_settings(path) -> dict:
    """The FBX file's GlobalSettings properties, read with Blender's own FBX parser."""
    from io_scene_fbx import parse_fbx

    root, _ = parse_fbx.parse(str(path))
    settings = next(e for e in root.elems if e.id == b"GlobalSettings")
    props = next(e for e in settings.elems if e.id == b"Properties70")
    return {p.props[0].decode(): p.props[-1] for p in props.elems}


@pytest.mark.parametrize("engine", [
    "unity", "unreal",
    pytest.param("godot", marks=pytest.mark.xfail(
        bpy.app.version < (4, 4, 0), strict=True,
        reason="Blender 4.2's glTF exporter writes the renamed copy's motion under the old bone "
               "names (its importer: 'Animation target pose.bones[\"pelvis\"] not found')"))])
def test_each_engine_preset_reimports_with_its_names_on_the_captured_joints(capture, tmp_path,
                                                                            engine):
    ext, first_frame = CASES[engine]
    preset = engines.engines()[engine]
    path = tmp_path / f"take{ext}"
    _exported(capture, path, engine=engine)
    if ext == ".fbx":
        axes = _fbx_global_settings(path)
        # FBX axis numbers: 0 X, 1 Y, 2 Z. Unity is Y up, Unreal Z up; both files are in metres
        # (a unit of 100 cm) with the armature at scale 1, as the engines convert them.
        assert axes["UpAxis"] == "XYZ".index(preset["axis_up"]) == {"unity": 1, "unreal": 2}[
            engine]
        assert axes["UnitScaleFactor"] == pytest.approx(100.0)
        bpy.ops.import_scene.fbx(filepath=str(path))     # the file's own axes and units
    else:
        assert path.read_bytes()[:4] == b"glTF"
        bpy.context.scene.render.fps = 20      # glTF keeps seconds: read them at the take's rate
        bpy.ops.import_scene.gltf(filepath=str(path))
    armatures = [o for o in bpy.data.objects if o.type == 'ARMATURE']
    assert len(armatures) == 1
    arm = armatures[0]
    assert tuple(arm.scale) == pytest.approx((1.0, 1.0, 1.0))
    assert sorted(arm.data.bones.keys()) == sorted(preset["bones"].values())
    if engine == "unreal":
        assert arm.name == "root" and arm.data.bones["pelvis"].parent is None
        assert "spine_01" in arm.data.bones and "calf_l" in arm.data.bones
    else:
        assert "Hips" in arm.data.bones and "LeftLowerLeg" in arm.data.bones
    assert not [b for b in arm.data.bones if b.name.endswith("_end")]      # no leaf bones
    body = sorted(o.name for o in arm.children if o.type == 'MESH')
    assert body == sorted(f"take_{b.name}" for b in BONES)          # the rig's own names
    _heads_match(arm, capture, preset["bones"], first_frame, atol=2e-3)


def test_a_y_up_bvh_reimports_with_blenders_default_y_up_axes(capture, tmp_path):
    path = tmp_path / "take.bvh"
    _exported(capture, path, y_up=True)
    motion = path.read_text().split("Frame Time:")[1].splitlines()[1].split()
    # The root's position on the first frame: the waist's height is now the second number.
    waist = capture.joints[0, LAMP_INDEX["waist"]]
    assert float(motion[1]) == pytest.approx(waist[2], abs=1e-4)
    assert float(motion[2]) == pytest.approx(-waist[1], abs=1e-4)
    bpy.ops.import_anim.bvh(filepath=str(path), rotate_mode='NATIVE')   # Forward -Z, Up Y
    arm = next(o for o in bpy.data.objects if o.type == 'ARMATURE')
    _heads_match(arm, capture, {b.name: b.name for b in BONES}, 1, atol=1e-4)


def test_an_engine_must_be_known_and_its_format_the_presets(capture, tmp_path):
    fresh()
    arm = capture_scene.apply_capture(bpy.context, capture).armature
    with pytest.raises(LampcapError, match=r"engine 'cry': use one of godot, unity, unreal"):
        export.export_armature(bpy.context, arm, str(tmp_path / "a.fbx"), engine="cry")
    with pytest.raises(LampcapError, match=r"Godot 4 preset writes \.glb or \.gltf files, "
                                           r"not \.fbx"):
        export.export_armature(bpy.context, arm, str(tmp_path / "a.fbx"), engine="godot")
    assert not list(tmp_path.iterdir())


def _bvh_root_positions(path) -> np.ndarray:
    """(frames, 3) the BVH root's position channels (its first three), in the file's axes."""
    rows = path.read_text().split("Frame Time:")[1].splitlines()[1:]
    return np.array([[float(v) for v in row.split()[:3]] for row in rows if row.strip()])


@pytest.mark.parametrize("engine", [None, "unity"])
def test_in_place_takes_out_the_travel_over_the_floor_and_keeps_the_height(capture, tmp_path,
                                                                           engine):
    travels, in_place = tmp_path / "travels.bvh", tmp_path / "in_place.bvh"
    _exported(capture, travels)
    _exported(capture, in_place, in_place=True)
    moving, still = _bvh_root_positions(travels), _bvh_root_positions(in_place)
    waist = capture.joints[:, LAMP_INDEX["waist"]]
    assert np.ptp(waist[:, :2], axis=0).max() > 0.05            # the capture does travel
    np.testing.assert_allclose(moving, waist, atol=1e-4)         # Blender's axes, Z up
    np.testing.assert_allclose(still[:, :2] - waist[0, :2], 0.0, atol=1e-4)
    np.testing.assert_allclose(still[:, 2], waist[:, 2], atol=1e-4)
    if engine:                           # an engine's export of the clip on the spot re-imports
        path = tmp_path / "in_place.fbx"
        _exported(capture, path, engine=engine, in_place=True)
        bpy.ops.import_scene.fbx(filepath=str(path))
        arm = next(o for o in bpy.data.objects if o.type == 'ARMATURE')
        hips = engines.preset_for(engine, ".fbx")["bones"]["pelvis"]
        heads = []
        for k in (0, 10, FRAMES - 1):
            bpy.context.scene.frame_set(1 + k)
            heads.append(np.array(arm.matrix_world @ arm.pose.bones[hips].head))
        heads = np.array(heads)
        np.testing.assert_allclose(heads[:, :2] - heads[0, :2], 0.0, atol=2e-3)
        np.testing.assert_allclose(heads[:, 2], waist[[0, 10, FRAMES - 1], 2], atol=2e-3)
        fresh()
