"""facecast for Blender 4.2–5.x: face capture onto the facial control rig, key poses, punch-in,
simplify, the Gesticon and rendering, as a thin front end over the facecast core (bundled as a
wheel). The manifest is ``blender_manifest.toml``; ``make addon`` builds the extension zip."""

from __future__ import annotations

import bpy

from . import ops, props, runtime, ui

_CLASSES = props.CLASSES + ops.CLASSES + ui.CLASSES


def register() -> None:
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    props.register()
    runtime.register()


def unregister() -> None:
    runtime.unregister()
    props.unregister()
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
