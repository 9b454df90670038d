"""LampCap's Blender layer: properties, panel, operators and the code that builds scene data.

Everything here is thin; the computing happens in ``core`` (imported relatively, since Blender
loads the extension as ``bl_ext.<repo>.lampcap``).
"""
from __future__ import annotations

import bpy

from . import operators, panel, properties

classes = (*properties.classes, *operators.classes, *panel.classes)

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register() -> None:
    """Register LampCap's classes, the ``Scene.lampcap`` settings and the handler that starts
    each loaded scene's settings from the preferences."""
    _register_classes()
    bpy.types.Scene.lampcap = bpy.props.PointerProperty(type=properties.LAMPCAP_PG_settings)
    properties.register_handlers()


def unregister() -> None:
    """Remove what register() added, in reverse order."""
    properties.unregister_handlers()
    del bpy.types.Scene.lampcap
    _unregister_classes()
