"""The demo pipeline: generate the performance, stream it over loopback in the Live Link Face
protocol, record it into a take, retarget the take, summarise."""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from facecast.demo.performance import six_emotions
from facecast.errors import FacecastError
from facecast.formats.framecsv import write_frames_csv
from facecast.pipeline import retarget_file
from facecast.retarget.mapping import DEFAULT_MAPPING
from facecast.sources.record import journal_path, record
from facecast.sources.transport import Receiver, send_frames

__all__ = ["DemoReport", "EmotionRow", "run_demo"]


@dataclass(frozen=True)
class EmotionRow:
    """One emotion at its apex: the largest control values and the derived channels."""

    emotion: str
    apex: float
    top: list[tuple[str, float]]
    mouth_retraction: float
    jaw: float


@dataclass(frozen=True)
class DemoReport:
    """Where the demo wrote its outputs and what the face board did."""

    performance: Path
    take: Path
    rig_csv: Path
    frames: int
    sent: int
    stats: dict
    channels: int
    rows: list[EmotionRow]
    authoring: dict


def stream_and_record(
    batch, take_path: Path, speed: float = 4.0, meta: dict | None = None
) -> tuple[Path, dict]:
    """Send ``batch`` over loopback as Live Link Face packets and record them into a take
    (``meta`` is stored in it besides the performer)."""
    for p in (take_path, journal_path(take_path)):
        p.unlink(missing_ok=True)
    errors: list[Exception] = []
    with Receiver("livelinkface", port=0) as rx:

        def sender() -> None:
            try:
                send_frames(batch, "livelinkface", rx.port, rate="real", speed=speed)
            except FacecastError as e:
                errors.append(e)

        thread = threading.Thread(target=sender, name="facecast-demo-sender")
        thread.start()
        result = record(
            rx, take_path, frames=len(batch), duration=60.0,
            meta={"performer": "demo", **(meta or {})},
        )  # fmt: skip
        thread.join()
    if errors:
        raise errors[0]
    return result.path, result.stats


def author(take: Path, out: Path) -> dict:
    """Bake the take at 30 fps, simplify it within 0.002 rig units, store it in a Gesticon."""
    from facecast.gesticon import Gesticon
    from facecast.pipeline import bake_take, simplify_take

    baked = out / "take_baked.fctake"
    bake_take(take, 30.0, DEFAULT_MAPPING, output=baked)
    simple = simplify_take(baked, 0.002, output=out / "take_simplified.fctake")
    db = out / "gesticon.sqlite"
    db.unlink(missing_ok=True)
    lib = Gesticon(db)
    clip = lib.add(simple.take, "six emotions (demo)", "emotion", None, ["demo", "six-emotions"])
    glb = None
    try:
        from facecast.formats import export_take

        glb = export_take(simple.take, out / "take.glb")
    except FacecastError:  # the MakeHuman assets are missing: everything else still runs
        glb = None
    return {
        "glb": glb,
        "baked": baked,
        "simplified": simple.path,
        "keys_before": simple.keys_before,
        "keys_after": simple.keys_after,
        "max_error": simple.max_error,
        "gesticon": db,
        "clip": clip,
    }


def run_demo(out: str | Path, *, top: int = 4) -> DemoReport:
    """Run the demo into folder ``out`` (created if needed)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    batch, segments = six_emotions()
    perf = write_frames_csv(batch, out / "performance_arkit52.csv")
    labels = [[round(s.start, 4), round(s.end, 4), s.emotion] for s in segments]  # for the judge
    take, stats = stream_and_record(
        batch, out / "take_livelinkface.fctake", meta={"labels": labels}
    )
    result = retarget_file(take, out / "rig_mhx-panel.csv", DEFAULT_MAPPING)
    authoring = author(take, out)
    frames = result.rig_frames
    n_ctrl = frames.rig.n_control_channels
    rows = []
    for seg in segments:
        i = int(np.searchsorted(frames.time, (seg.apex_start + seg.apex_end) / 2))
        values = frames.values[i, :n_ctrl]
        order = np.argsort(-np.abs(values))[:top]
        rows.append(
            EmotionRow(
                emotion=seg.emotion,
                apex=float(frames.time[i]),
                top=[(frames.channels[j], float(values[j])) for j in order if values[j] != 0],
                mouth_retraction=float(frames.column("mouth_retraction")[i]),
                jaw=float(frames.column("Jaw.rot_z")[i]),
            )
        )
    return DemoReport(
        perf,
        take,
        result.output,
        len(frames),
        len(batch),
        stats,
        len(frames.channels),
        rows,
        authoring,
    )
