"""The Export operator as an ExportHelper (as Blender's own BVH exporter is): the file browser's
overwrite warning and file name follow the chosen format, and headless it exports at once to
the Export To path or next to the .blend file."""
from __future__ import annotations

import os

import pytest
from synthetic_capture import make_capture

bpy = pytest.importorskip("bpy")

from bpy_extras.io_utils import ExportHelper  # noqa: E402
from scene_state import channelbag_fcurves, fresh  # noqa: E402

from lampcap.lampcap_addon import capture_scene, export_ops  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.usefixtures("registered")]


@pytest.fixture(scope="module")
def capture():
    return make_capture("take", 12, fps=20.0)


class _Export:
    """The operator's own file-name code on a stand-in for its properties."""

    check = export_ops.LAMPCAP_OT_export.check
    _with_extension = export_ops.LAMPCAP_OT_export._with_extension
    filename_ext = export_ops.LAMPCAP_OT_export.filename_ext

    def __init__(self, format, filepath):
        self.format, self.filepath = format, filepath


def test_the_export_operator_is_an_export_helper():
    op = bpy.types.LAMPCAP_OT_export
    assert issubclass(op, ExportHelper)
    props = bpy.ops.lampcap.export.get_rna_type().properties
    assert props["check_existing"].default is True  # the browser warns before overwriting
    assert {"filepath", "filter_glob", "format"} <= set(props.keys())


@pytest.mark.parametrize("format, path, want", [
    ("GLB", "/out/take.fbx", "/out/take.glb"),      # another format's extension: replaced
    ("BVH", "/out/take", "/out/take.bvh"),          # none: added
    ("FBX", "/out/take.v2", "/out/take.v2.fbx"),    # not an export format's: kept
    ("GLTF", "/out/take.gltf", "/out/take.gltf"),   # already right: unchanged
])
def test_the_file_name_follows_the_format(format, path, want):
    op = _Export(format, path)
    assert op.filename_ext == export_ops.FORMAT_EXT[format]
    assert op.check(bpy.context) is (want != path)
    assert op.filepath == want


def test_invoked_headless_it_exports_to_the_export_to_path_in_the_formats_extension(
        capture, tmp_path):
    fresh()
    capture_scene.apply_capture(bpy.context, capture)
    bpy.context.scene.lampcap.export_path = str(tmp_path / "shot.fbx")
    assert bpy.ops.lampcap.export('INVOKE_DEFAULT', format='BVH') == {'FINISHED'}
    assert (tmp_path / "shot.bvh").read_text().startswith("HIERARCHY")
    assert not (tmp_path / "shot.fbx").exists()


def test_invoked_headless_without_a_path_it_names_the_file_after_the_rig(capture, tmp_path,
                                                                         monkeypatch):
    fresh()
    capture_scene.apply_capture(bpy.context, capture)
    monkeypatch.chdir(tmp_path)  # an unsaved .blend: the current folder
    assert bpy.ops.lampcap.export('INVOKE_DEFAULT', format='GLB') == {'FINISHED'}
    assert os.path.getsize(tmp_path / "take.glb") > 0


def _export_menu_operators() -> list[str]:
    """The operators File > Export's drawn entries call, by bl_idname."""
    names = []

    class Layout:
        def operator(self, idname, **kwargs):
            names.append(idname)

        def __getattr__(self, name):  # rows, separators, operator_context: not entries
            return lambda *args, **kwargs: self

    class Menu:
        layout = Layout()

    for draw in bpy.types.TOPBAR_MT_file_export._dyn_ui_initialize():
        draw(Menu(), bpy.context)
    return names


def test_file_export_lists_lampcap_beside_blenders_exporters():
    names = _export_menu_operators()
    assert "lampcap.export" in names
    assert "export_anim.bvh" in names or "export_scene.fbx" in names


def test_in_place_exports_on_the_spot_and_leaves_the_rig_travelling(capture, tmp_path):
    fresh()
    applied = capture_scene.apply_capture(bpy.context, capture)
    path = tmp_path / "spot.bvh"
    bpy.context.scene.lampcap.export_path = str(path)
    assert bpy.ops.lampcap.export('INVOKE_DEFAULT', format='BVH', in_place=True) == {'FINISHED'}
    rows = path.read_text().split("Frame Time:")[1].splitlines()[1:]
    root = [[float(v) for v in row.split()[:3]] for row in rows if row.strip()]
    assert max(abs(r[i] - root[0][i]) for r in root for i in (0, 1)) < 1e-4
    travel = [fc for fc in channelbag_fcurves(applied.armature) if fc.data_path.endswith("location")]
    assert travel and max(max(k.co[1] for k in fc.keyframe_points)
                          - min(k.co[1] for k in fc.keyframe_points) for fc in travel) > 0.01
