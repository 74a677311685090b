"""``facecast edit``: keys, poses, punch-in, layers, undo on a baked take (in place unless -o;
every change is undoable)."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from facecast.cli import json_option
from facecast.errors import FacecastError

edit_app = typer.Typer(help="Edit a baked take on the rig (undoable).", no_args_is_help=True)
OUT = typer.Option(None, "-o", "--output", help="Write here instead of in place.")
LAYER = typer.Option(None, "--layer", help="Offset layer (default: edit).")
JSON = json_option("the edited take's path and layers")


def register(app: typer.Typer) -> None:
    app.add_typer(edit_app, name="edit")


def _apply(take: Path, op, output: Path | None, message: str, as_json: bool = False) -> None:
    """Edit ``take`` in place (undoable) or into ``output``. Any other frame file (a phone's
    take CSV, a journal, ...) is baked in memory and its edited take written beside it
    (``FILE.fctake``), never over it."""
    from facecast.anim.edit import History
    from facecast.formats import take_output
    from facecast.pipeline import baked_take

    t = baked_take(take)
    target = output or take_output(take)  # the take itself, or FILE.fctake beside a frame file
    edited = op(t)
    path = History(target).apply(edited)
    if as_json:
        from facecast.anim.edit import layers

        summary = {"take": str(path), "done": message, "layers": layers(edited)}
        typer.echo(json.dumps(summary, indent=1))
    else:
        typer.echo(f"{message} -> {path}")


@edit_app.command("key-insert")
def key_insert(
    take: Path,
    channel: str = typer.Option(...),
    frame: float = typer.Option(...),
    value: float = typer.Option(...),
    falloff: float = typer.Option(
        None, "--falloff", help="A local fix: the change fades out over this many frames."
    ),
    until: float = typer.Option(
        None, "--until", help="Hold the same change from --frame to this frame (a range)."
    ),
    layer: str = LAYER,
    output: Path = OUT,
    as_json: bool = JSON,
) -> None:
    """Make a channel take a value at a frame (a key on an offset layer; with --falloff or
    --until only around that frame or over that range)."""
    from facecast.anim.edit import insert_key

    span = f"{frame:g}" if until is None else f"{frame:g}-{until:g}"
    _apply(
        take,
        lambda t: insert_key(t, channel, frame, value, layer, falloff, until),
        output,
        f"{channel} = {value:g} at {span}" + (f" (falloff {falloff:g})" if falloff else ""),
        as_json,
    )


@edit_app.command("key-delete")
def key_delete(
    take: Path,
    channel: str = typer.Option(...),
    frame: float = typer.Option(...),
    layer: str = LAYER,
    output: Path = OUT,
    as_json: bool = JSON,
) -> None:
    """Delete a layer key."""
    from facecast.anim.edit import delete_key

    _apply(
        take,
        lambda t: delete_key(t, channel, frame, layer),
        output,
        f"deleted {channel} at {frame:g}",
        as_json,
    )


@edit_app.command("key-move")
def key_move(
    take: Path,
    channel: str = typer.Option(...),
    frame: float = typer.Option(...),
    to: float = typer.Option(...),
    layer: str = LAYER,
    output: Path = OUT,
    as_json: bool = JSON,
) -> None:
    """Move a layer key to another frame."""
    from facecast.anim.edit import move_key

    _apply(
        take,
        lambda t: move_key(t, channel, frame, to, layer),
        output,
        f"moved {channel} {frame:g} -> {to:g}",
        as_json,
    )


@edit_app.command("pose")
def pose(
    take: Path,
    frame: float = typer.Option(...),
    set_: list[str] = typer.Option(None, "--set", help="CHANNEL=VALUE (repeatable)."),
    region: str = typer.Option(None, help="brows, eyes, mouth, jaw or head."),
    from_frame: float = typer.Option(None, "--from-frame", help="Copy the pose of this frame."),
    layer: str = LAYER,
    output: Path = OUT,
    as_json: bool = JSON,
) -> None:
    """Key a full or partial pose at a frame."""
    from facecast.anim.edit import set_pose

    values = None
    if set_:
        values = {}
        for item in set_:
            name, sep, v = item.partition("=")
            try:
                values[name] = float(v)
            except ValueError:
                raise FacecastError(f"--set takes CHANNEL=VALUE, not {item!r}") from None
            if not sep:
                raise FacecastError(f"--set takes CHANNEL=VALUE, not {item!r}")
    _apply(
        take,
        lambda t: set_pose(t, frame, values, region, from_frame, layer),
        output,
        f"pose at {frame:g}",
        as_json,
    )


@edit_app.command("punch-in")
def punch(
    take: Path,
    source: Path = typer.Option(
        ..., "--from", help="Baked take to punch in, or any frame file (baked with the default)."
    ),
    start: int = typer.Option(...),
    end: int = typer.Option(...),
    region: str = typer.Option(None),
    blend: int = typer.Option(5),
    source_start: int = typer.Option(0, help="Frame of --from that lands on --start."),
    output: Path = OUT,
    as_json: bool = JSON,
) -> None:
    """Replace a frame range of the capture by another take, per region, with blended ends."""
    from facecast.anim.edit import punch_in
    from facecast.pipeline import baked_take

    new = baked_take(source)  # a baked take, or a phone's take file baked on the fly
    _apply(
        take,
        lambda t: punch_in(t, new, start, end, region, blend, source_start),
        output,
        f"punched in frames {start}-{end}" + (f" ({region})" if region else ""),
        as_json,
    )


@edit_app.command("layer-add")
def layer_add(
    take: Path, name: str = typer.Argument(...), output: Path = OUT, as_json: bool = JSON
) -> None:
    """Add an empty offset layer."""
    from facecast.anim.edit import add_layer

    _apply(take, lambda t: add_layer(t, name), output, f"added layer {name}", as_json)


@edit_app.command("layer-mute")
def layer_mute(
    take: Path,
    name: str = typer.Argument(...),
    off: bool = typer.Option(False, "--off"),
    output: Path = OUT,
    as_json: bool = JSON,
) -> None:
    """Mute (or with --off unmute) a layer."""
    from facecast.anim.edit import set_layer_flag

    _apply(
        take,
        lambda t: set_layer_flag(t, name, "mute", not off),
        output,
        f"layer {name} mute={not off}",
        as_json,
    )


@edit_app.command("layer-solo")
def layer_solo(
    take: Path,
    name: str = typer.Argument(...),
    off: bool = typer.Option(False, "--off"),
    output: Path = OUT,
    as_json: bool = JSON,
) -> None:
    """Solo (or with --off unsolo) a layer."""
    from facecast.anim.edit import set_layer_flag

    _apply(
        take,
        lambda t: set_layer_flag(t, name, "solo", not off),
        output,
        f"layer {name} solo={not off}",
        as_json,
    )


@edit_app.command("bake-down")
def bake_down_cmd(take: Path, output: Path = OUT, as_json: bool = JSON) -> None:
    """Merge the active layers into the capture."""
    from facecast.anim.edit import bake_down

    _apply(take, bake_down, output, "baked the layers down", as_json)


@edit_app.command("undo")
def undo(take: Path) -> None:
    """Undo the last edit of this take."""
    from facecast.anim.edit import History

    typer.echo(f"undone -> {History(take).undo()}")


@edit_app.command("redo")
def redo(take: Path) -> None:
    """Redo the last undone edit."""
    from facecast.anim.edit import History

    typer.echo(f"redone -> {History(take).redo()}")
