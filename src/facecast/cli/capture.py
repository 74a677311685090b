"""``facecast listen``, ``record``, ``send`` and ``export``: live capture from trackers."""

from __future__ import annotations

import math
import signal
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import typer
from rich.live import Live
from rich.table import Table

from facecast.cli import emit, json_option, plain
from facecast.errors import FacecastError
from facecast.sources.encode import PROTOCOLS
from facecast.sources.registry import SOURCES, VIDEO_SOURCES
from facecast.sources.transport import Receiver

SOURCE_HELP = "Source: " + ", ".join([*SOURCES, *VIDEO_SOURCES])
PROTOCOL_HELP = "Protocol: " + ", ".join(PROTOCOLS)
JSON = json_option()


def register(app: typer.Typer) -> None:
    """Add the commands to ``app``."""
    app.command("listen")(listen)
    app.command("record")(record_cmd)
    app.command("send")(send)
    app.command("export")(export)


def _source(name: str) -> str:
    if name not in SOURCES:
        raise FacecastError(f"unknown source {name!r} (sources: {', '.join(SOURCES)})")
    return name


FOLLOW_HELP = (
    "With several senders on one port: the Live Link Face subject name, OpenSeeFace face id or "
    "VMC sender address to keep (default: the first seen; the others are counted as ignored)."
)
ALLOW_HELP = "Comma-separated sender addresses, CIDR ranges (192.168.1.0/24) or host names."


def _receiver(
    source: str,
    port: int | None,
    host: str | None,
    listen_host: str,
    allow: str | None,
    follow: str | None = None,
):
    spec = SOURCES[_source(source)]
    where = (host or "127.0.0.1") if spec.transport == "tcp-client" else listen_host
    allowed = None if allow is None else allow.split(",")
    return Receiver(spec, port=port, host=where, allow=allowed, follow=follow)


class _SignalStop(threading.Event):
    """Set by Ctrl-C or SIGTERM; ``signal`` names which ("" while unset)."""

    def __init__(self) -> None:
        super().__init__()
        self.signal = ""


@contextmanager
def _stop_on_signals():
    """An event set by Ctrl-C or SIGTERM while the block runs (the handlers are restored after):
    a recording ends cleanly and keeps what arrived."""
    stop = _SignalStop()

    def handler(signum, _frame):
        stop.signal = signal.Signals(signum).name
        stop.set()

    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


def _angles(q) -> tuple[float, float, float]:
    """Head yaw, pitch, roll in degrees (``facecast.quat.yaw_pitch_roll``)."""
    from facecast.quat import yaw_pitch_roll

    yaw, pitch, roll = np.degrees(yaw_pitch_roll(q)[0])
    return float(yaw), float(pitch), float(roll)


def _view(rx: Receiver, extra: str = "") -> Table:
    """The live view's table (shown by a :func:`~facecast.cli.plain` console: text as is)."""
    from facecast.channels import get_schema

    s = rx.stats
    t = Table(title=f"facecast: {rx.spec.name} on {rx.host}:{rx.port} {extra}".strip())
    t.add_column("")
    t.add_column("")
    latest = rx.latest()
    t.add_row("rate", f"{s.rate:.0f} frames/s")
    t.add_row("frames / packets", f"{s.frames} / {s.packets}")
    t.add_row(
        "decode errors",
        f"{s.decode_errors}" + (f"  ({s.last_error})" if s.last_error else ""),
    )
    kernel = "" if s.kernel_drops is None else f" (+{s.kernel_drops} in the kernel)"
    t.add_row("drops / rejected / ignored", f"{s.drops}{kernel} / {s.rejected} / {s.ignored}")
    if s.following:
        t.add_row("following", s.following)
    if s.time_fallbacks:
        t.add_row("times from arrival", str(s.time_fallbacks))
    jit = s.jitter_ms
    t.add_row("jitter", "—" if math.isnan(jit) else f"{jit:.2f} ms")
    if latest is not None:
        _, f = latest
        yaw, pitch, roll = _angles(f.head_rotation)
        t.add_row("tracked", "yes" if f.tracked else "NO")
        t.add_row("head yaw/pitch/roll", f"{yaw:+.1f}° {pitch:+.1f}° {roll:+.1f}°")
        names = get_schema(f.schema).channels
        top = np.argsort(-np.abs(f.weights))[:6]
        t.add_row("most active", ", ".join(f"{names[i]} {f.weights[i]:.2f}" for i in top))
    else:
        t.add_row("waiting", "no frame yet")
    return t


