"""Render the README's pictures headless through the bpy wheel (``make docs``).

``docs/render-frame.png``: the character with its face board driven by the demo take (paper
mapping), at the apex of happiness, Workbench, 640×480, through the bpy wheel.
``docs/panel.png``: the extension's sidebar panels (``tools/panel_screenshot.py``, a GUI Blender
under Xvfb).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    from facecast.anim.ops import bake_take
    from facecast.blenderjob import run_job
    from facecast.demo.performance import six_emotions
    from facecast.takes import Take

    batch, segments = six_emotions()
    seg = next(s for s in segments if s.emotion == "happiness")
    frame = round((seg.apex_start + seg.apex_end) / 2 * 30)
    with tempfile.TemporaryDirectory() as tmp:
        take = Path(tmp) / "demo.fctake"
        Take.from_frames(batch).save(take)
        bake_take(take, 30.0, "paper")
        out = ROOT / "docs" / "render-frame.png"
        run_job({"take": str(take), "still": str(out), "still_frame": frame, "size": [640, 480]})
        print(f"{out.relative_to(ROOT)} (frame {frame}, happiness apex)", file=sys.stderr)
        shot = ROOT / "tools" / "panel_screenshot.py"
        subprocess.run([sys.executable, str(shot), "--take", str(take)], check=True)


if __name__ == "__main__":
    main()
