"""The ``facecast`` command line: a typer app, one module per command group, all thin."""
