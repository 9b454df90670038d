"""Operators: capture three takes onto a keyed armature, and export it."""
from __future__ import annotations

import os
import threading

import bpy
from bpy.props import EnumProperty, StringProperty

from ..core.errors import CancelledError, LampcapError
from ..core.lamps import BONES, VIEWS as _VIEWS
from . import export, inputs
from . import scene as scene_apply


def _pipeline():
    """core.pipeline, imported when first needed (it pulls in OpenCV)."""
    try:
        from ..core import pipeline
    except ImportError as e:
        raise LampcapError(f"this LampCap build has no capture pipeline ({e})") from e
    return pipeline


def is_lampcap_armature(obj) -> bool:
    """True if obj is an armature with the 13 LampCap bones."""
    return (obj is not None and obj.type == 'ARMATURE'
            and all(b.name in obj.data.bones for b in BONES))


class _CaptureJob:
    """Runs core's capture in a worker thread (core never touches bpy) and keeps its outcome."""

    def __init__(self, paths: tuple[str, str, str], settings):
        self.paths = paths
        self.settings = settings
        self.fraction = 0.0
        self.message = "Starting"
        self.capture = None
        self.error: LampcapError | None = None
        self.failure: BaseException | None = None
        self._cancel = threading.Event()
        self._thread = threading.Thread(target=self._run, name="lampcap-capture", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def cancel(self) -> None:
        self._cancel.set()

    @property
    def done(self) -> bool:
        return not self._thread.is_alive()

    def progress(self, view: str, frame: int, frame_count: int) -> bool:
        """core's progress callback: remembers how far it got; False cancels the capture."""
        done = _VIEWS.index(view) if view in _VIEWS else 0
        self.fraction = (done + (frame + 1) / max(frame_count, 1)) / len(_VIEWS)
        self.message = f"{view} take, frame {frame + 1} of {frame_count}"
        return not self._cancel.is_set()

    def _run(self) -> None:
        try:
            self.capture = _pipeline().capture(*self.paths, self.settings,
                                               progress=self.progress)
        except LampcapError as e:
            self.error = e
        except BaseException as e:  # reported in the main thread, never lost in this one
            self.failure = e


class LAMPCAP_OT_capture(bpy.types.Operator):
    """Capture the motion of the front, left and right takes onto a new keyed armature"""

    bl_idname = "lampcap.capture"
    bl_label = "Capture"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        props = getattr(context.scene, "lampcap", None)
        if props is None:
            cls.poll_message_set("LampCap is not registered in this scene")
            return False
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode to capture")
            return False
        needed = (("front", props.front_path),) if props.mode == 'front_only' else (
            ("front", props.front_path), ("left", props.left_path), ("right", props.right_path))
        missing = [view for view, path in needed if not path]
        if missing:
            cls.poll_message_set(f"Pick the {', '.join(missing)} video"
                                 + ("s" if len(missing) > 1 else "") + " in the LampCap panel")
            return False
        return True

    def _inputs(self, context):
        props = context.scene.lampcap
        palette = bpy.path.abspath(props.palette_path) if props.palette_path else ""
        settings = inputs.make_settings(props.subject_height, palette, mode=props.mode,
                                        fov_deg=props.fov_deg,
                                        smoothing_hz=props.smoothing_hz or None)
        return props.video_paths(), settings

    def _finish(self, context: bpy.types.Context, capture) -> set[str]:
        """Apply the capture to the scene (main thread) and report; returns the result set."""
        applied = scene_apply.apply_capture(context, capture)
        props = context.scene.lampcap
        folder = os.path.dirname(props.video_paths()[0])
        if props.write_reports:
            write_reports(capture, folder)
        if props.write_plots:
            from ..core import plots

            plots.write_plots(capture, os.path.join(folder, f"{capture.name}_plots"))
        for warning in capture.warnings:
            self.report({'WARNING'}, warning)
        self.report({'INFO'}, f"{applied.armature.name}: {capture.frame_count} frames keyed "
                              f"into {applied.action.name}")
        return {'FINISHED'}

    def execute(self, context: bpy.types.Context) -> set[str]:
        try:
            paths, settings = self._inputs(context)
            capture = _pipeline().capture(*paths, settings, progress=None)
            return self._finish(context, capture)
        except LampcapError as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        if bpy.app.background or context.window is None:
            return self.execute(context)
        try:
            paths, settings = self._inputs(context)
        except LampcapError as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        self._job = _CaptureJob(paths, settings)
        self._job.start()
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.progress_begin(0, 100)
        wm.modal_handler_add(self)
        return {'RUNNING_MODAL'}

    def modal(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        job = self._job
        if event.type == 'ESC':
            job.cancel()
            return {'RUNNING_MODAL'}
        if event.type != 'TIMER':
            return {'PASS_THROUGH'}
        wm = context.window_manager
        wm.progress_update(int(100 * job.fraction))
        context.workspace.status_text_set(f"LampCap: {job.message} ({100 * job.fraction:.0f}%)"
                                          " - Esc to cancel")
        if not job.done:
            return {'RUNNING_MODAL'}
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        context.workspace.status_text_set(None)
        if job.failure is not None:
            raise job.failure
        if isinstance(job.error, CancelledError):
            self.report({'WARNING'}, str(job.error))
            return {'CANCELLED'}
        try:
            if job.error is not None:
                raise job.error
            return self._finish(context, job.capture)
        except LampcapError as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}


def write_reports(capture, folder: str) -> list[str]:
    """Write tracks.csv, joints.csv and report.json of a capture into folder; return the paths."""
    from ..core import outputs

    written = []
    for writer, suffix in ((outputs.write_tracks_csv, "tracks.csv"),
                           (outputs.write_joints_csv, "joints.csv"),
                           (outputs.write_report_json, "report.json")):
        path = os.path.join(folder, f"{capture.name}_{suffix}")
        writer(capture, path)
        written.append(path)
    return written


_FORMAT_EXT = {"FBX": ".fbx", "GLB": ".glb", "GLTF": ".gltf", "BVH": ".bvh"}


class LAMPCAP_OT_export(bpy.types.Operator):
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
    filepath: StringProperty(name="File Path", subtype='FILE_PATH',
                             description="File to write; empty: next to the .blend file")
    filter_glob: StringProperty(default="*.fbx;*.glb;*.gltf;*.bvh", options={'HIDDEN'})

    @classmethod
    def description(cls, context, properties) -> str:
        return f"Export the active LampCap armature as {properties.format}"

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode to export")
            return False
        if not is_lampcap_armature(context.active_object):
            cls.poll_message_set("Make a LampCap armature active (Capture creates one)")
            return False
        return True

    def _default_path(self, context) -> str:
        props = getattr(context.scene, "lampcap", None)
        ext = _FORMAT_EXT[self.format]
        if props is not None and props.export_path:
            return os.path.splitext(bpy.path.abspath(props.export_path))[0] + ext
        folder = os.path.dirname(bpy.data.filepath) if bpy.data.filepath else os.getcwd()
        return os.path.join(folder, bpy.path.clean_name(context.active_object.name) + ext)

    def execute(self, context: bpy.types.Context) -> set[str]:
        path = self.filepath or self._default_path(context)
        try:
            written = export.export_armature(context, context.active_object, path)
        except LampcapError as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        self.report({'INFO'}, f"Exported {written}")
        return {'FINISHED'}

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        if bpy.app.background or context.window is None:
            return self.execute(context)
        self.filepath = self._default_path(context)
        self.filter_glob = "*" + _FORMAT_EXT[self.format]
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}


classes = (LAMPCAP_OT_capture, LAMPCAP_OT_export)
