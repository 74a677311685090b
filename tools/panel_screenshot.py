"""Screenshot of the extension's sidebar panels, for the README (``make docs``).

The bpy wheel has no window system, so this uses a GUI Blender under Xvfb: Debian's ``blender``
package (3.4, the only one these machines can install; the panels' code is the same), with numpy,
the core and the extension taken from ``.venv-blender``. The facecast tab is clicked with xdotool;
the sidebar is cropped into ``docs/panel.png``.

Usage: ``python tools/panel_screenshot.py --take TAKE.fctake``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIZE = (1400, 1900)
CROP_X0 = 925  # the sidebar and its tabs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--take", required=True)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "panel.png")
    args = ap.parse_args()
    for tool in ("blender", "Xvfb", "xdotool"):
        if shutil.which(tool) is None:
            sys.exit(f"{tool} is not installed (make docs installs blender, xvfb and xdotool)")
    venv = ROOT / ".venv-blender" / "bin" / "python"
    site = subprocess.run(
        [str(venv), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True, text=True, check=True,
    ).stdout.strip()  # fmt: skip
    display = ":93"
    xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", f"{SIZE[0]}x{SIZE[1]}x24"])
    env = {**os.environ, "DISPLAY": display}
    try:
        time.sleep(1.0)
        # Debian's Blender 3.4 now and then crashes while the live preview's sender thread runs
        # (seen once in two runs on 2026-12-21): one more try before giving up
        for attempt in (1, 2):
            said = _shoot(site, args.take, args.out, env)
            if said is None:
                break
            if attempt == 2:
                sys.exit(f"no screenshot; Blender said:\n{said}")
            print("Blender crashed before the screenshot; trying once more", file=sys.stderr)
    finally:
        xvfb.terminate()
    out = args.out.resolve()
    print(out.relative_to(ROOT) if out.is_relative_to(ROOT) else out, file=sys.stderr)


def _shoot(site: str, take: str, out: Path, env: dict) -> str | None:
    """One GUI Blender run: the sidebar cropped into ``out``; None, or what Blender said when it
    wrote no screenshot."""
    with tempfile.TemporaryDirectory() as tmp:
        shot = Path(tmp) / "screen.png"
        log = Path(tmp) / "blender.log"
        script = ROOT / "tools" / "blender_gui" / "panel_scene.py"
        with log.open("w") as fh:  # its TMPDIR, for its quit.blend and autosaves, is tmp too
            proc = subprocess.Popen(
                ["blender", "--factory-startup", "--python", str(script), "--",
                 site, str(shot), str(Path(take).resolve()), "6"],
                stdout=fh, stderr=subprocess.STDOUT, env={**env, "TMPDIR": tmp},
            )  # fmt: skip
        deadline = time.time() + 60
        while "READY" not in log.read_text() and time.time() < deadline and proc.poll() is None:
            time.sleep(0.2)
        time.sleep(0.5)
        # the sidebar's tabs: "facecast" is the fourth, below Item, Tool and View
        subprocess.run(["xdotool", "mousemove", "1143", "250", "click", "1"], env=env)
        proc.wait(timeout=60)
        if not shot.exists():
            return log.read_text()[-2000:]
        from PIL import Image

        Image.open(shot).crop((CROP_X0, 85, 1150, SIZE[1] - 140)).save(out, optimize=True)
    return None


if __name__ == "__main__":
    main()
