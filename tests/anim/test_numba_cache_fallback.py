"""Where neither the package folder nor the home folder is writable, the compiled simplify engine
caches in a temporary folder instead of failing at import (issue 13 item 11; with no temporary
folder either, the NumPy engine is used)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import facecast

pytest.importorskip("numba")

PROBE = """
import os, sys
import numpy as np
from facecast.anim import simplify as s
x = np.arange(200); y = np.sin(x / 30)[:, None]
r = s.simplify_samples(x, y, ["a"], 0.01)
print(s.have_compiled_engine(), os.environ.get("NUMBA_CACHE_DIR", ""), s.__file__)
"""


@pytest.fixture
def read_only_install(tmp_path):
    """A copy of the package whose folders no one may write to, root included (chattr +i)."""
    root = tmp_path / "site"
    shutil.copytree(Path(facecast.__file__).parent, root / "facecast",
                    ignore=shutil.ignore_patterns("*.nbi", "*.nbc"))  # fmt: skip
    folders = [root / "facecast" / "anim", root / "facecast" / "anim" / "__pycache__"]
    folders[1].mkdir(exist_ok=True)
    if subprocess.run(["chattr", "+i", *map(str, folders)], capture_output=True).returncode:
        pytest.skip("chattr +i is not permitted here: a read-only folder cannot be made")
    try:
        yield root
    finally:
        subprocess.run(["chattr", "-i", *map(str, folders)], check=True)


def test_no_writable_cache_folder_still_simplifies_compiled(read_only_install, tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "HOME": "/proc/no-home", "PYTHONPATH": str(read_only_install),
           "TMPDIR": str(tmp)}  # fmt: skip
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop("XDG_CACHE_HOME", None)
    r = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True,
                       cwd=tmp_path, timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    compiled, cache, where = r.stdout.split()
    assert where.startswith(str(read_only_install))  # the read-only copy was the one imported
    assert compiled == "True" and Path(cache).parent == tmp and "facecast-numba-" in cache
    assert not any(tmp.iterdir())  # the cache was removed when the process exited