def listen(
    source: str = typer.Option(..., "--source", "-s", help=SOURCE_HELP),
    port: int = typer.Option(None, "--port", "-p", help="Port (default: the source's own)."),
    listen_host: str = typer.Option(
        "127.0.0.1", help="Interface to listen on (0.0.0.0 for a phone on the LAN)."
    ),
    host: str = typer.Option(None, help="Tracker host for --source faceshift (TCP client)."),
    allow: str = typer.Option(None, help=ALLOW_HELP),
    follow: str = typer.Option(None, help=FOLLOW_HELP),
    duration: float = typer.Option(None, help="Stop after this many seconds (default: Ctrl-C)."),
    video: str = typer.Option(None, help="mediapipe only: video file."),
    camera: int = typer.Option(None, help="mediapipe only: camera index (0 = the first)."),
    model: Path = typer.Option(
        None, help="mediapipe only: another face_landmarker.task (default: the installed one)."
    ),
) -> None:
    """Show a live view of a tracker: rate, tracking, head angles, active channels, errors."""
    from facecast.sources.record import check_limits

    check_limits(duration, None)
    if source == "mediapipe":
        _listen_video(_video_source(video, camera), model, duration)
        return
    rx = _receiver(source, port, host, listen_host, allow, follow)
    con = plain()
    with rx:
        # the socket is bound: said on stderr first, so a script (or a test) knows when to send
        until = f" for {duration:g} s" if duration else " until Ctrl-C"
        plain(stderr=True).print(f"listening to {rx.spec.name} on {rx.host}:{rx.port}{until}")
        _live_view(rx, con, time.monotonic(), duration)
    if rx.failed:
        raise FacecastError(f"the receiver failed: {rx.failed}")
    con.print(f"stopped: {rx.stats.frames} frames, {rx.stats.decode_errors} decode errors")


def _live_view(rx, con, start: float, duration: float | None) -> None:
    with Live(_view(rx), console=con, refresh_per_second=4, transient=False) as live:
        try:
            while not rx.failed and (duration is None or time.monotonic() - start < duration):
                time.sleep(0.25)
                live.update(_view(rx))
        except KeyboardInterrupt:
            pass


def record_cmd(
    source: str = typer.Option(..., "--source", "-s", help=SOURCE_HELP),
    output: Path = typer.Option(..., "-o", "--output", help="Take file to write (.fctake)."),
    port: int = typer.Option(None, "--port", "-p", help="Port (default: the source's own)."),
    duration: float = typer.Option(None, help="Seconds to record (default: until Ctrl-C)."),
    frames: int = typer.Option(None, help="Frames to record (default: until Ctrl-C)."),
    listen_host: str = typer.Option("127.0.0.1", help="Interface to listen on."),
    host: str = typer.Option(None, help="Tracker host for --source faceshift (TCP client)."),
    allow: str = typer.Option(None, help=ALLOW_HELP),
    follow: str = typer.Option(None, help=FOLLOW_HELP),
    performer: str = typer.Option("", help="Performer name stored in the take."),
    video: str = typer.Option(None, help="mediapipe only: video file."),
    camera: int = typer.Option(None, help="mediapipe only: camera index (0 = the first)."),
    model: Path = typer.Option(
        None, help="mediapipe only: another face_landmarker.task (default: the installed one)."
    ),
    force: bool = typer.Option(False, "--force", help="Replace an existing take file."),
    as_json: bool = JSON,
) -> None:
    """Record every received frame into a take until --duration, --frames, Ctrl-C or SIGTERM
    (journaled: a crash loses at most ~0.5 s; Ctrl-C and SIGTERM write the take)."""
    from facecast.sources.record import check_limits, record

    check_limits(duration, frames)
    if output.exists() and not force:  # a take is unrepeatable: never replaced by accident
        raise FacecastError("the take exists; give --force to replace it", file=str(output))

    if source == "mediapipe":
        _record_video(_video_source(video, camera), model, output, frames, duration, performer)
        return
    rx = _receiver(source, port, host, listen_host, allow, follow)
    err = plain(stderr=True)
    until = "" if duration or frames else " until Ctrl-C"
    with rx, _stop_on_signals() as stop:
        err.print(f"recording {rx.spec.name} on {rx.host}:{rx.port}{until} -> {output}")
        result = record(
            rx, output, duration=duration, frames=frames, stop=stop,
            meta={"performer": performer},
        )  # fmt: skip
    s = result.stats
    kernel = "" if s["kernel_drops"] is None else f" (+{s['kernel_drops']} in the kernel)"
    summary = {"take": str(result.path), "frames": result.frames,
               "schema": result.take.frames.schema.id, "stopped_by": stop.signal,
               "other_schema": result.other_schema, "stats": dict(s)}  # fmt: skip
    emit(
        as_json,
        summary,
        (f"stopped by {stop.signal}: " if stop.signal else "")
        + f"{result.frames} frames ({result.take.frames.schema.id}), {s['decode_errors']} decode "
        f"errors, {s['drops']} drops{kernel}, {s['rejected']} rejected, {s['ignored']} from "
        f"other senders, {s['time_fallbacks']} times from arrival"
        + (f", {result.other_schema} of another schema left out" if result.other_schema else "")
        + f" -> {result.path}",
    )


