"""Helpers shared by the benchmark scripts: best-of timing and writing figures into the README."""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The bpy 4.5 wheel's Python (``make blender-env``), which the Blender benchmarks render with.
BLENDER = ROOT / ".venv-blender/bin/python"


def readme_args(doc: str) -> argparse.Namespace:
    """The arguments of a benchmark that takes only ``--write-readme``."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--write-readme", action="store_true")
    return ap.parse_args()


def require_blender() -> None:
    if not BLENDER.exists():
        raise SystemExit("needs the bpy 4.5 wheel (make blender-env)")


def best(fn: Callable[[], object], repeat: int = 3) -> float:
    """The fastest of ``repeat`` runs, in seconds."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def missed(report) -> str:
    """A re-tracking report's misread emotions, ``intended→read``, or ``none``."""
    return ", ".join(f"{a}→{b}" for a, b in report.emotions.items() if a != b) or "none"


def write_readme_block(name: str, lines: list[str]) -> None:
    """Replace the README's ``<!-- bench:NAME -->`` … ``<!-- /bench:NAME -->`` block."""
    readme = ROOT / "README.md"
    new, n = re.subn(
        rf"(<!-- bench:{name} -->\n).*?(<!-- /bench:{name} -->)",
        lambda m: m.group(1) + "\n".join(lines) + "\n" + m.group(2),
        readme.read_text(),
        flags=re.S,
    )
    if n != 1:
        raise SystemExit(f"README.md has no <!-- bench:{name} --> block")
    readme.write_text(new)


def render_take(
    take, video, size: str, *, engine: str = "workbench", direct: bool = False, assets=None
) -> float:
    """``facecast render`` of ``take`` to ``video`` through the bpy 4.5 wheel (``assets``: a
    character data file for this render only); returns the seconds it took, start-up and
    encoding included."""
    env = {**os.environ, "FACECAST_BLENDER_PYTHON": str(BLENDER)}
    if assets is not None:
        env["FACECAST_ASSETS"] = str(assets)
    cmd = [sys.executable, "-m", "facecast", "render", str(take), "-o", str(video),
           "--size", size, "--engine", engine, "-q"] + (["--direct"] if direct else [])  # fmt: skip
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        raise SystemExit(f"render failed: {proc.stderr[-1000:]}")
    return time.perf_counter() - t
