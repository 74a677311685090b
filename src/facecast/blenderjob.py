"""Run a job in Blender without importing ``bpy`` here: ``facecast blend`` and ``facecast render``
hand a JSON job to ``python -m facecast_blender.headless`` under a Python that has the bpy wheel
and the extension (``make blender-env`` sets up ``.venv-blender``; ``$FACECAST_BLENDER_PYTHON``
names another)."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

from facecast.errors import FacecastError

__all__ = ["blender_python", "run_job"]


def blender_python() -> Path:
    """The Python with bpy: ``$FACECAST_BLENDER_PYTHON``, else a ``.venv-blender`` in the current
    folder or next to this package's source checkout."""
    env = os.environ.get("FACECAST_BLENDER_PYTHON")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for base in (Path.cwd(), *here.parents):
        cand = base / ".venv-blender" / "bin" / "python"
        if cand.exists():
            return cand
    raise FacecastError(
        "no Python with Blender's bpy wheel found: run `make blender-env` in the facecast "
        "checkout, or set FACECAST_BLENDER_PYTHON to one that has bpy and facecast_blender"
    )


def run_job(job: dict, timeout: float = 3600) -> dict:
    """Run ``job`` (see ``facecast_blender.headless``); returns its result or raises the job's
    one-line error."""
    python = blender_python()
    try:
        proc = subprocess.run(
            [str(python), "-m", "facecast_blender.headless"],
            input=json.dumps(job), capture_output=True, text=True, timeout=timeout,
        )  # fmt: skip
    except (OSError, subprocess.TimeoutExpired) as e:
        raise FacecastError(f"Blender did not run: {e}", file=str(python)) from e
    lines = [ln for ln in proc.stdout.splitlines() if ln.strip()]
    last = lines[-1] if lines else ""
    if last.startswith("error: "):
        raise FacecastError(last[len("error: ") :])
    if proc.returncode != 0 or not last.startswith("{"):
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        raise FacecastError(f"the Blender job failed: {tail}", file=str(python))
    return json.loads(last)
