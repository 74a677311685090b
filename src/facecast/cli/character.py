"""``facecast assets``: where the MakeHuman data comes from, its counts and licences."""

from __future__ import annotations

import json

import typer
from rich.table import Table

from facecast.cli import plain

assets_app = typer.Typer(help="The CC0 MakeHuman character data.", no_args_is_help=True)


def register(app: typer.Typer) -> None:
    """Add the command group to ``app``."""
    app.add_typer(assets_app, name="assets")


@assets_app.command("info")
def info(
    assets: str = typer.Option(
        None, "--assets", help="MPFB2/MakeHuman data folder (default: anny wheel)."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print as JSON."),
) -> None:
    """Show where the MakeHuman data came from, the counts and the licences."""
    from facecast.character import FaceModel, load_assets

    a = load_assets(assets)
    m = FaceModel(a)
    kinds = list(a.shape_kind)
    data = {
        "source": a.source.kind,
        "root": str(a.source.root),
        "cache": str(a.cache),
        "vertices": len(a.vertices),
        "faces": len(a.faces),
        "body_vertices": len(a.body),
        "face_region_vertices": len(m.region),
        "face_units": kinds.count("face-unit"),
        "expression_units": kinds.count("expression-unit"),
        "expression_unit_variants": a.info.get("ethnic", "as packed"),
        "units": "metres, Z up (MakeHuman decimetres, Y up, converted as 0.1 · (x, −z, y))",
        "licences": a.info["licences"],
    }
    if as_json:
        typer.echo(json.dumps(data, indent=1))
        return
    t = Table(title="MakeHuman face assets")
    t.add_column("")
    t.add_column("")
    for k, v in data.items():
        t.add_row(
            k.replace("_", " "),
            ", ".join(f"{a}: {b}" for a, b in v.items()) if isinstance(v, dict) else str(v),
        )
    plain().print(t)


@assets_app.command("pack")
def pack(
    output: str = typer.Option(..., "-o", "--output", help="The .npz to write."),
    assets: str = typer.Option(
        None, "--assets", help="MPFB2/MakeHuman data folder (default: anny wheel)."
    ),
) -> None:
    """Write the converted face data (CC0) as one .npz, usable as --assets / FACECAST_ASSETS
    (the Blender extension bundles it)."""
    from facecast.character.assets import pack_assets

    path = pack_assets(output, assets)
    plain(stderr=True).print(f"packed face data -> {path} ({path.stat().st_size:,} bytes)")
