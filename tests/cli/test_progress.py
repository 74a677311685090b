"""Issue 14 item 3: long jobs show a progress bar with the time left on a terminal, and nothing
when the output is not a terminal or with ``--quiet``.

The terminal is a real pseudo-terminal (``pty``): ``facecast mapping solve`` (about ten seconds,
one step per ARKit shape) run on it must draw the bar; the same command with its output piped, or
with ``--quiet``, must print only its one-line summary."""

from __future__ import annotations

import io
import os
import pty
import re
import select
import subprocess
import sys

from rich.console import Console

from facecast.cli import progress_bar

ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def test_the_bar_draws_only_on_a_terminal():
    shown = io.StringIO()
    con = Console(file=shown, force_terminal=True, width=100)
    with progress_bar("solving", "shapes", console=con) as update:
        for i in range(1, 6):
            update(i, 5)
    text = ANSI.sub("", shown.getvalue())
    assert "solving" in text and "5/5" in text and "left" in text
    for kwargs in ({"force_terminal": False}, {"force_terminal": True}):
        quiet = io.StringIO()
        con = Console(file=quiet, width=100, **kwargs)
        with progress_bar("x", quiet=kwargs["force_terminal"], console=con) as update:
            update(1, 2)
        assert quiet.getvalue() == ""


def _run_on_pty(args: list[str], cwd) -> str:
    main, child = pty.openpty()
    proc = subprocess.Popen(args, stdin=child, stdout=child, stderr=child, cwd=cwd,
                            env={**os.environ, "COLUMNS": "120", "TERM": "xterm"})  # fmt: skip
    os.close(child)
    out = b""
    while True:
        ready, _, _ = select.select([main], [], [], 1.0)
        if ready:
            try:
                chunk = os.read(main, 65536)
            except OSError:  # the child closed its side
                break
            if not chunk:
                break
            out += chunk
        elif proc.poll() is not None:
            break
    proc.wait(timeout=120)
    os.close(main)
    assert proc.returncode == 0, out.decode(errors="replace")[-2000:]
    return ANSI.sub("", out.decode(errors="replace"))


def test_mapping_solve_shows_progress_on_a_terminal_only(tmp_path):
    # three shapes keep it quick; the bar counts them (the full solve has 50)
    only = ["--only", "jawOpen", "--only", "eyeBlinkLeft", "--only", "mouthSmileLeft"]
    cmd = [sys.executable, "-m", "facecast", "mapping", "solve", *only, "-o"]
    on_tty = _run_on_pty([*cmd, str(tmp_path / "a.json")], tmp_path)
    assert "solving" in on_tty and "/3" in on_tty and "left" in on_tty
    assert "entries ->" in on_tty  # the summary still follows
    piped = subprocess.run([*cmd, str(tmp_path / "b.json")], capture_output=True, text=True)
    assert piped.returncode == 0 and "solving" not in piped.stderr + piped.stdout
    quiet = _run_on_pty([*cmd, str(tmp_path / "c.json"), "--quiet"], tmp_path)
    assert "solving" not in quiet and "entries ->" in quiet
