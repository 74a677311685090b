"""Facial control rigs as data: controls with free axes and limits, properties, bones, drivers.

Rig definition files live in ``facecast/rig/data/<id>.json`` (format: ``docs/formats.md``).
"""

from facecast.rig.model import Bone, Control, ControlRig, Driver, Property, load_rig, rig_ids

__all__ = ["Bone", "Control", "ControlRig", "Driver", "Property", "load_rig", "rig_ids"]
