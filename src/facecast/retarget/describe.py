"""A readable summary of a mapping: what it takes, what it drives, which steps it applies."""

from __future__ import annotations

from typing import Any

from facecast.retarget.mapping import Mapping
from facecast.rig import ControlRig, load_rig

__all__ = ["describe_mapping", "describe_steps"]


def describe_steps(mapping: Mapping) -> list[dict[str, Any]]:
    """Each post-processing step in application order, with ``enabled`` and a one-line summary
    (:meth:`facecast.retarget.steps.Steps.describe`)."""
    return mapping.steps.describe()


def describe_mapping(mapping: Mapping, rig: ControlRig | None = None) -> dict[str, Any]:
    """Summary of a mapping as plain data (what ``facecast mapping show --json`` prints).

    Keys: ``id``, ``description``, ``source_schema``, ``rig``, ``sources`` (channels with
    entries), ``controls`` (per rig control: its entries and how many are non-zero on free axes),
    ``ignored`` (entries on locked axes), ``steps``.
    """
    if rig is None:
        rig = load_rig(mapping.rig)
    controls: dict[str, dict[str, Any]] = {
        c.name: {"axes": list(c.axes), "nonzero": 0, "entries": []} for c in rig.controls
    }
    ignored = []
    for e in mapping.entries:
        info = controls.get(e.control)
        if info is None:
            ignored.append({"source": e.source, "control": e.control, "why": "no such control"})
            continue
        free = {a: v for a, v in zip("xyz", e.offset, strict=True) if a in info["axes"] and v}
        locked = {a: v for a, v in zip("xyz", e.offset, strict=True) if a not in info["axes"] and v}
        if free:
            info["nonzero"] += 1
            info["entries"].append({"source": e.source, **free})
        if locked:
            ignored.append(
                {"source": e.source, "control": e.control, "why": f"locked axes {locked}"}
            )
    return {
        "id": mapping.id,
        "description": mapping.meta.get("description", ""),
        "provenance": mapping.meta.get("provenance", ""),
        "source_schema": mapping.source_schema,
        "rig": rig.id,
        "sources": sorted({e.source for e in mapping.entries}),
        "controls": controls,
        "ignored": ignored,
        "steps": describe_steps(mapping),
    }
