"""Render the README's pictures headless through the bpy wheel (``make docs``).

``docs/render-frame.png``: the character with its face board driven by the demo take (the
default mapping), at the apex of happiness, Workbench, 640×480, through the bpy wheel.
``docs/emotions.png``: the six emotion apexes of the demo take, one row per way of driving the
face (the ``paper``, ``paper-fit`` and ``auto`` mappings through the face board, and ``--direct``),
Workbench at 240×180 each.
``docs/panel.png``: the extension's sidebar panels (``tools/panel_screenshot.py``, a GUI Blender
under Xvfb).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


ROWS = (("paper", "paper", False), ("paper-fit", "paper-fit", False), ("auto", "auto", False),
        ("direct", "paper", True))  # fmt: skip


def emotion_grid(tmp: Path, raw: Path, batch, segments, size=(240, 180)) -> Path:
    """Render the apex (the middle of the hold) of each emotion for every row of :data:`ROWS`
    in one Blender job per row, and tile them with a label column and a header row."""
    import cv2
    import numpy as np

    from facecast.blenderjob import run_job
    from facecast.pipeline import bake_take

    frames = [round((s.apex_start + s.apex_end) / 2 * 30) for s in segments]
    rows = []
    for label, mapping, direct in ROWS:
        take = tmp / f"grid_{mapping}.fctake"
        if not take.exists():
            bake_take(raw, 30.0, mapping, output=take)
        stills = [[f, str(tmp / f"{label}_{i}.png")] for i, f in enumerate(frames)]
        run_job({"take": str(take), "stills": stills, "size": list(size), "direct": direct})
        rows.append((label, [cv2.imread(p) for _, p in stills]))
    w, h = size
    pad, head = 110, 28
    out = np.full((head + h * len(rows), pad + w * len(frames), 3), 255, np.uint8)
    font = cv2.FONT_HERSHEY_SIMPLEX
    for j, seg in enumerate(segments):
        cv2.putText(
            out, seg.emotion, (pad + j * w + 8, 20), font, 0.6, (30, 30, 30), 1, cv2.LINE_AA
        )
    for i, (label, images) in enumerate(rows):
        y = head + i * h
        cv2.putText(out, label, (6, y + h // 2), font, 0.6, (30, 30, 30), 1, cv2.LINE_AA)
        for j, img in enumerate(images):
            out[y : y + h, pad + j * w : pad + (j + 1) * w] = img
    path = ROOT / "docs" / "emotions.png"
    cv2.imwrite(str(path), out, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    return path


def main() -> None:
    from facecast.blenderjob import run_job
    from facecast.demo.performance import six_emotions
    from facecast.pipeline import bake_take
    from facecast.retarget import DEFAULT_MAPPING
    from facecast.takes import Take

    batch, segments = six_emotions()
    seg = next(s for s in segments if s.emotion == "happiness")
    frame = round((seg.apex_start + seg.apex_end) / 2 * 30)
    with tempfile.TemporaryDirectory() as tmp:
        take = Path(tmp) / "demo.fctake"
        Take.from_frames(batch).save(take)
        Take.from_frames(batch).save(take.with_name("raw.fctake"))
        bake_take(take, 30.0, DEFAULT_MAPPING)
        out = ROOT / "docs" / "render-frame.png"
        run_job({"take": str(take), "still": str(out), "still_frame": frame, "size": [640, 480]})
        print(f"{out.relative_to(ROOT)} (frame {frame}, happiness apex)", file=sys.stderr)
        grid = emotion_grid(Path(tmp), take.with_name("raw.fctake"), batch, segments)
        print(f"{grid.relative_to(ROOT)} (six apexes × paper, paper-fit, auto, direct)",
              file=sys.stderr)  # fmt: skip
        shot = ROOT / "tools" / "panel_screenshot.py"
        subprocess.run([sys.executable, str(shot), "--take", str(take)], check=True)


if __name__ == "__main__":
    main()
