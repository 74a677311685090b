"""``facecast batch``: a manifest of takes through the same steps on a Dask cluster."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.table import Table

from facecast.cli import plain, progress_bar, quiet_option


def register(app: typer.Typer) -> None:
    app.command("batch")(batch)


def batch(
    manifest: Path = typer.Argument(..., help="The batch manifest (TOML: takes and steps)."),
    scheduler: str = typer.Option(
        None,
        "--scheduler",
        help="A Dask scheduler's address (tcp://HOST:8786, tls://…); default: a local cluster "
        "of worker processes on loopback.",
    ),
    workers: int = typer.Option(
        None, "--workers", min=1, help="Worker processes of the local cluster (default 2)."
    ),
    as_json: bool = typer.Option(
        False, "--json", help="Print the summary as JSON on stdout (docs/cli.md)."
    ),
    quiet: bool = quiet_option(),
) -> None:
    """Run every take of a manifest through its steps (import, bake, simplify, export, render,
    retrack) on Dask; a rerun skips what is done. Exit code 1 when any take failed."""
    from facecast.batch import run_batch

    with progress_bar("batch", "tasks", quiet or as_json) as update:
        report = run_batch(manifest, scheduler, workers, progress=update)
    d = report.as_dict()
    if as_json:
        typer.echo(json.dumps(d, indent=1))
    else:
        t = Table(title=f"{len(report.takes)} take(s) on {d['workers']} worker(s), "
                  f"{d['seconds']:.1f} s")  # fmt: skip
        for col in ("take", "status", "steps", "seconds", "error"):
            t.add_column(col)
        for r in report.takes:
            steps = " ".join(f"{k}:{v}" for k, v in r.steps.items())
            t.add_row(r.name, r.status, steps, f"{r.seconds:.1f}", r.error or "")
        plain().print(t)
    typer.echo(f"{d['done']} done, {d['skipped']} up to date, {d['failed']} failed "
               f"-> {report.output}", err=True)  # fmt: skip
    if report.count("failed"):
        raise typer.Exit(1)
