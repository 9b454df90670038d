"""The LampCap settings stored in each scene (``scene.lampcap``)."""
from __future__ import annotations

import bpy
from bpy.props import BoolProperty, FloatProperty, StringProperty


class LAMPCAP_PG_settings(bpy.types.PropertyGroup):
    """LampCap capture settings of a scene."""

    front_path: StringProperty(
        name="Front", subtype='FILE_PATH',
        description="Video of the take filmed from the front (the timing reference)")
    left_path: StringProperty(
        name="Left", subtype='FILE_PATH',
        description="Video of the take filmed from the subject's left side")
    right_path: StringProperty(
        name="Right", subtype='FILE_PATH',
        description="Video of the take filmed from the subject's right side")
    subject_height: FloatProperty(
        name="Height", default=1.70, min=0.3, max=3.0, unit='LENGTH', precision=2,
        description="The performer's height; the armature is scaled from it")
    palette_path: StringProperty(
        name="Palette", subtype='FILE_PATH',
        description="JSON file with each lamp's hue in degrees (empty: the default palette)")
    export_path: StringProperty(
        name="Export To", subtype='FILE_PATH',
        description="File the export buttons write (.fbx, .glb, .gltf or .bvh); empty: next to "
                    "the .blend file, named after the armature")
    write_reports: BoolProperty(
        name="Write CSV/JSON Reports", default=False,
        description="Also write tracks.csv, joints.csv and report.json next to the front video")

    def video_paths(self) -> tuple[str, str, str]:
        """The three takes' absolute paths (front, left, right)."""
        return tuple(bpy.path.abspath(p) for p in (self.front_path, self.left_path,
                                                   self.right_path))


classes = (LAMPCAP_PG_settings,)
