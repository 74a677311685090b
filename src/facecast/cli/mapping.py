"""``facecast mapping``: inspect mappings."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.table import Table

from facecast.cli import emit, json_option, plain, progress_bar, quiet_option
from facecast.retarget.describe import describe_mapping
from facecast.retarget.mapping import DEFAULT_MAPPING, load_mapping

mapping_app = typer.Typer(
    help="Inspect mappings from tracker channels to the rig.", no_args_is_help=True
)


def register(app: typer.Typer) -> None:
    """Add the command group to ``app``."""
    app.add_typer(mapping_app, name="mapping")


@mapping_app.command("show")
def show(
    mapping: str = typer.Argument(DEFAULT_MAPPING, help="Mapping preset id or file."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
) -> None:
    """Summarise a mapping: source schema, rig, non-zero entries per control, steps."""
    info = describe_mapping(load_mapping(mapping))
    if as_json:
        typer.echo(json.dumps(info, indent=1))
        return
    con = plain()  # a mapping file's strings are shown as they are
    con.print(f"mapping {info['id']}: {info['description']}")
    if info["provenance"]:
        con.print(info["provenance"], style="dim")
    con.print(
        f"source schema {info['source_schema']} ({len(info['sources'])} channels "
        f"with entries) -> rig {info['rig']}"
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
        con.print(f"ignored: {i['source']} -> {i['control']}: {i['why']}", style="yellow")


@mapping_app.command("evaluate")
def evaluate(
    mapping: str = typer.Option(
        DEFAULT_MAPPING, "--mapping", "-m", help="A preset (mapping show lists them) or a file."
    ),
    rig: str = typer.Option(None, "--rig", help="Rig id or file (default: the mapping's)."),
    poses: Path = typer.Option(
        None, "--poses", help="Pose file (CSV as for retarget); default: the standard set."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Measure a mapping: per-vertex error (mm) of the face through mapping + rig vs the face
    driven directly by the source weights."""
    from facecast.pipeline import pose_file
    from facecast.retarget.error import mapping_error

    report = mapping_error(mapping, rig, pose_file(poses) if poses else None)
    if as_json:
        typer.echo(json.dumps(report.to_dict(), indent=1))
        return
    con = plain()
    o = report.overall
    con.print(
        f"mapping {report.mapping} on rig {report.rig}, "
        f"{len(report.poses.names)} poses: "
        f"mean {o['mean_mm']:.3f} mm, p95 {o['p95_mm']:.3f} mm, max {o['max_mm']:.2f} mm"
    )
    for title, rows in (
        ("by pose kind", report.by_kind()),
        ("by face region", report.per_region()),
    ):
        t = Table(title=title)
        for c in ("", "mean mm", "p95 mm", "max mm"):
            t.add_column(c, justify="right" if c else "left")
        for name, s in rows.items():
            t.add_row(name, f"{s['mean_mm']:.3f}", f"{s['p95_mm']:.3f}", f"{s['max_mm']:.2f}")
        con.print(t)
    worst = sorted(report.per_pose(), key=lambda r: -r["mean_mm"])[:10]
    t = Table(title="worst poses")
    for c in ("pose", "mean mm", "p95 mm", "max mm"):
        t.add_column(c, justify="left" if c == "pose" else "right")
    for r in worst:
        t.add_row(r["pose"], f"{r['mean_mm']:.3f}", f"{r['p95_mm']:.3f}", f"{r['max_mm']:.2f}")
    con.print(t)


@mapping_app.command("solve")
def solve(
    output: Path = typer.Option(..., "-o", "--output", help="Mapping file to write."),
    source_schema: str = typer.Option("arkit52", "--source-schema", help="arkit52 or faceshift51."),
    rig: str = typer.Option("mhx-panel", "--rig", help="Rig id or file."),
    log_compression: bool = typer.Option(False, help="Rows for the paper's log compression."),
    ridge: float = typer.Option(1e-3, help="Tikhonov weight keeping rows small."),
    only: list[str] = typer.Option(
        None, "--only", help="Solve only this ARKit shape's row (repeatable); others get none."
    ),
    quiet: bool = quiet_option(),
    as_json: bool = json_option(),
) -> None:
    """Solve a mapping from the geometry of the CC0 face units (bounded least squares per shape)."""
    from facecast.retarget.error import mapping_error
    from facecast.retarget.solve import solve_geometric

    with progress_bar("solving", "shapes", quiet or as_json) as update:
        m = solve_geometric(
            rig=rig,
            source_schema=source_schema,
            log_compression=log_compression,
            ridge=ridge,
            progress=update,
            only=only or None,
        )
    m.save(output)
    o = mapping_error(m).overall
    emit(
        as_json,
        {"mapping": str(output), "entries": len(m.entries), "error": o},
        f"{len(m.entries)} entries -> {output}; standard poses: mean {o['mean_mm']:.3f} mm, "
        f"p95 {o['p95_mm']:.3f} mm, max {o['max_mm']:.2f} mm",
    )


@mapping_app.command("refit")
def refit_cmd(
    output: Path = typer.Option(..., "-o", "--output", help="Mapping file to write."),
    base: str = typer.Option("paper", "--mapping", "-m", help="The mapping to re-fit."),
    ridge: float = typer.Option(1e-3, help="Tikhonov weight keeping rows small."),
    sides: str = typer.Option(
        "performer",
        help="For a mapping that drives the other side's controls (the paper's): performer "
        "(move its entries to the performer's side) or base (keep the swap: a mirror).",
    ),
) -> None:
    """Re-fit a mapping to the CC0 face keeping its art direction: the same entries (controls
    and axes), their values re-solved so the rig reproduces each source shape."""
    from facecast.retarget.error import mapping_error
    from facecast.retarget.solve import refit

    before = mapping_error(base).overall
    m = refit(base, ridge=ridge, sides=sides)
    m.save(output)
    o = mapping_error(m).overall
    plain(stderr=True).print(
        f"{len(m.entries)} entries -> {output}; standard poses: mean {before['mean_mm']:.3f} -> "
        f"{o['mean_mm']:.3f} mm, p95 {before['p95_mm']:.3f} -> {o['p95_mm']:.3f} mm"
    )


@mapping_app.command("heatmap")
def heatmap(
    output: Path = typer.Option(..., "-o", "--output", help="PNG to write."),
    mapping: str = typer.Option(
        DEFAULT_MAPPING, "--mapping", "-m", help="A preset (mapping show lists them) or a file."
    ),
    pose: str = typer.Option(
        "happiness", "--pose", help="A pose of the standard set (e.g. jawOpen, fear)."
    ),
    rig: str = typer.Option(None, "--rig", help="Rig id or file."),
) -> None:
    """Picture of the face coloured by error for one pose, front and side view."""
    from facecast.retarget.heatmap import write_heatmap

    path, stats = write_heatmap(output, mapping, pose, rig)
    plain(stderr=True).print(
        f"{pose}: mean {stats['mean_mm']:.3f} mm, max {stats['max_mm']:.2f} mm -> {path}"
    )
