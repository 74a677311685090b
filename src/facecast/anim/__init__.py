"""Animation curves with Blender F-curve semantics, baking, simplification and editing."""

from facecast.anim.curves import BEZIER, CONSTANT, LINEAR, Curve, auto_clamped_handles

__all__ = ["BEZIER", "CONSTANT", "LINEAR", "Curve", "auto_clamped_handles"]
