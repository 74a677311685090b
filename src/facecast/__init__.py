"""facecast: facial animation authoring on a facial control rig.

Implements the pipeline of Nunnari & Heloir (2015): a face tracker's blendshape weights are mapped
onto the animator's facial control rig, so captured takes stay editable with the same controls used
for hand-keyed animation. The core is numpy/scipy only; Blender lives in ``blender/``.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("facecast")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
