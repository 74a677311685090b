"""``facecast bake`` and ``facecast simplify``: the take on the control rig."""

from __future__ import annotations

from pathlib import Path

import typer

from facecast.cli import emit, json_option
from facecast.errors import FacecastError
from facecast.retarget.mapping import DEFAULT_MAPPING


def register(app: typer.Typer) -> None:
    app.command("bake")(bake)
    app.command("simplify")(simplify)


def bake(
    take: Path = typer.Argument(
        ..., help="Take (.fctake), or any frame file (its take is written beside it)."
    ),
    fps: float = typer.Option(30.0, "--fps", help="Scene frame rate (the paper's 30)."),
    filter: str = typer.Option(
        None, "--filter", help="one-euro to smooth jitter (off by default)."
    ),
    mapping: str = typer.Option(DEFAULT_MAPPING, "--mapping", "-m", help="Mapping preset or file."),
    rig: str = typer.Option(None, "--rig", help="Rig id or file (default: the mapping's)."),
    output: Path = typer.Option(None, "-o", "--output", help="Write here instead of in place."),
    as_json: bool = json_option(),
) -> None:
    """Bake the take's raw stream onto the rig: one key per frame per rig channel."""
    from facecast.anim.bake import OneEuro
    from facecast.formats import take_output
    from facecast.pipeline import bake_take

    if filter not in (None, "one-euro"):
        raise FacecastError(f"unknown filter {filter!r} (filters: one-euro)")
    output = output or take_output(take)
    out = bake_take(take, fps, mapping, rig, OneEuro() if filter else None, output)
    kept = [lay["name"] for lay in out.curves.meta.get("layers", [])]
    meta = out.curves.meta
    result = {"take": str(output), "raw_frames": len(out), "keys": out.curves.keys,
              "channels": len(out.curves.channels), "fps": fps, "mapping": meta["mapping"],
              "rig": meta["rig"], "layers_kept": kept, "timecode": out.timecode}  # fmt: skip
    emit(
        as_json,
        result,
        f"{len(out)} raw frames -> {out.curves.keys} keys on {len(out.curves.channels)} channels "
        f"at {fps:g} fps -> {output}" + (f" (edit layers kept: {', '.join(kept)})" if kept else ""),
    )


def simplify(
    take: Path = typer.Argument(..., help="Baked take (.fctake)."),
    max_error: float = typer.Option(..., "--max-error", help="Largest deviation, rig units."),
    align: bool = typer.Option(False, "--align", help="Axes of one control share their keys."),
    output: Path = typer.Option(None, "-o", "--output", help="Write here instead of in place."),
    as_json: bool = json_option(),
) -> None:
    """Reduce keys with a guaranteed maximum error (measured at every frame)."""
    from facecast.pipeline import simplify_take

    r = simplify_take(take, max_error, align, output)
    result = {"take": str(r.path), "keys_before": r.keys_before, "keys_after": r.keys_after,
              "max_error": r.max_error, "bound": max_error}  # fmt: skip
    emit(
        as_json,
        result,
        f"keys {r.keys_before} -> {r.keys_after} ({r.keys_after / max(r.keys_before, 1):.1%}), "
        f"measured max error {r.max_error:.6g} <= {max_error:g} -> {r.path}",
    )
