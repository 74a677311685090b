"""``facecast eval``: the paper's evaluation method — survey, import, tables, Jaccard, report."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from facecast.cli import json_option, plain, progress_bar, quiet_option
from facecast.errors import FacecastError
from facecast.evaluation.design import load_design, paper_design
from facecast.evaluation.io import read_responses
from facecast.evaluation.limesurvey import write_limesurvey_export, write_survey
from facecast.evaluation.simulate import simulate_study
from facecast.evaluation.tablefile import read_table_csv
from facecast.evaluation.tables import IDEAL, build_tables, jaccard

# The report (scipy.stats, matplotlib) is imported by its command only, to keep start-up fast.

eval_app = typer.Typer(
    help="The paper's evaluation method: survey, LimeSurvey round trip, tables, Jaccard, report.",
    no_args_is_help=True,
)

DESIGN = typer.Option(..., "--design", "-d", help="Study design file (JSON).")


def register(app: typer.Typer) -> None:
    """Add the command group to ``app``."""
    app.add_typer(eval_app, name="eval")


def _out(path: Path) -> Path:
    if not path.parent.is_dir():
        raise FacecastError("the output folder does not exist", file=str(path))
    return path


@eval_app.command("design")
def design_cmd(
    output: Path = typer.Option(..., "-o", "--output", help="Design file to write."),
    videos: str = typer.Option("videos", help="Folder the video files are in."),
) -> None:
    """Write the paper's study design (54 videos: 6 reference, 24 live, 24 rendered) to edit."""
    path = paper_design(videos).save(_out(output))
    plain(stderr=True).print(f"wrote {path}")


@eval_app.command("survey")
def survey_cmd(
    design: Path = typer.Argument(..., help="Study design file."),
    output: Path = typer.Option(..., "-o", "--output", help="LimeSurvey TSV structure (.txt)."),
) -> None:
    """Generate the survey as LimeSurvey's tab-separated import file (one random page per video)."""
    d = load_design(design)
    path = write_survey(d, output)
    plain(stderr=True).print(
        f"wrote {path}: {len(d.stimuli)} video pages (random_group VIDEOS) + 3 introduction pages"
    )


@eval_app.command("import")
def import_cmd(
    responses: Path = typer.Argument(..., help="LimeSurvey response export (CSV) or long CSV."),
    design: Path = DESIGN,
    output: Path = typer.Option(..., "-o", "--output", help="Study file to write (JSON)."),
    allow_extra: bool = typer.Option(
        False, help="Ignore export columns that are not codes of the design."
    ),
) -> None:
    """Import responses into a study file (all or nothing: nothing is written on an error)."""
    study = read_responses(responses, design, allow_extra=allow_extra)
    path = study.save(_out(output))
    plain(stderr=True).print(
        f"{len(study.respondents)} respondents ({int(study.complete.sum())} complete), "
        f"{study.n_ratings} ratings -> {path}"
    )


@eval_app.command("simulate")
def simulate_cmd(
    design: Path = DESIGN,
    output: Path = typer.Option(..., "-o", "--output", help="LimeSurvey-style export to write."),
    respondents: int = typer.Option(96, min=2),
    complete: int = typer.Option(30, min=0),
    seed: int = typer.Option(0),
) -> None:
    """Write simulated responses (NOT real data) as a LimeSurvey export, to try the analysis."""
    d = load_design(design)
    study = simulate_study(
        d, np.random.default_rng(seed), respondents=respondents, complete=min(complete, respondents)
    )
    path = write_limesurvey_export(study, _out(output))
    plain(stderr=True).print(f"wrote {path} (simulated, seed {seed})")


@eval_app.command("tables")
def tables_cmd(
    responses: Path = typer.Argument(..., help="Study file, LimeSurvey export or long CSV."),
    design: Path = typer.Option(None, "--design", "-d", help="Design (needed for CSV responses)."),
    raw: bool = typer.Option(False, help="Show raw counts instead of normalised tables."),
    as_json: bool = json_option("the tables"),
) -> None:
    """Print the contingency tables (Table 2 style) per intended emotion and video type."""
    study = read_responses(responses, design)
    tables = build_tables(study)
    d = study.design
    if as_json:  # {"emotions", "levels", "tables": {type: {intended: [[...] per rated emotion]}}}
        out = {"emotions": list(d.emotion_names), "levels": list(d.levels), "raw": raw, "tables": {
            kind: {e: np.asarray(tables.table(kind, e, raw=raw and kind != IDEAL)).tolist()
                   for e in d.emotion_names} for kind in [*d.types, IDEAL]}}  # fmt: skip
        typer.echo(json.dumps(out, indent=1))
        return
    con = plain()
    for emotion in d.emotion_names:
        for kind in [*d.types, IDEAL]:
            t = tables.table(kind, emotion, raw=raw and kind != IDEAL)
            shown = "raw" if raw or kind == d.normalise_to else "normalised"
            table = Table(title=f"{emotion} videos, {kind} ({shown})")
            table.add_column("")
            for level in d.levels:
                table.add_column(str(level), justify="right")
            digits = 0 if shown == "raw" or kind == IDEAL else 2
            for name, row in zip(d.emotion_names, t, strict=True):
                table.add_row(name[:3].title(), *(f"{v:.{digits}f}" for v in row))
            con.print(table)


