"""The Export operator: the active LampCap armature, its body and its motion as FBX, glTF or
BVH (export.py does the work). It is an ExportHelper, as Blender's own exporters are (the file
browser, its overwrite warning and the file name's extension), with the format's extension.

The class docstring is its tooltip.
"""
from __future__ import annotations

import os

import bpy
from bpy.props import BoolProperty, EnumProperty, StringProperty
from bpy_extras.io_utils import ExportHelper

from . import export, rigs
from .operator_base import PollChecks, reports_errors
from .properties import path_property

#: The operator's format -> the file extension it writes.
FORMAT_EXT = {"FBX": ".fbx", "GLB": ".glb", "GLTF": ".gltf", "BVH": ".bvh"}


class LAMPCAP_OT_export(PollChecks, bpy.types.Operator, ExportHelper):
    """Export the active LampCap armature, its body and its motion"""

    bl_idname = "lampcap.export"
    bl_label = "Export"
    bl_options = {'REGISTER'}

    format: EnumProperty(
        name="Format",
        items=(("FBX", "FBX", "Autodesk FBX: armature, body meshes and baked animation"),
               ("GLB", "glTF Binary", "glTF 2.0 in one .glb file"),
               ("GLTF", "glTF Separate", "glTF 2.0 as .gltf + .bin"),
               ("BVH", "BVH", "Biovision motion: the armature's hierarchy and motion")),
        default="FBX")
    in_place: BoolProperty(
        name="In Place",
        description="Walk on the spot: the root's travel over the floor is taken out and its "
                    "height kept, as game engines' in-place clips are (the rig is not changed)",
        default=False)
    filepath: path_property(name="File Path", subtype='FILE_PATH', options={'SKIP_SAVE'},
                            description="File to write; empty: next to the .blend file")
    filter_glob: StringProperty(default="*.fbx;*.glb;*.gltf;*.bvh", options={'HIDDEN'})

    @property
    def filename_ext(self) -> str:
        """The chosen format's extension (ExportHelper names the file with it)."""
        return FORMAT_EXT[self.format]

    @classmethod
    def description(cls, context, properties) -> str:
        return f"Export the active LampCap armature as {properties.format}"

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        if not cls.in_object_mode(context, "export"):
            return False
        if not rigs.is_lampcap_armature(context.active_object):
            cls.poll_message_set("Make a LampCap armature active (Capture creates one)")
            return False
        return True

    def _default_path(self, context) -> str:
        props = getattr(context.scene, "lampcap", None)
        ext = FORMAT_EXT[self.format]
        if props is not None and props.export_path:
            return os.path.splitext(bpy.path.abspath(props.export_path))[0] + ext
        folder = os.path.dirname(bpy.data.filepath) if bpy.data.filepath else os.getcwd()
        return os.path.join(folder, bpy.path.clean_name(context.active_object.name) + ext)

    def check(self, context: bpy.types.Context) -> bool:
        """In the file browser, keep the file name's extension the chosen format's."""
        fixed = self._with_extension(self.filepath)
        changed = fixed != self.filepath
        self.filepath = fixed
        return changed

    def _with_extension(self, path: str) -> str:
        """path with the format's extension in place of another export format's (or added)."""
        stem, ext = os.path.splitext(path)
        if not path or ext.lower() == FORMAT_EXT[self.format]:
            return path
        return (stem if ext.lower() in FORMAT_EXT.values() else path) + FORMAT_EXT[self.format]

    @reports_errors
    def execute(self, context: bpy.types.Context) -> set[str]:
        path = self.filepath or self._default_path(context)
        ext = os.path.splitext(path)[1].lower()
        if ext in FORMAT_EXT.values() and ext != FORMAT_EXT[self.format]:
            self.report({'ERROR'}, f"{path}: the format is {self.format}, but the file is named "
                                   f"{ext}; name it {FORMAT_EXT[self.format]} or pick that "
                                   "format")
            return {'CANCELLED'}
        written = export.export_armature(context, context.active_object,
                                         self._with_extension(path), in_place=self.in_place)
        self.report({'INFO'}, f"Exported {written}")
        return {'FINISHED'}

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        """The file browser on the Export To path (else the rig's name next to the .blend file)
        with the format's extension; in background mode, the export at once."""
        if bpy.app.background or context.window is None:
            return self.execute(context)
        self.filter_glob = "*" + self.filename_ext
        if not self.filepath:
            self.filepath = self._default_path(context)
        return ExportHelper.invoke(self, context, event)


def export_menu_entry(self, context: bpy.types.Context) -> None:
    """File > Export's entry for the operator, beside Blender's own exporters."""
    self.layout.operator(LAMPCAP_OT_export.bl_idname, text="LampCap Armature (.fbx/.glb/.bvh)")


classes = (LAMPCAP_OT_export,)
