"""The banned-api rule that keeps bpy out of the core is live (CONVENTIONS rule 1)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT


def test_ruff_rejects_bpy_in_the_core(tmp_path):
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.skip("ruff is not installed")
    bad = ROOT / "src" / "facecast" / "_lint_probe_tmp.py"
    bad.write_text('"""Probe."""\n\nimport bpy\nimport mathutils\n\nprint(bpy, mathutils)\n')
    try:
        run = subprocess.run(
            [ruff, "check", "--no-cache", "--select", "TID251", str(bad)],
            capture_output=True, text=True, cwd=ROOT,
        )  # fmt: skip
    finally:
        bad.unlink()
    assert run.returncode == 1
    assert "`bpy` is banned" in run.stdout and "`mathutils` is banned" in run.stdout
