"""``facecast retarget``: a frame file onto the rig, as a rig-channel CSV."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape

from facecast.cli import emit, json_option
from facecast.retarget.mapping import DEFAULT_MAPPING


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("retarget")(retarget)


def retarget(
    input: Path = typer.Argument(
        ...,
        help="Frame file: a generic CSV (time, [tracked,] channels named as in one schema) "
        "or a Live Link Face take CSV.",
        show_default=False,
    ),
    output: Path = typer.Option(..., "-o", "--output", help="Rig-channel CSV to write."),
    mapping: str = typer.Option(
        DEFAULT_MAPPING, "--mapping", "-m", help="Mapping preset id or file."
    ),
    rig: str = typer.Option(None, "--rig", help="Rig id or file (default: the mapping's rig)."),
    as_json: bool = json_option(),
) -> None:
    """Retarget tracker frames onto the facial control rig (paper §4)."""
    from facecast.pipeline import retarget_file  # numba and the formats load on use

    result = retarget_file(input, output, mapping, rig)
    if as_json:
        summary = {"output": str(result.output), "frames": result.frames,
                   "schema": result.schema, "untracked": result.untracked,
                   "rig_channels": len(result.rig_frames.channels), "mapping": mapping}  # fmt: skip
        emit(True, summary, "")
        return
    out = escape(str(result.output))
    Console(stderr=True, soft_wrap=True).print(
        f"{result.frames} frames ({result.schema}, {result.untracked} untracked) -> "
        f"{len(result.rig_frames.channels)} rig channels in [bold]{out}[/bold]"
    )
