"""A readable summary of a mapping: what it takes, what it drives, which steps it applies."""

from __future__ import annotations

from typing import Any

from facecast.retarget.mapping import Mapping
from facecast.rig import ControlRig, load_rig

__all__ = ["describe_mapping", "describe_steps"]


def describe_steps(mapping: Mapping) -> list[dict[str, Any]]:
    """Each post-processing step in application order, with ``enabled`` and a one-line summary."""
    s = mapping.steps
    out = []
    c = s["input_clamp"]
    out.append(
        {
            "step": "input_clamp",
            "enabled": c["enabled"],
            "what": f"weights clamped to [{c['min']:g}, {c['max']:g}]",
        }
    )
    out.append(
        {
            "step": "hold_untracked",
            "enabled": s["hold_untracked"]["enabled"],
            "what": "untracked frames hold the last tracked pose; neutral before the first",
        }
    )
    lc = s["log_compression"]
    out.append(
        {
            "step": "log_compression",
            "enabled": lc["enabled"],
            "what": f"d <- sign(d) * log_{lc['base']:g}(1 + |d|) per component",
        }
    )
    rg = s["range_gain"]
    out.append(
        {
            "step": "range_gain",
            "enabled": rg["enabled"],
            "what": f"{', '.join(rg['controls']) or '(no controls)'} x {rg['gain']:g}, after "
            "compression, before the limits",
        }
    )
    for d in s["derived"]:
        terms = " + ".join(d["mean_of"])
        out.append(
            {
                "step": "derived",
                "enabled": True,
                "what": f"{d['property']} = clamp({d['gain']:g} * mean({terms}))",
            }
        )
    out.append(
        {
            "step": "limits",
            "enabled": s["limits"]["enabled"],
            "what": "every channel clamped to its rig limits",
        }
    )
    for c in s["extra_clamps"]:
        rng = f"[{c.get('min', '-inf')}, {c.get('max', 'inf')}]"
        out.append(
            {
                "step": "extra_clamp",
                "enabled": c.get("enabled", True),
                "what": f"{c['channel']} in {rng}",
            }
        )
    for b in s["bone_linear"]:
        terms = " + ".join(f"{g:g}*{src}" for src, g in b["terms"].items())
        out.append({"step": "bone_linear", "enabled": True, "what": f"{b['channel']} = {terms}"})
    h = s["head"]
    signs = ", ".join(f"{v:+g}" for v in h["axis_signs"])
    out.append(
        {
            "step": "head",
            "enabled": h["enabled"],
            "what": f"{h['bone']}.q = (w, x, y, z) * (1, {signs})",
        }
    )
    g = s["gaze"]
    out.append(
        {
            "step": "gaze",
            "enabled": g["enabled"],
            "what": f"{'/'.join(g['bones'])} pitch = {g['pitch_sign']:+g}*pitch, "
            f"yaw = {g['yaw_sign']:+g}*yaw, from the {g['source_eye']} eye(s)",
        }
    )
    return out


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
