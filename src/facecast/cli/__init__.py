"""The ``facecast`` command line: a typer app, one module per command group, all thin.

Text from outside (file names, clip names, packet strings) never goes through Rich markup: plain
messages and tables use :func:`plain`; a message with markup of its own escapes what it quotes
(``rich.markup.escape``), so a clip named ``[/x]`` prints as itself.
"""

from rich.console import Console


def plain(stderr: bool = False) -> Console:
    """A console that prints text as is (no markup; soft wrap on stderr, for messages)."""
    return Console(stderr=stderr, soft_wrap=stderr, markup=False)
