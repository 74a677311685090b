"""``facecast blend`` and ``facecast render``: a take in Blender, through the bpy wheel."""

from __future__ import annotations

import re
from pathlib import Path

import typer

from facecast.cli import emit, json_option, progress_bar, quiet_option
from facecast.errors import FacecastError

DIRECT_HELP = (
    "Drive the character's ARKit shapes straight from the take's tracker weights, bypassing "
    "mapping and rig (the upper bound the judge compares the rig-driven render with)."
)


GAZE_HELP = (
    "How the eyes follow the take: rotation (each eye bone turns by the tracker's angles) or "
    "target (both eyes aim at a Gaze bone in front of the face, keyed from those angles; the MHX "
    "rig's mode)."
)


def _gaze(gaze: str) -> str:
    from facecast.app import GAZE_MODES

    if gaze not in GAZE_MODES:
        raise FacecastError(f"--gaze must be {' or '.join(GAZE_MODES)} (not {gaze!r})")
    return gaze


def parse_size(size: str) -> tuple[int, int]:
    """``--size WIDTHxHEIGHT`` as (width, height), each at least 16 pixels."""
    m = re.fullmatch(r"(\d+)x(\d+)", size)
    if not m or min(int(m[1]), int(m[2])) < 16:
        raise FacecastError(f"--size must be WIDTHxHEIGHT, e.g. 640x480 (not {size!r})")
    return int(m[1]), int(m[2])


def register(app: typer.Typer) -> None:
    app.command("blend")(blend)
    app.command("render")(render)


def blend(
    take: Path = typer.Argument(..., help="A baked take (.fctake)."),
    output: Path = typer.Option(..., "-o", "--output", help="The .blend to write."),
    assets: str = typer.Option(None, "--assets", help="MakeHuman data folder or packed .npz."),
    direct: bool = typer.Option(False, "--direct", help=DIRECT_HELP),
    gaze: str = typer.Option("rotation", "--gaze", help=GAZE_HELP),
    as_json: bool = json_option(),
) -> None:
    """Write a Blender scene: the character, its face board and the take as its action."""
    if output.suffix != ".blend":
        raise FacecastError("the output must end in .blend", file=str(output))
    from facecast.app import blend_take

    r = blend_take(take, output, assets, direct, _gaze(gaze))
    emit(as_json, r, f"{r['frames']} frames at {r['fps']} fps -> {r['blend']}")


def render(
    take: Path = typer.Argument(..., help="A baked take (.fctake)."),
    output: Path = typer.Option(
        ...,
        "-o",
        "--output",
        help="The .mp4 to write, or a folder for a PNG sequence (frame_000000.png, …).",
    ),
    engine: str = typer.Option("workbench", "--engine", help="workbench, eevee or cycles."),
    size: str = typer.Option("640x480", "--size", help="Width x height in pixels."),
    samples: int = typer.Option(
        None,
        "--samples",
        help="Anti-aliasing samples per frame: Workbench 0 (none), 1 (FXAA), 5 (default), 8, "
        "11, 16 or 32; EEVEE (default 64) and Cycles (default 16) any from 1. Fewer render "
        "faster.",
    ),
    side_video: Path = typer.Option(
        None, "--side-video", help="The performer's video, shown on the left."
    ),
    assets: str = typer.Option(None, "--assets", help="MakeHuman data folder or packed .npz."),
    direct: bool = typer.Option(False, "--direct", help=DIRECT_HELP),
    gaze: str = typer.Option("rotation", "--gaze", help=GAZE_HELP),
    as_json: bool = json_option(),
    quiet: bool = quiet_option(),
) -> None:
    """Render the take on the character to a video (frames by Blender, encoded by ffmpeg)."""
    size_wh = parse_size(size)
    from facecast.app import ENGINES, render_samples

    if engine not in ENGINES:
        raise FacecastError(f"--engine must be {', '.join(ENGINES)} (not {engine!r})")
    render_samples(engine, samples)
    sequence = output.suffix == "" or output.is_dir()
    if not sequence and output.suffix != ".mp4":
        raise FacecastError("the output must end in .mp4 or be a folder", file=str(output))
    if sequence and side_video is not None:
        raise FacecastError("--side-video needs a video output (.mp4)", file=str(output))
    if side_video is not None and not side_video.exists():
        raise FacecastError("no such video", file=str(side_video))
    from facecast.app import render_take

    with progress_bar("rendering", "frames", quiet or as_json) as update:
        r = render_take(take, output, engine, size_wh, side_video, assets, direct, _gaze(gaze),
                        progress=update, samples=samples)  # fmt: skip
    fps = r["frames"] / r["render_s"] if r["render_s"] else 0.0
    emit(
        as_json,
        {**r, "frames_per_second": fps},
        f"{r['frames']} frames ({engine}, {size}) in {r['render_s']:.1f} s ({fps:.1f} frames/s) "
        f"-> {r.get('video') or r['frames_dir']}",
    )