@eval_app.command("jaccard")
def jaccard_cmd(
    a: Path = typer.Argument(
        ..., help="First table (CSV, numbers only or with labels), or a report_tables.csv."
    ),
    b: Path = typer.Argument(None, help="Second table, same shape (default: A again)."),
    types: str = typer.Option(
        None, "--types", help="With report_tables.csv: the two video types, e.g. rendered,live."
    ),
    as_json: bool = json_option("J (per intended emotion with --types)"),
) -> None:
    """Generalised Jaccard J = Σmin/Σmax of two tables, to 6 decimals. With the long
    ``report_tables.csv`` that ``eval report`` writes, J of two video types' normalised tables
    per intended emotion, and their mean."""
    from facecast.evaluation.tablefile import is_long_tables, read_long_tables

    b = b or a
    if is_long_tables(a) or is_long_tables(b):
        if not types or types.count(",") != 1:
            raise FacecastError("a report_tables.csv needs --types TYPE_A,TYPE_B", file=str(a))
        ta, tb = (s.strip() for s in types.split(","))
        x, y = read_long_tables(a, ta), read_long_tables(b, tb)
        per = {e: float(jaccard(x[e], y[e])) for e in x if e in y}
        if not per:
            raise FacecastError(f"no intended emotion in common between {ta} and {tb}", file=str(b))
        mean = float(np.mean(list(per.values())))
        if as_json:
            typer.echo(json.dumps({"types": [ta, tb], "per_emotion": per, "mean": mean}))
        else:
            for e, v in per.items():
                typer.echo(f"{e}\t{v:.6f}")
            typer.echo(f"mean\t{mean:.6f}")
        return
    x, y = read_table_csv(a), read_table_csv(b)
    if x.shape != y.shape:
        raise FacecastError(f"tables differ in shape: {x.shape} and {y.shape}", file=str(b))
    j = float(jaccard(x, y))
    typer.echo(json.dumps({"J": j}) if as_json else f"{j:.6f}")


@eval_app.command("report")
def report_cmd(
    responses: Path = typer.Argument(..., help="Study file, LimeSurvey export or long CSV."),
    design: Path = typer.Option(None, "--design", "-d", help="Design (needed for CSV responses)."),
    output: Path = typer.Option(..., "-o", "--output", help="HTML report to write."),
    as_json: bool = typer.Option(False, "--json", help="Also print every number as JSON."),
    resamples: int = typer.Option(2000, min=100, help="Bootstrap resamples of respondents."),
    ci: str = typer.Option("bca", help="Interval method: bca, basic or percentile."),
    seed: int = typer.Option(0, help="Seed of the bootstrap."),
    screen_rule: str = typer.Option(
        "word_in_top", help="word_in_top, word_is_unique_top, word_is_intended."
    ),
    screen_min_share: float = typer.Option(0.5, help="Flag respondents below this consistency."),
    exclude_flagged: bool = typer.Option(False, help="Drop flagged respondents from the analysis."),
    tost_margin: float = typer.Option(0.5, help="Equivalence margin in rating points."),
    allow_extra: bool = typer.Option(
        False, help="Ignore export columns that are not design codes."
    ),
) -> None:
    """Analyse a study into an HTML report (+ report.json and CSV tables beside it)."""
    if ci not in ("bca", "basic", "percentile"):
        raise FacecastError(f"--ci must be bca, basic or percentile, not {ci!r}")
    if screen_rule not in ("word_in_top", "word_is_unique_top", "word_is_intended"):
        raise FacecastError(f"unknown --screen-rule {screen_rule!r}")
    from facecast.evaluation.report import ReportOptions, write_report

    study = read_responses(responses, design, allow_extra=allow_extra)
    options = ReportOptions(
        n_resamples=resamples,
        ci_method=ci,
        seed=seed,
        screen_rule=screen_rule,
        screen_min_share=screen_min_share,
        exclude_flagged=exclude_flagged,
        tost_margin=tost_margin,
    )
    data, paths = write_report(study, _out(output), options)
    if as_json:
        typer.echo(json.dumps(data, indent=1))
    con = plain(stderr=True)
    for row in data["jaccard"]:
        pair = " vs ".join(row["pair"])
        con.print(
            f"J({pair}) mean {row['mean']:.3f} "
            f"[{row['ci_low']['mean']:.3f}, {row['ci_high']['mean']:.3f}]"
        )
    con.print("wrote " + ", ".join(str(p) for p in paths))


