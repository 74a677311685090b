"""``facecast take``: files recorded elsewhere (the phone's take CSV, ``.fsb``, ``.gesichter``,
frame CSVs, journals) as facecast takes."""

from __future__ import annotations

from pathlib import Path

import typer

from facecast.cli import emit, json_option
from facecast.errors import FacecastError

take_app = typer.Typer(help="Takes from files recorded elsewhere.", no_args_is_help=True)


def register(app: typer.Typer) -> None:
    app.add_typer(take_app, name="take")


@take_app.command("import")
def import_(
    file: Path = typer.Argument(
        ..., help="Live Link Face take CSV, .fsb, .gesichter, frame CSV or a recording's journal."
    ),
    output: Path = typer.Option(..., "-o", "--output", help="Take to write (.fctake)."),
    fps: float = typer.Option(
        None, "--fps", help="Live Link Face take CSV only: its timecode rate (default 60)."
    ),
    force: bool = typer.Option(False, "--force", help="Replace an existing take file."),
    as_json: bool = json_option(),
) -> None:
    """Make a take of a file recorded elsewhere; a Live Link Face take keeps its start timecode,
    which its Live Link Face CSV export continues."""
    from facecast.formats import import_take

    if output.suffix.lower() != ".fctake":
        raise FacecastError("the take must end in .fctake", file=str(output))
    if output.exists() and not force:
        raise FacecastError("the take exists; give --force to replace it", file=str(output))
    take = import_take(file, fps)
    take.save(output)
    code = take.frames.source.get("start_timecode")
    result = {"take": str(output), "frames": len(take), "schema": take.frames.schema.id,
              "seconds": float(take.frames.time[-1]), "timecode": take.timecode}  # fmt: skip
    emit(
        as_json,
        result,
        f"{len(take)} frames ({take.frames.schema.id}, {take.frames.time[-1]:.2f} s"
        + (f", from timecode {code}" if code else "")
        + f") -> {output}",
    )


@take_app.command("formats")
def formats(as_json: bool = json_option()) -> None:
    """Every file format facecast reads or writes: what reads it (by its ending, or a CSV by its
    header row) and what writes it (export: facecast export TAKE -o FILE.ENDING)."""
    from facecast.cli import plain
    from facecast.formats import FORMATS

    if as_json:
        rows = [{"name": f.name, "endings": list(f.suffixes), "description": f.description,
                 "read": bool(f.read_by), "export": f.write is not None, "written_by": f.writes}
                for f in FORMATS.values()]  # fmt: skip
        emit(True, {"formats": rows}, "")
        return
    from rich.table import Table

    table = Table("format", "endings", "read", "written", "what")
    for f in FORMATS.values():
        table.add_row(f.name, " ".join(f.suffixes), f.read_by, f.written_by, f.description)
    plain().print(table)
