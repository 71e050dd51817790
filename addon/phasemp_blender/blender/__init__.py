"""The bpy glue: properties, operators, panels, and the bpy ⇄ arrays bridge."""

from __future__ import annotations

import bpy

from . import operators, panels, properties

# Registered in this order, unregistered in reverse.
classes = properties.classes + operators.classes + panels.classes


def register() -> None:
    for cls in classes:
        bpy.utils.register_class(cls)
    properties.register_props()
    bpy.types.TOPBAR_MT_file_import.append(operators.menu_import)


def unregister() -> None:
    bpy.types.TOPBAR_MT_file_import.remove(operators.menu_import)
    properties.unregister_props()
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