@eval_app.command("retrack")
def retrack_cmd(
    video: Path = typer.Argument(..., help="A rendered video of the take (.mp4, .avi, ...)."),
    reference: Path = typer.Option(
        ..., "--reference", "-r", help="The take that drove the render (.fctake)."
    ),
    labels: Path = typer.Option(
        None, "--labels", help="CSV start,end,emotion (default: the take's own labels)."
    ),
    start: float = typer.Option(0.0, "--start", help="Take time (s) of the video's first frame."),
    model: Path = typer.Option(
        None, "--model", help="Another face_landmarker.task (default: the installed one)."
    ),
    calibration: Path = typer.Option(
        None,
        "--calibration",
        help="An eval calibrate result (calibration.json or its folder): also the mean r "
        "without the channels it found unseen.",
    ),
    as_json: bool = typer.Option(False, "--json", help="The full report as JSON on stdout."),
    quiet: bool = quiet_option(),
    progress_lines: bool = typer.Option(
        False,
        "--progress-lines",
        help="For a program running this command: a line 'facecast-progress: DONE TOTAL' on "
        "stderr after each frame tracked.",
    ),
) -> None:
    """Judge a rendered take: track every frame with MediaPipe and compare with the take that
    drove it (faces detected, per-channel r and error, emotions recognised, a virtual
    respondent's Jaccard — a tracker's reading, not people's)."""
    from facecast.blenderjob import progress_line
    from facecast.pipeline import retrack

    with progress_bar("re-tracking", "frames", quiet or as_json) as update:

        def tracked(done: int, total: int | None = None) -> None:
            update(done, total)
            if progress_lines:
                print(progress_line(done, total), file=sys.stderr, flush=True)

        report = retrack(video, reference, model=model, labels=labels, start=start,
                         calibration=calibration, progress=tracked)  # fmt: skip
    if as_json:
        print(json.dumps(report.as_dict(), indent=1))
        return
    print_retrack(Console(), report)


@eval_app.command("calibrate")
def calibrate_cmd(
    output: Path = typer.Argument(
        ..., help="A folder for calibration.fctake, calibration.mp4 and calibration.json."
    ),
    mapping: str = typer.Option(
        None,
        "--mapping",
        "-m",
        help="Render through this mapping and the face board (default: the shapes directly).",
    ),
    channels: str = typer.Option(
        None,
        "--channels",
        help="ARKit channels, comma-separated (default: all but eyeLook* and tongueOut).",
    ),
    size: str = typer.Option("320x240", "--size", help="Width x height of the render."),
    engine: str = typer.Option("workbench", "--engine", help="workbench, eevee or cycles."),
    samples: int = typer.Option(
        None, "--samples", help="Anti-aliasing samples per frame (as for render)."
    ),
    assets: str = typer.Option(None, "--assets", help="MakeHuman data folder or packed .npz."),
    as_json: bool = json_option(),
    quiet: bool = quiet_option(),
) -> None:
    """Which ARKit channels the judge can see on the character: each channel moves alone in a
    calibration take, rendered (on the shapes, or through --mapping and the rig) and re-tracked
    with MediaPipe; per channel r, the reading per unit of input and what else rose."""
    from contextlib import ExitStack

    from facecast.app import calibrate, render_samples
    from facecast.cli.blender import parse_size

    wh = parse_size(size)
    render_samples(engine, samples)
    names = None if channels is None else tuple(c.strip() for c in channels.split(",") if c.strip())
    bars: dict[str, object] = {}
    with ExitStack() as stack:

        def update(stage: str, done: int, total: int | None = None) -> None:
            if stage not in bars:
                bars[stage] = stack.enter_context(progress_bar(stage, "frames", quiet or as_json))
            bars[stage](done, total)

        result = calibrate(output, mapping, channels=names, size=wh, engine=engine,
                           samples=samples, assets=assets, progress=update)  # fmt: skip
    if as_json:
        print(json.dumps(result.as_dict(), indent=1))
        return
    print_visibility(Console(), result)


