"""The LampCap settings stored in each scene (``scene.lampcap``)."""
from __future__ import annotations

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, StringProperty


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
    mode: EnumProperty(
        name="Mode", default='fused',
        items=(('fused', "Fused", "Depth read from the side takes, through a pinhole camera model "
                "(the most accurate)"),
               ('paper', "Paper", "The 1998 paper's method exactly: foreshortening, sign from "
                "the side takes"),
               ('front_only', "Front Only", "The front take alone; the side takes are not "
                "needed")),
        description="How the 3D motion is solved")
    fov_deg: FloatProperty(
        name="Field of View", default=40.0, min=5.0, max=150.0, precision=1,
        description="The camera's vertical field of view in degrees (one camera films all takes)")
    smoothing_hz: FloatProperty(
        name="Smoothing", default=6.0, min=0.0, max=30.0, precision=1, subtype='NONE',
        description="Low-pass cut-off on the joints in Hz (0: none; the paper mode never "
                    "smooths)")
    write_plots: BoolProperty(
        name="Write Plots", default=False,
        description="Also write the paper's figures (threshold, hue split, sync) as PNG files "
                    "next to the front video")
    export_path: StringProperty(
        name="Export To", subtype='FILE_PATH',
        description="File the export buttons write (.fbx, .glb, .gltf or .bvh); empty: next to "
                    "the .blend file, named after the armature")
    write_reports: BoolProperty(
        name="Write CSV/JSON Reports", default=False,
        description="Also write tracks.csv, joints.csv and report.json next to the front video")

    def video_paths(self) -> tuple[str, str | None, str | None]:
        """The takes' absolute paths (front, left, right); the sides are None in front-only
        mode."""
        front = bpy.path.abspath(self.front_path)
        if self.mode == 'front_only':
            return front, None, None
        return front, bpy.path.abspath(self.left_path), bpy.path.abspath(self.right_path)


classes = (LAMPCAP_PG_settings,)
