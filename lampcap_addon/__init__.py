"""LampCap's Blender layer: properties, panel, operators and the code that builds scene data.

Everything here is thin; the computing happens in ``core`` (imported relatively, since Blender
loads the extension as ``bl_ext.<repo>.lampcap``). This file imports nothing at module level:
the batch script loads its plain-Python helpers (console.py) before Blender has started.
"""
from __future__ import annotations

#: The handle of the ``lampcap`` command-line command while registered (``blender -c lampcap``).
_command = None


def classes() -> tuple:
    """Every class register() registers, in that order: the settings, the operators by job,
    the panels."""
    from . import (capture_ops, clip_tracks, colour_ops, export_ops, file_handler, markers, panel,
                   properties, retarget_ops)

    return (*properties.classes, *capture_ops.classes, *file_handler.classes, *markers.classes,
            *clip_tracks.classes, *export_ops.classes, *colour_ops.classes,
            *retarget_ops.classes, *panel.classes)


def register() -> None:
    """Register LampCap's classes, the ``Scene.lampcap`` settings, the handler that starts
    each loaded scene's settings from the preferences, and the File > Export entry."""
    import bpy

    from . import export_ops, properties

    register_classes, _ = bpy.utils.register_classes_factory(classes())
    register_classes()
    bpy.types.Scene.lampcap = bpy.props.PointerProperty(type=properties.LAMPCAP_PG_settings)
    properties.register_handlers()
    bpy.types.TOPBAR_MT_file_export.append(export_ops.export_menu_entry)
    global _command
    from . import batch

    _command = bpy.utils.register_cli_command("lampcap", batch.command)


def unregister() -> None:
    """Remove what register() added, in reverse order."""
    import bpy

    from . import export_ops, properties

    global _command
    if _command is not None:
        bpy.utils.unregister_cli_command(_command)
        _command = None
    bpy.types.TOPBAR_MT_file_export.remove(export_ops.export_menu_entry)
    properties.unregister_handlers()
    del bpy.types.Scene.lampcap
    _, unregister_classes = bpy.utils.register_classes_factory(classes())
    unregister_classes()
