"""Blender tests run their scripts under the real bpy wheels — Blender 4.2 LTS in
``.venv-blender42``, 4.5 LTS in ``.venv-blender`` and 5.0 in ``.venv-blender5`` (``make
blender-env``) — once per version; a
version whose environment is absent is skipped cleanly (the core tests never need bpy)."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

from tests.conftest import ROOT

VERSIONS = {
    "4.2": Path(
        os.environ.get("FACECAST_BLENDER42_PYTHON", ROOT / ".venv-blender42" / "bin" / "python")
    ),
    "4.5": Path(
        os.environ.get("FACECAST_BLENDER_PYTHON", ROOT / ".venv-blender" / "bin" / "python")
    ),
    "5.0": Path(
        os.environ.get("FACECAST_BLENDER5_PYTHON", ROOT / ".venv-blender5" / "bin" / "python")
    ),
}


@pytest.fixture(scope="session", params=list(VERSIONS), ids=[f"blender{v}" for v in VERSIONS])
def blender(request):
    """Run a script of ``tests/blender`` under bpy with JSON in and out."""
    python = VERSIONS[request.param]
    if not python.exists():
        pytest.skip(f"the bpy {request.param} wheel is not installed (make blender-env)")

    def run(script: str, payload: dict, timeout: float = 600, env: dict | None = None) -> dict:
        proc = subprocess.run(
            [str(python), str(Path(__file__).with_name(script))],
            input=json.dumps(payload), capture_output=True, text=True, timeout=timeout,
            env={**os.environ, **(env or {})},
        )  # fmt: skip
        if proc.returncode != 0:
            raise AssertionError(f"{script} failed:\n{proc.stderr[-3000:]}")
        return json.loads(proc.stdout.strip().splitlines()[-1])

    run.version = request.param
    run.python = python
    return run


def require_assets() -> None:
    """Skip cleanly without the CC0 MakeHuman data (``make`` installs it)."""
    from facecast.character import load_assets
    from facecast.character.assets import AssetsMissing

    try:
        load_assets()
    except AssetsMissing as e:  # only the missing data skips; any other failure fails
        pytest.skip(str(e))


def run_code(python, code: str, *args: str) -> dict:
    """Run ``python -c code args`` (a bpy Python) and parse the JSON of its last output line."""
    res = subprocess.run([str(python), "-c", code, *map(str, args)], capture_output=True, text=True)
    if res.returncode != 0 or not res.stdout.strip():
        raise AssertionError(f"the Blender check failed:\n{res.stderr[-3000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def blender_jobs_of(pid: int) -> list[int]:
    """The Blender jobs (``facecast_blender.headless``) whose parent is ``pid``, from Linux's
    /proc (none elsewhere)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            parent = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            cmd = (stat.parent / "cmdline").read_bytes()
        except (OSError, ValueError, IndexError):
            continue
        if parent == pid and b"facecast_blender.headless" in cmd:
            out.append(int(stat.parent.name))
    return out
