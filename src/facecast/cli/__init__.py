"""The ``facecast`` command line: a typer app, one module per command group, all thin.

Text from outside (file names, clip names, packet strings) never goes through Rich markup: plain
messages and tables use :func:`plain`; a message with markup of its own escapes what it quotes
(``rich.markup.escape``), so a clip named ``[/x]`` prints as itself.
"""

from contextlib import contextmanager

from rich.console import Console


def plain(stderr: bool = False) -> Console:
    """A console that prints text as is (no markup; soft wrap on stderr, for messages)."""
    return Console(stderr=stderr, soft_wrap=stderr, markup=False)


def json_option(what: str = "the result"):
    """The ``--json`` option of a command that produces a result (its shape: docs/cli.md)."""
    import typer

    return typer.Option(False, "--json", help=f"Print {what} as JSON on stdout (docs/cli.md).")


def emit(as_json: bool, result: dict, message: str) -> None:
    """The end of a command: ``result`` as one JSON object on stdout with ``--json``, else the
    one-line ``message`` on stderr (so stdout stays clean for a script either way)."""
    if as_json:
        import json

        print(json.dumps(result, indent=1, default=str), flush=True)
    else:
        plain(stderr=True).print(message)


def quiet_option():
    """The ``--quiet`` option of a long job: no progress bar."""
    import typer

    return typer.Option(False, "--quiet", "-q", help="No progress bar.")


@contextmanager
def progress_bar(label: str, unit: str = "", quiet: bool = False, console: Console | None = None):
    """A progress bar on stderr (Rich) with the time elapsed and the time left, shown only when
    stderr is a terminal and not ``quiet``. Yields ``update(done, total=None)``; ``total`` may
    arrive with the first update (None: a spinner until it does)."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    con = console or plain(stderr=True)
    with Progress(
        TextColumn(label), BarColumn(), MofNCompleteColumn(), TextColumn(unit),
        TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn(), console=con,
        transient=True, disable=quiet or not con.is_terminal,
    ) as bar:  # fmt: skip
        task = bar.add_task(label, total=None)

        def update(done: int, total: int | None = None) -> None:
            bar.update(task, completed=done, **({"total": total} if total is not None else {}))

        yield update
