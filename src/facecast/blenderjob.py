"""Run a job in Blender without importing ``bpy`` here: ``facecast blend`` and ``facecast render``
hand a JSON job to ``python -m facecast_blender.headless`` under a Python that has the bpy wheel
and the extension (``make blender-env`` sets up ``.venv-blender``; ``$FACECAST_BLENDER_PYTHON``
names another)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

from facecast.errors import FacecastError

__all__ = ["blender_python", "exit_with_parent", "run_job"]


def blender_python() -> Path:
    """The Python with bpy: ``$FACECAST_BLENDER_PYTHON``, else the ``.venv-blender`` of the
    checkout this package was installed from. Never one found in the current folder: a folder
    the user merely works in could plant a script there (issue 13)."""
    from facecast import config

    env = config.env("FACECAST_BLENDER_PYTHON")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for base in here.parents:
        cand = base / ".venv-blender" / "bin" / "python"
        if cand.exists():
            return cand
    raise FacecastError(
        "no Python with Blender's bpy wheel found: run `make blender-env` in the facecast "
        "checkout, or set FACECAST_BLENDER_PYTHON to one that has bpy and facecast_blender"
    )


#: The prefix of the progress lines a job prints (``facecast_blender.headless``, ``facecast eval
#: retrack --progress-lines``): ``facecast-progress: DONE TOTAL``, TOTAL 0 when unknown.
PROGRESS = "facecast-progress: "


def progress_line(done: int, total: int | None) -> str:
    """The line a job prints after each frame (:data:`PROGRESS`)."""
    return f"{PROGRESS}{done} {total or 0}"


def read_progress(line: str) -> tuple[int, int | None] | None:
    """``(done, total)`` of a :func:`progress_line` (total None when unknown), else None."""
    if not line.startswith(PROGRESS):
        return None
    done, total = line[len(PROGRESS) :].split()
    return int(done), int(total) or None


def exit_with_parent(parent: int) -> None:
    """End this process when ``parent``, the process that started it, dies: called first in a
    job's own process (the Blender job), so that a batch worker killed mid-render leaves no
    Blender rendering on into frame folders that another worker has since rendered, joined and
    removed. On Linux the kernel kills it (``prctl(PR_SET_PDEATHSIG, SIGKILL)``); elsewhere, or
    if that fails, a thread checks five times a second whether ``parent`` is still its parent.
    A parent already gone ends it at once."""
    watched = True
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            import signal

            libc = ctypes.CDLL(None, use_errno=True)
            watched = libc.prctl(1, int(signal.SIGKILL), 0, 0, 0) != 0  # 1: PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:
        os._exit(1)
    if watched and os.name == "posix":

        def watch() -> None:
            while os.getppid() == parent:
                time.sleep(0.2)
            os._exit(1)

        threading.Thread(target=watch, daemon=True, name="exit-with-parent").start()


def run_job(job: dict, timeout: float = 3600, progress=None) -> dict:
    """Run ``job`` (see ``facecast_blender.headless``); returns its result or raises the job's
    one-line error. ``progress(done, total)`` is called as the job renders each frame."""
    python = blender_python()
    try:
        proc = subprocess.Popen(
            [str(python), "-m", "facecast_blender.headless"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
    except OSError as e:
        raise FacecastError(f"Blender did not run: {e}", file=str(python)) from e
    stderr: list[str] = []
    reader = threading.Thread(target=lambda: stderr.extend(proc.stderr), daemon=True)
    reader.start()
    deadline = time.monotonic() + timeout
    timer = threading.Timer(timeout, proc.kill)
    timer.start()
    out = []
    try:
        proc.stdin.write(json.dumps({**job, "parent": os.getpid()}))
        proc.stdin.close()
        for line in proc.stdout:
            tracked = read_progress(line)
            if tracked is not None:
                if progress is not None:
                    progress(*tracked)
                continue
            out.append(line)
        proc.wait()
    finally:  # interrupted (Ctrl-C) or a failing callback: no Blender is left running
        timer.cancel()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        reader.join(timeout=5)
    if time.monotonic() > deadline and proc.returncode != 0:
        raise FacecastError(f"Blender did not finish within {timeout:g} s", file=str(python))
    lines = [ln.rstrip("\n") for ln in out if ln.strip()]
    last = lines[-1] if lines else ""
    if last.startswith("error: "):
        if last.startswith("error: internal error"):  # a bug: show Blender's traceback too
            import sys

            sys.stderr.write("".join(stderr))
        raise FacecastError(last[len("error: ") :])
    if proc.returncode != 0 or not last.startswith("{"):
        tail = ("".join(stderr).strip().splitlines() or ["no output"])[-1]
        raise FacecastError(f"the Blender job failed: {tail}", file=str(python))
    return json.loads(last)
