"""Where ``facecast blend``/``render`` find Blender's Python (issue 13, item 10)."""

import os
import signal
import stat
import subprocess
import sys
import time

import pytest

from facecast.blenderjob import blender_python
from tests.conftest import ROOT, running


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


CHILD = """
import os, sys, time
from facecast.blenderjob import exit_with_parent
exit_with_parent(int(sys.argv[1]))
print(os.getpid(), flush=True)
time.sleep(60)
"""
PARENT = """
import subprocess, sys, time
child = subprocess.Popen([sys.executable, "-c", sys.argv[1], str(__import__("os").getpid())],
                         stdout=subprocess.PIPE, text=True)
print(child.stdout.readline().strip(), flush=True)
time.sleep(60)
"""


@pytest.mark.skipif(os.name != "posix", reason="POSIX process groups and signals")
def test_a_job_ends_when_the_process_that_started_it_is_killed(tmp_path):
    """A batch worker killed mid-render (SIGKILL: no cleanup of its own) took its Blender job
    with it only if the job ends itself: the child of a killed parent is gone within seconds,
    where one that does not call ``exit_with_parent`` lives on (the control). Both ways: the
    kernel's parent-death signal (Linux) and the watching thread (other systems)."""
    watched = CHILD.replace("exit_with_parent(", "sys.platform = 'darwin'; exit_with_parent(")
    for ends, code in (
        (True, CHILD),
        (True, watched),
        (False, CHILD.replace("exit_with_parent(int(sys.argv[1]))", "")),
    ):
        parent = subprocess.Popen([sys.executable, "-c", PARENT, code], stdout=subprocess.PIPE,
                                  text=True, start_new_session=True)  # fmt: skip
        try:
            child = int(parent.stdout.readline())
            assert running(child)
            parent.kill()
            parent.wait()
            deadline = time.monotonic() + 5
            while running(child) and time.monotonic() < deadline:
                time.sleep(0.05)
            assert running(child) is not ends
        finally:
            try:  # whatever of the session is left (the job, if it lived on)
                os.killpg(parent.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def test_a_job_whose_parent_is_already_gone_ends_at_once():
    """The parent may die before the job has read its job: a parent pid that is not this
    process's parent ends it with exit code 1 before anything else runs."""
    code = "from facecast.blenderjob import exit_with_parent; exit_with_parent(1); print('ran')"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)  # fmt: skip
    assert proc.returncode == 1 and "ran" not in proc.stdout
