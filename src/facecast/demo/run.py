"""The demo pipeline: generate the performance, write it, retarget the file, summarise."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from facecast.demo.performance import six_emotions
from facecast.export.framecsv import write_frames_csv
from facecast.pipeline import retarget_file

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
    rig_csv: Path
    frames: int
    channels: int
    rows: list[EmotionRow]


def run_demo(out: str | Path, *, top: int = 4) -> DemoReport:
    """Run the demo into folder ``out`` (created if needed)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    batch, segments = six_emotions()
    perf = write_frames_csv(batch, out / "performance_arkit52.csv")
    result = retarget_file(perf, out / "rig_mhx-panel.csv", "paper")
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
    return DemoReport(perf, result.output, len(frames), len(frames.channels), rows)
