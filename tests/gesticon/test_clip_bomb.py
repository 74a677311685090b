"""A clip file that unpacks to far more than it weighs (a zip bomb) is refused before anything is
unpacked: one line, exit 1, and the importing process stays small (issue 13 item 6)."""

import json
import os
import subprocess
import sys
import zipfile

ZEROS = 300 << 20  # bytes the bomb's member unpacks to (it weighs about 0.3 MB)


def _bomb(path):
    info = {"format": "facecast.clip", "version": 1, "name": "bomb", "category": "other"}
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        z.writestr("clip.json", json.dumps(info))
        with z.open("take.fctake", "w", force_zip64=True) as f:
            chunk = bytes(16 << 20)
            for _ in range(ZEROS // len(chunk)):
                f.write(chunk)


def test_a_zip_bomb_clip_is_refused_before_it_is_unpacked(tmp_path):
    bomb = tmp_path / "bomb.fcclip"
    _bomb(bomb)
    assert bomb.stat().st_size < 2 << 20
    proc = subprocess.Popen(
        [sys.executable, "-m", "facecast", "gesticon", "import", str(bomb),
         "--db", str(tmp_path / "g.db")],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    assert os.waitstatus_to_exitcode(status) == 1, err
    assert "unpacks to" in err and "bomb.fcclip" in err and len(err.strip().splitlines()) == 1
    print(f"peak resident {usage.ru_maxrss / 1024:.0f} MiB")
    assert usage.ru_maxrss < 150 * 1024  # KiB: far below the 300 MiB it would unpack to
