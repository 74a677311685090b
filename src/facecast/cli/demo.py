"""``facecast demo``: the whole pipeline, so far, on the built-in six-emotion performance."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from facecast.cli import progress_bar, quiet_option
from facecast.retarget.mapping import DEFAULT_MAPPING


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("demo")(demo)


def _q(text: object) -> str:
    """A path or message quoted into a line with markup: printed as it is."""
    return escape(str(text))


#: the demo's steps, for its progress bar
STEPS = 7


def demo(
    out: Path = typer.Option(Path("out/demo"), "--out", help="Folder for the demo's outputs."),
    judge: bool = typer.Option(
        True, "--judge/--no-judge", help="Render directly too and re-track both renders."
    ),
    blender: bool = typer.Option(
        True, "--blender/--no-blender", help="The Blender step: the .blend, renders and judge."
    ),
    quiet: bool = quiet_option(),
) -> None:
    """Run the pipeline on built-in material: a six-emotion performance (EMFACS prototypes as
    ARKit weights) streamed over loopback, recorded and retargeted onto the face board, the
    paper mapping's measured error next to the solved one, and a simulated study analysed with
    the paper's evaluation method."""
    con = Console()
    with progress_bar("demo", "steps", quiet, console=con) as step:
        step(0, STEPS)
        _run(con, out, step, judge, blender)


def _run(con: Console, out: Path, step, judge: bool = True, blender: bool = True) -> None:
    from facecast.demo.run import run_demo

    report = run_demo(out)
    step(1)
    table = Table(
        title=f"six-emotion performance on the mhx-panel face board ({DEFAULT_MAPPING} mapping)"
    )
    table.add_column("emotion")
    table.add_column("apex (s)", justify="right")
    table.add_column("most active controls at the apex")
    table.add_column("mouth_retraction", justify="right")
    table.add_column("Jaw.rot_z", justify="right")
    for row in report.rows:
        top = ", ".join(f"{name} {value:+.3f}" for name, value in row.top)
        table.add_row(
            row.emotion,
            f"{row.apex:.2f}",
            top,
            f"{row.mouth_retraction:.3f}",
            f"{row.jaw:+.2f}",
        )
    con.print(table)
    s = report.stats
    con.print(f"performance ({report.sent} frames, arkit52):       {_q(report.performance)}")
    con.print(
        f"streamed as Live Link Face over loopback, recorded: {report.frames} frames, "
        f"{s['decode_errors']} errors, {s['drops']} drops -> {_q(report.take)}"
    )
    con.print(f"rig channels ({report.channels} columns):             {_q(report.rig_csv)}")
    a = report.authoring
    con.print(
        f"baked at 30 fps and simplified: {a['keys_before']} -> {a['keys_after']} keys, measured "
        f"max error {a['max_error']:.4f} (bound 0.002) -> {_q(a['simplified'])}"
    )
    con.print(f"stored in the Gesticon as clip {a['clip']}: {_q(a['gesticon'])}")
    if a["glb"] is not None:
        con.print(f"exported as glTF (face mesh, morph targets, animation): {_q(a['glb'])}")
    _mapping_errors(con)
    step(2)
    from facecast.demo.study import run_study_demo

    study = run_study_demo(out / "study")
    step(3)
    con.print(
        f"\n[bold]evaluation[/bold] (the paper's method on a [yellow]simulated[/yellow] study: "
        f"{study.respondents} respondents, {study.complete} complete; not real data)"
    )
    for pair, mean, low, high in study.jaccard:
        con.print(f"  J({pair}) mean {mean:.3f}  [{low:.3f}, {high:.3f}]")
    con.print(f"survey for LimeSurvey: {_q(study.survey)}")
    con.print(f"report:                {_q(study.report)}")
    if blender:
        _blender(con, Path(a["simplified"]), out, step, judge)
    else:
        con.print("\n(--no-blender: no .blend, no renders, no judge)")
    step(STEPS)


def _blender(con: Console, take: Path, out: Path, step, judge: bool = True) -> None:
    """The take in Blender: a .blend and a rendered video, through the bpy wheel."""
    from facecast.app import render_take
    from facecast.errors import FacecastError

    try:
        r = render_take(take, out / "take.mp4", size=(320, 240), blend=out / "take.blend")
    except FacecastError as e:  # no bpy here (make blender-env): everything else still ran
        con.print(f"\n[yellow]Blender step skipped[/yellow]: {_q(e)}")
        return
    con.print(
        f"\n[bold]Blender[/bold] (bpy wheel): scene with the character, its face board and the "
        f"take -> {_q(r['blend'])}\nrendered with Workbench at 320×240, {r['frames']} frames in "
        f"{r['render_s']:.0f} s -> {_q(r['video'])}"
    )
    step(4)
    if not judge:
        con.print("(--no-judge: no direct render, no re-tracking)")
        return
    direct = render_take(take, out / "take_direct.mp4", size=(320, 240), direct=True)
    con.print(
        f"rendered --direct (the tracker's weights on the shapes, no mapping or rig) in "
        f"{direct['render_s']:.0f} s -> {_q(direct['video'])}"
    )
    step(5)
    _judge(con, take, Path(r["video"]), Path(direct["video"]), step)


def _judge(con: Console, take: Path, rig_video: Path, direct_video: Path, step) -> None:
    """Re-track both renders with MediaPipe and say what the rig and the mapping cost."""
    from facecast.cli.evaluation import print_retrack
    from facecast.errors import FacecastError
    from facecast.pipeline import retrack

    try:
        rig = retrack(rig_video, take)
        step(6)
        direct = retrack(direct_video, take)
    except FacecastError as e:  # no MediaPipe here: everything else still ran
        con.print(f"\n[yellow]judge skipped[/yellow]: {_q(e)}")
        return
    con.print("\n[bold]the judge[/bold]: the renders re-tracked by MediaPipe's Face Landmarker")
    print_retrack(con, rig, f"rig-driven render ({DEFAULT_MAPPING} mapping)")
    print_retrack(con, direct, "direct render (no mapping, no rig)")

    def ratio(a, b):
        return "—" if a is None or not b else f"{a / b:.2f}×"

    r_ratio = ratio(rig.mean_r, direct.mean_r)
    j_ratio = ratio(rig.jaccard, direct.jaccard)
    con.print(
        f"what the control rig and the mapping cost (rig / direct): mean r {r_ratio}, "
        f"recognised {rig.recognised} / {direct.recognised} of {len(rig.segments)}, J {j_ratio} "
        "[dim](a tracker's reading, not people's)[/dim]"
    )


def _mapping_errors(con: Console) -> None:
    """The paper mapping's measured error next to its re-fit and the solved one (needs the CC0
    assets)."""
    from facecast.character.assets import AssetsMissing
    from facecast.retarget.error import mapping_error

    try:
        reports = [mapping_error(m) for m in ("paper", "paper-fit", "auto")]
    except AssetsMissing as e:
        con.print(f"[yellow]mapping error skipped:[/yellow] {_q(e)}")
        return
    t = Table(title="mapping error on the MakeHuman face (73 standard poses, mm per vertex)")
    for c in ("mapping", "mean", "p95", "max", "emotions mean"):
        t.add_column(c, justify="left" if c == "mapping" else "right")
    for r in reports:
        o, e = r.overall, r.by_kind()["emotion"]
        t.add_row(
            r.mapping,
            f"{o['mean_mm']:.3f}",
            f"{o['p95_mm']:.3f}",
            f"{o['max_mm']:.2f}",
            f"{e['mean_mm']:.3f}",
        )
    con.print(t)
