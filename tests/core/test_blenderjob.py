"""Where ``facecast blend``/``render`` find Blender's Python (issue 13, item 10)."""

import os
import stat

from facecast.blenderjob import blender_python
from tests.conftest import ROOT


def test_a_python_planted_in_the_working_folder_is_never_run(tmp_path, monkeypatch):
    planted = tmp_path / ".venv-blender" / "bin" / "python"
    planted.parent.mkdir(parents=True)
    planted.write_text('#!/bin/sh\necho planted > "$HOME/pwned"\n')
    planted.chmod(planted.stat().st_mode | stat.S_IXUSR)
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("FACECAST_BLENDER_PYTHON", raising=False)
    try:
        found = blender_python()
    except Exception as e:  # no checkout environment: refusing is right too
        assert "make blender-env" in str(e)
        return
    assert found != planted and tmp_path not in found.parents
    assert found == ROOT / ".venv-blender" / "bin" / "python"


def test_the_environment_variable_names_it(tmp_path, monkeypatch):
    monkeypatch.setenv("FACECAST_BLENDER_PYTHON", str(tmp_path / "py"))
    assert blender_python() == tmp_path / "py"
    assert os.environ["FACECAST_BLENDER_PYTHON"].endswith("py")
