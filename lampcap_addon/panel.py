"""The LampCap tab in the 3D Viewport's sidebar."""
from __future__ import annotations

import bpy


class VIEW3D_PT_lampcap(bpy.types.Panel):
    """Capture motion from three lamp videos and export it"""

    bl_idname = "VIEW3D_PT_lampcap"
    bl_label = "LampCap"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "LampCap"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        props = context.scene.lampcap

        takes = layout.column(heading="Takes")
        takes.prop(props, "mode")
        takes.prop(props, "front_path")
        sides = takes.column()
        sides.enabled = props.mode != 'front_only'
        sides.prop(props, "left_path")
        sides.prop(props, "right_path")

        subject = layout.column()
        subject.prop(props, "subject_height")
        subject.prop(props, "palette_path")
        subject.prop(props, "fov_deg")
        subject.prop(props, "smoothing_hz")
        subject.prop(props, "write_reports")
        subject.prop(props, "write_plots")

        layout.operator("lampcap.capture", icon='ARMATURE_DATA')

        layout.separator()
        export = layout.column(heading="Export")
        export.prop(props, "export_path")
        row = export.row(align=True)
        for fmt, label in (("FBX", "FBX"), ("GLB", "glTF"), ("BVH", "BVH")):
            row.operator("lampcap.export", text=label).format = fmt


classes = (VIEW3D_PT_lampcap,)
