"""Blender tests run their scripts under the real bpy wheel in ``.venv-blender`` (``make
blender-env``); they skip cleanly where it is absent."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

from tests.conftest import ROOT

BLENDER_PY = Path(
    os.environ.get("FACECAST_BLENDER_PYTHON", ROOT / ".venv-blender" / "bin" / "python")
)


@pytest.fixture(scope="session")
def blender():
    """Run a script of ``tests/blender`` under bpy with JSON in and out."""
    if not BLENDER_PY.exists():
        pytest.skip("the bpy wheel is not installed (make blender-env)")

    def run(script: str, payload: dict) -> dict:
        proc = subprocess.run(
            [str(BLENDER_PY), str(Path(__file__).with_name(script))],
            input=json.dumps(payload), capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        if proc.returncode != 0:
            raise AssertionError(f"{script} failed:\n{proc.stderr[-3000:]}")
        return json.loads(proc.stdout.strip().splitlines()[-1])

    return run
