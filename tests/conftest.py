"""Shared fixtures: the test data kept in the repository (``tests/data``, provenance and licences
in its ``PROVENANCE.md``), so a user's clone runs every test."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"


@pytest.fixture
def testdata() -> Path:
    """The folder of real recordings and the paper's calibration figures."""
    return DATA


def wait_until_listening(proc, timeout: float = 60.0) -> str:
    """Wait until a ``facecast record`` or ``listen`` started as ``proc`` (stderr piped, text)
    says where it listens (``… on HOST:PORT …``), so a test sends only to a bound socket (a fixed
    sleep is too short on a busy machine). Returns what it read of stderr."""
    read: list[str] = []

    def until_listening() -> None:
        for line in proc.stderr:
            read.append(line)
            if line.startswith(("recording ", "listening to ")):
                return

    reader = threading.Thread(target=until_listening, daemon=True)
    reader.start()
    reader.join(timeout)
    if reader.is_alive() or not read or not read[-1].startswith(("recording ", "listening to ")):
        proc.kill()
        raise AssertionError(f"the receiver never said it was listening: {''.join(read)!r}")
    return "".join(read)
