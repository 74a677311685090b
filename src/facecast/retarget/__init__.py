"""Retargeting: mappings from tracker channels to rig channels, and the engine that applies them."""

from facecast.retarget.engine import Plan, Retargeter, RigFrames, compile_plan, retarget
from facecast.retarget.mapping import (
    DEFAULT_MAPPING,
    Entry,
    Mapping,
    load_mapping,
    mapping_ids,
    parse_mapping,
)

__all__ = [
    "DEFAULT_MAPPING",
    "Entry",
    "Mapping",
    "Plan",
    "Retargeter",
    "RigFrames",
    "compile_plan",
    "load_mapping",
    "mapping_ids",
    "parse_mapping",
    "retarget",
]
