"""``facecast gesticon``: the clip library."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.table import Table

from facecast.cli import emit, json_option, plain

gesticon_app = typer.Typer(
    help="The Gesticon: a library of classified animation clips.", no_args_is_help=True
)
DB = typer.Option(
    None, "--db", help="Library file or SQLAlchemy URL (default: the user's library)."
)


def register(app: typer.Typer) -> None:
    app.add_typer(gesticon_app, name="gesticon")


def _lib(db, create=False):
    from facecast.gesticon import Gesticon

    return Gesticon(db, create=create)


def _print(clips, as_json: bool) -> None:
    if as_json:
        typer.echo(json.dumps([c.to_dict() for c in clips], indent=1))
        return
    t = Table(title=f"{len(clips)} clip(s)")
    for col in ("id", "name", "category", "emotion", "tags", "performer", "duration"):
        t.add_column(col)
    for c in clips:
        t.add_row(
            str(c.id),
            c.name,
            c.category,
            c.emotion or "",
            ", ".join(c.tags),
            c.performer or "",
            f"{c.duration:.2f} s",
        )
    plain().print(t)


@gesticon_app.command("add")
def add(
    take: Path = typer.Argument(..., help="Baked take (.fctake), or any frame file."),
    name: str = typer.Option(..., "--name"),
    category: str = typer.Option("other", "--category"),
    emotion: str = typer.Option(None, "--emotion"),
    tag: list[str] = typer.Option(None, "--tag", help="A tag (repeatable)."),
    performer: str = typer.Option(None, "--performer"),
    notes: str = typer.Option(None, "--notes"),
    no_raw: bool = typer.Option(False, "--no-raw", help="Store the curves only."),
    db: str = DB,
    as_json: bool = json_option("the stored clip's record"),
) -> None:
    """Store a baked take as a classified clip."""
    from facecast.pipeline import baked_take

    t = baked_take(take)  # a take, or any frame file baked in memory with the default mapping
    lib = _lib(db, create=True)
    cid = lib.add(t, name, category, emotion, tag or [], performer, notes, not no_raw)
    emit(as_json, lib.get(cid).to_dict(), f"added clip {cid}: {name}")


@gesticon_app.command("list")
def list_(db: str = DB, as_json: bool = typer.Option(False, "--json")) -> None:
    """List every clip."""
    _print(_lib(db).list(), as_json)


@gesticon_app.command("search")
def search(
    text: str = typer.Option(None, "--text"),
    tag: str = typer.Option(None, "--tag"),
    category: str = typer.Option(None, "--category"),
    emotion: str = typer.Option(None, "--emotion"),
    performer: str = typer.Option(None, "--performer"),
    db: str = DB,
    as_json: bool = typer.Option(False, "--json"),
) -> None:
    """Clips matching every given criterion (text: name, notes, performer, tags)."""
    _print(_lib(db).search(text, tag, category, emotion, performer), as_json)


@gesticon_app.command("show")
def show(
    clip: int = typer.Argument(...), db: str = DB, as_json: bool = typer.Option(False, "--json")
) -> None:
    """One clip's record."""
    c = _lib(db).get(clip)
    if as_json:
        typer.echo(json.dumps(c.to_dict(), indent=1))
        return
    t = Table(title=f"clip {c.id}", show_header=False)
    t.add_column("field", style="bold")
    t.add_column("value")
    for k, v in c.to_dict().items():
        if isinstance(v, (list, tuple)):
            v = ", ".join(map(str, v))
        elif isinstance(v, dict):
            v = ", ".join(f"{a}={b}" for a, b in v.items())
        elif isinstance(v, float):
            v = f"{v:.6g}"
        t.add_row(k, "" if v is None else str(v))
    plain().print(t)


@gesticon_app.command("insert")
def insert_(
    clip: int = typer.Argument(...),
    take: Path = typer.Argument(
        ..., help="Baked take to insert into (written in place unless -o)."
    ),
    frame: int = typer.Option(..., "--frame"),
    blend: int = typer.Option(5, "--blend", help="Frames of crossfade at each end."),
    output: Path = typer.Option(None, "-o", "--output"),
    db: str = DB,
) -> None:
    """Insert a clip into a take at a frame, blending its boundaries."""
    from facecast.anim.edit import History
    from facecast.anim.insert import insert_curves
    from facecast.formats import take_output
    from facecast.pipeline import baked_take

    target = baked_take(take)  # a take, or any frame file (its take is written beside it)
    out = insert_curves(target, _lib(db).take(clip), frame, blend)
    path = History(output or take_output(take)).apply(out)  # undoable (edit undo)
    typer.echo(f"inserted clip {clip} at frame {frame} -> {path}")


@gesticon_app.command("export")
def export(
    clip: int = typer.Argument(...), output: Path = typer.Option(..., "-o"), db: str = DB
) -> None:
    """Write a clip file (.fcclip)."""
    typer.echo(f"wrote {_lib(db).export_clip(clip, output)}")


@gesticon_app.command("import")
def import_(path: Path = typer.Argument(...), db: str = DB) -> None:
    """Add a clip from a clip file."""
    typer.echo(f"imported clip {_lib(db, create=True).import_clip(path)}")


@gesticon_app.command("remove")
def remove(clip: int = typer.Argument(...), db: str = DB) -> None:
    """Delete a clip."""
    _lib(db).remove(clip)
    typer.echo(f"removed clip {clip}")


@gesticon_app.command("check")
def check(
    db: str = DB,
    quick: bool = typer.Option(False, "--quick", help="Skip reading every clip's take back."),
    as_json: bool = json_option("the problems found"),
) -> None:
    """Check the library: the database's own check, the schema, tags and keys, every clip's take
    against its record. Exit code 1 when anything is wrong."""
    lib = _lib(db)
    problems = lib.integrity(takes=not quick)
    n = len(lib.list())
    if not as_json:
        for p in problems:
            typer.echo(p, err=True)
    emit(as_json, {"clips": n, "problems": problems},
         f"{n} clip(s), {len(problems) or 'no'} problem(s)")  # fmt: skip
    if problems:
        raise typer.Exit(1)
