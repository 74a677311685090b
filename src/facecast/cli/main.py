"""Entry point of the ``facecast`` command; turns every facecast error into one line and exit 1."""

from __future__ import annotations

import sys
from functools import cache

import typer

from facecast import __version__, config
from facecast.cli import (
    authoring,
    batch,
    blender,
    capture,
    character,
    demo,
    edit,
    evaluation,
    gesticon,
    mapping,
    retarget,
    take,
)
from facecast.errors import FacecastError

app = typer.Typer(
    name="facecast",
    help="Facial animation authoring: tracker blendshapes onto a facial control rig.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode="rich",
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"facecast {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """facecast: capture, retarget, edit and evaluate facial animation on a control rig."""


retarget.register(app)
capture.register(app)
authoring.register(app)
gesticon.register(app)
edit.register(app)
mapping.register(app)
evaluation.register(app)
character.register(app)
blender.register(app)
demo.register(app)
take.register(app)
batch.register(app)


@cache
def command():
    """The click command tree, built once per process: Typer rebuilds it from the functions'
    signatures on every call (about 40 ms), which a script or a test calling ``main`` many times
    would pay each time."""
    return typer.main.get_command(app)


def main(argv: list[str] | None = None) -> None:
    """Run the CLI; bad input ends with one line on stderr and exit code 1, never a traceback."""
    from facecast.log import configure

    configure(config.env("FACECAST_LOG"))
    try:
        command()(args=argv, prog_name="facecast")
    except FacecastError as e:
        print(f"facecast: error: {e}", file=sys.stderr)
        sys.exit(1)
    except OSError as e:
        where = f"{e.filename}: " if getattr(e, "filename", None) else ""
        print(f"facecast: error: {where}{e.strerror or e}", file=sys.stderr)
        sys.exit(1)
    except KeyboardInterrupt:
        print("facecast: interrupted", file=sys.stderr)
        sys.exit(130)
    except Exception as e:  # a bug: still one line unless asked for the traceback
        if config.debug():
            raise
        print(
            f"facecast: internal error: {type(e).__name__}: {e} "
            "(FACECAST_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        sys.exit(2)


if __name__ == "__main__":
    main()