def send(
    input: Path = typer.Argument(..., help="Take, .fsb, .gesichter or frame CSV to send."),
    protocol: str = typer.Option(..., "--protocol", help=PROTOCOL_HELP),
    port: int = typer.Option(None, "--port", "-p", help="Port (default: the protocol's own)."),
    host: str = typer.Option(
        "127.0.0.1", help="Receiver host (UDP), or where to listen (faceshift)."
    ),
    rate: str = typer.Option(
        "real", help="real: the frames' own timing; max: as fast as possible."
    ),
    mode: str = typer.Option("server", help="faceshift only: server (as Studio) or client."),
    speed: float = typer.Option(1.0, help="With --rate real: play this many times faster."),
    as_json: bool = JSON,
) -> None:
    """Stream frames to a receiver in a tracker protocol (the demo's tracker, a test peer)."""
    from facecast.formats import read_frames
    from facecast.sources.transport import send_frames

    batch = read_frames(input)
    result = send_frames(batch, protocol, port, host, rate, mode, speed=speed)
    emit(as_json, {"frames": result.frames, "protocol": protocol, "seconds": result.seconds},
         f"sent {result.frames} frames as {protocol} in {result.seconds:.2f} s")  # fmt: skip


def export(
    take: Path = typer.Argument(
        ..., help="Take (.fctake, a recording's .journal, or any frame file: take import)."
    ),
    output: Path = typer.Option(
        ..., "-o", "--output", help="File to write; its ending picks the format (take formats)."
    ),
    raw: bool = typer.Option(False, "--raw", help="The raw stream."),
    sampled: bool = typer.Option(False, "--sampled", help="The rig curves at every frame."),
    fps: float = typer.Option(
        None, "--fps", help="With --sampled: frame rate (default the take's)."
    ),
    as_json: bool = JSON,
) -> None:
    """Export a take in the format OUT's ending names (facecast take formats lists them: glTF,
    FBX, USD, BVH, JSON, the Live Link Face CSV, .fsb), or a CSV of the raw stream (--raw) or of
    the rig curves at every frame (--sampled)."""
    from facecast.anim.ops import sampled_table
    from facecast.formats import export_take, import_take
    from facecast.formats.rawcsv import write_raw_csv
    from facecast.pipeline import baked_take

    if raw and sampled:
        raise FacecastError("choose --raw (the raw stream) or --sampled (the rig curves), not both")
    t = import_take(take) if raw else baked_take(take)
    kind = "raw" if raw else "sampled" if sampled else output.suffix.lower().lstrip(".")
    rows = len(t)
    if not raw and not sampled:
        path = export_take(t, output)
        rows = len(sampled_table(t)[1]) if t.curves is not None else len(t)
        msg = f"{rows} {'frames' if t.curves is not None else 'raw frames'} -> {path}"
    elif raw:
        path = write_raw_csv(t, output)
        msg = f"{len(t)} frames ({t.frames.schema.id}) -> {path}"
    else:
        from facecast.csvtable import write_csv_table

        cols, table = sampled_table(t, fps)
        path = write_csv_table(output, cols, table, ["%d", "%.6f"] + ["%.9g"] * (len(cols) - 2))
        rows = len(table)
        msg = f"{len(table)} frames x {len(cols) - 2} rig channels -> {path}"
    emit(as_json, {"output": str(path), "format": kind, "frames": rows,
                   "timecode": t.timecode}, msg)  # fmt: skip


def _video_source(video: str | None, camera: int | None) -> str | int:
    """``--video FILE`` or ``--camera N`` (a bare number given to --video is a camera too)."""
    if (video is None) == (camera is None):
        raise FacecastError("--source mediapipe needs --video FILE or --camera N (one of them)")
    if camera is not None:
        if camera < 0:
            raise FacecastError(f"--camera must be 0 or more (not {camera})")
        return camera
    return int(video) if video.isdigit() else video


def _record_video(video, model, output: Path, frames, duration, performer: str) -> None:
    from facecast.sources.record import record_video

    if isinstance(video, int) and frames is None and duration is None:
        raise FacecastError("give --duration SECONDS or --frames N for a camera")
    result = record_video(
        video, output, model=model, frames=frames, duration=duration,
        meta={"performer": performer},
    )  # fmt: skip
    s = result.stats
    plain(stderr=True).print(
        f"{result.frames} frames (mediapipe52), {s['tracked']} with a face -> {result.path}"
    )


def _listen_video(video, model, duration: float | None) -> None:
    from facecast.channels import get_schema
    from facecast.sources.mediapipe import video_frames

    names = get_schema("mediapipe52").channels
    con = plain()
    start = time.monotonic()
    n = 0
    with Live(console=con, refresh_per_second=4) as live:
        try:
            for f in video_frames(video, model):
                n += 1
                top = np.argsort(-np.abs(f.weights))[:6]
                t = Table(title=f"facecast: mediapipe on {video}")
                t.add_column("")
                t.add_column("")
                t.add_row("frames", str(n))
                t.add_row("rate", f"{n / max(time.monotonic() - start, 1e-6):.0f} frames/s")
                t.add_row("tracked", "yes" if f.tracked else "NO")
                t.add_row("most active", ", ".join(f"{names[i]} {f.weights[i]:.2f}" for i in top))
                live.update(t)
                if duration is not None and time.monotonic() - start >= duration:
                    break
        except KeyboardInterrupt:
            pass
    con.print(f"stopped: {n} frames")
