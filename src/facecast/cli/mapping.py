"""``facecast mapping``: inspect mappings."""

from __future__ import annotations

import json

import typer
from rich.console import Console
from rich.table import Table

from facecast.retarget.describe import describe_mapping
from facecast.retarget.mapping import load_mapping

mapping_app = typer.Typer(
    help="Inspect mappings from tracker channels to the rig.", no_args_is_help=True
)


def register(app: typer.Typer) -> None:
    """Add the command group to ``app``."""
    app.add_typer(mapping_app, name="mapping")


@mapping_app.command("show")
def show(
    mapping: str = typer.Argument("paper", help="Mapping preset id or file."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
) -> None:
    """Summarise a mapping: source schema, rig, non-zero entries per control, steps."""
    info = describe_mapping(load_mapping(mapping))
    if as_json:
        typer.echo(json.dumps(info, indent=1))
        return
    con = Console()
    con.print(f"[bold]mapping[/bold] {info['id']}: {info['description']}")
    if info["provenance"]:
        con.print(f"[dim]{info['provenance']}[/dim]")
    con.print(
        f"source schema [bold]{info['source_schema']}[/bold] ({len(info['sources'])} channels "
        f"with entries) -> rig [bold]{info['rig']}[/bold]"
    )
    table = Table(title="entries per control (non-zero free-axis offsets at weight 1.0)")
    table.add_column("control")
    table.add_column("axes")
    table.add_column("n", justify="right")
    table.add_column("sources")
    for name, c in info["controls"].items():
        sources = ", ".join(
            e["source"] + "(" + " ".join(f"{a}={e[a]:+g}" for a in "xyz" if a in e) + ")"
            for e in c["entries"]
        )
        table.add_row(name, ",".join(c["axes"]), str(c["nonzero"]), sources or "-")
    con.print(table)
    steps = Table(title="post-processing, in order")
    steps.add_column("step")
    steps.add_column("on")
    steps.add_column("what")
    for s in info["steps"]:
        steps.add_row(s["step"], "yes" if s["enabled"] else "no", s["what"])
    con.print(steps)
    for i in info["ignored"]:
        con.print(f"[yellow]ignored:[/yellow] {i['source']} -> {i['control']}: {i['why']}")