def print_visibility(con: Console, result) -> None:
    """The calibration table: per channel its verdict, r, response and cross-talk."""
    d = result.as_dict()
    how = f"through the {d['mapping']} mapping and the rig" if d["mapping"] else "on the shapes"
    t = Table(title=f"what the tracker sees of each channel, rendered {how}")
    for col, just in (("channel", "left"), ("verdict", "left"), ("r", "right"),
                      ("response", "right"), ("also rose", "left")):  # fmt: skip
        t.add_column(col, justify=just)
    colour = {"seen": "green", "faint": "yellow", "unseen": "red"}
    for name, c in d["channels"].items():
        resp = "—" if c["response"] is None else f"{c['response']:.2f}"
        also = ", ".join(f"{k} {v:.2f}" for k, v in c["also"].items())
        t.add_row(name, f"[{colour[c['verdict']]}]{c['verdict']}[/]", f"{c['r']:+.2f}", resp,
                  escape(also))  # fmt: skip
    con.print(t)
    con.print(
        f"  {d['frames']} frames, face detected in {d['detected']:.1%}: {len(d['seen'])} seen, "
        f"{len(d['faint'])} faint, {len(d['unseen'])} unseen of {len(d['channels'])} -> "
        f"{escape(str(Path(d['video']).with_suffix('.json')))}"
    )
    for note in d["notes"]:
        con.print(f"  [yellow]note[/yellow]: {escape(str(note))}")


def apex_summary(apex: dict[str, dict]) -> str:
    """A segment's prototype channels as ``name shown→read``, the two sides of a pair as one
    (their mean, the side dropped from the name), the strongest shown first."""
    pairs: dict[str, list[dict]] = {}
    for name, v in apex.items():
        pairs.setdefault(name.removesuffix("Left").removesuffix("Right"), []).append(v)
    rows = [(k, np.mean([v["shown"] for v in vs]), np.mean([v["read"] for v in vs]))
            for k, vs in pairs.items()]  # fmt: skip
    rows.sort(key=lambda row: -row[1])
    return ", ".join(f"{k} {shown:.2f}→{read:.2f}" for k, shown, read in rows) or "—"


def print_retrack(con: Console, report, title: str | None = None) -> None:
    """The judge's summary: detection, channel agreement, recognition, the virtual respondent."""
    d = report.as_dict()
    con.print(
        f"[bold]{escape(title or 'retrack')}[/bold]: "
        f"{escape(str(d['video']))} against {escape(str(d['reference']))}"
    )
    mean_r = "—" if d["mean_r"] is None else f"{d['mean_r']:.3f}"
    con.print(
        f"  {d['frames']} frames at {d['fps']:g} fps, face detected in {d['detected']:.1%}; "
        f"mean r over {len(d['channels'])} moving channels {mean_r}"
        + ("" if d["gaze_r"] is None else f", gaze (eyeLook) r {d['gaze_r']:.3f}")
        + ("" if d["gaze_r_open"] is None else f" ({d['gaze_r_open']:.3f} with the eyes open)")
    )
    if d["unseen"] is not None:
        seen_r = "—" if d["mean_r_seen"] is None else f"{d['mean_r_seen']:.3f}"
        con.print(
            f"  without the {len(d['unseen'])} the calibration found unseen, mean r over "
            f"{len(d['channels']) - len(d['unseen'])} channels {seen_r}"
            + (f" (left out: {escape(', '.join(d['unseen']))})" if d["unseen"] else "")
        )
    if d["channels"]:
        worst = sorted(d["channels"].items(), key=lambda kv: kv[1]["r"])
        con.print(
            "  lowest r: "
            + ", ".join(f"{k} {v['r']:+.2f} (lag {v['lag']:+d})" for k, v in worst[:4])
            + "; highest: "
            + ", ".join(f"{k} {v['r']:+.2f}" for k, v in worst[::-1][:3])
        )
    if d["labelled"]:
        t = Table(title="expression recognition (nearest prototype at the apex)")
        t.add_column("intended")
        t.add_column("recognised")
        t.add_column("cosine to intended", justify="right")
        t.add_column("J (virtual respondent)", justify="right")
        for seg in d["segments"]:
            cos = seg.get("cosine", {}).get(seg["emotion"])
            j = d["jaccard_by_emotion"].get(seg["emotion"])
            t.add_row(
                escape(str(seg["emotion"])),
                escape(str(seg["recognised"] or f"— ({seg.get('note', '')})")),
                "—" if cos is None else f"{cos:.2f}",
                "—" if j is None else f"{j:.3f}",
            )
        con.print(t)
        con.print("  the intended prototype at the apex, shown → read:")
        for seg in d["segments"]:
            shown = apex_summary(seg.get("apex", {}))
            con.print(f"    {escape(str(seg['emotion']))}: {escape(shown)}")
        jac = "—" if d["jaccard"] is None else f"{d['jaccard']:.3f}"
        con.print(
            f"  recognised {d['recognised']} of {d['labelled']}; virtual respondent J vs the "
            f"ideal table {jac} [dim](a face tracker's reading, not people's)[/dim]"
        )
    for note in d["notes"]:
        con.print(f"  [yellow]note[/yellow]: {escape(str(note))}")
