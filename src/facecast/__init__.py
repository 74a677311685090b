"""facecast: facial animation authoring on a facial control rig.

Implements the pipeline of Nunnari & Heloir (2015): a face tracker's blendshape weights are mapped
onto the animator's facial control rig, so captured takes stay editable with the same controls used
for hand-keyed animation. The core is numpy/scipy only; Blender lives in ``blender/``.

The public API (imported on first use, so ``import facecast`` stays fast)::

    import facecast

    take = facecast.import_take("MySlate_1_iPhone.csv")     # any frame file as a Take
    take.save("take.fctake")
    facecast.bake_take("take.fctake", mapping="paper-fit")  # the rig curves, layers kept
    facecast.simplify_take("take.fctake", max_error=0.002)
    facecast.export_take(facecast.load_take("take.fctake"), "take.glb")
    facecast.render_take("take.fctake", "take.mp4")          # through the bpy wheel

``Take``, ``load_take``, ``import_take``, ``bake_take``, ``baked_take``, ``simplify_take``,
``export_take``, ``retarget_file``, ``Gesticon``, ``LiveSession``, ``blend_take``,
``render_take``, ``finish_recording``, ``resolve_take``, ``run_demo``, ``run_batch`` and
``FacecastError``;
each is documented where it lives (``PUBLIC`` names the module).
"""

from importlib import import_module
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("facecast")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

#: public name → the module that defines it
PUBLIC = {
    "Take": "facecast.takes",
    "load_take": "facecast.takes",
    "import_take": "facecast.formats",
    "bake_take": "facecast.pipeline",
    "baked_take": "facecast.pipeline",
    "simplify_take": "facecast.pipeline",
    "export_take": "facecast.formats",
    "retarget_file": "facecast.pipeline",
    "Gesticon": "facecast.gesticon",
    "LiveSession": "facecast.live",
    "blend_take": "facecast.app",
    "render_take": "facecast.app",
    "finish_recording": "facecast.app",
    "resolve_take": "facecast.app",
    "run_demo": "facecast.demo.run",
    "run_batch": "facecast.batch",
    "FacecastError": "facecast.errors",
}

__all__ = ["__version__", *PUBLIC]


def __getattr__(name: str):
    if name in PUBLIC:
        value = getattr(import_module(PUBLIC[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'facecast' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
