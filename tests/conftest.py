"""Shared fixtures: the test data kept in the repository (``tests/data``, provenance and licences
in its ``PROVENANCE.md``), so a user's clone runs every test."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"


@pytest.fixture
def testdata() -> Path:
    """The folder of real recordings and the paper's calibration figures."""
    return DATA


def running(pid: int) -> bool:
    """Whether ``pid`` is a live process: not gone, and (where /proc says) not a zombie, which
    has died and waits only for its parent's ``wait``."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return True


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


#: The test files that take longest (a minute or more of one worker each, measured with
#: ``--durations``), longest first. Under ``make test`` (pytest-xdist, ``--dist loadgroup``) the
#: workers take work in collection order, so these start first and the short tests fill the
#: other worker around them, instead of one long group running alone at the end.
LONG_FIRST = (
    "tests/blender/test_judge.py",
    "tests/transport/test_soak.py",
    "tests/batch/test_batch.py",
    "tests/blender/test_cli_blender.py",
    "tests/character/test_error_and_solve.py",
    "tests/blender/test_operators.py",
    "tests/blender/test_phone_to_interchange.py",
)


def pytest_collection_modifyitems(session, config, items) -> None:
    rank = {path: i for i, path in enumerate(LONG_FIRST)}

    def key(item) -> int:
        path = Path(str(item.path)).resolve().relative_to(ROOT).as_posix()
        return rank.get(path, len(LONG_FIRST))

    items.sort(key=key)  # stable: the order inside each file and among the rest is kept
