"""A clip file that unpacks to far more than it weighs (a zip bomb) is refused before anything is
unpacked: one line, exit 1, and the importing process stays small (issue 13 item 6)."""

import json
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


PEAK = """
import sys
from facecast.cli.main import main
try:
    main(sys.argv[2:])
finally:  # this process's own peak (VmHWM; rusage would include the forking parent's pages)
    peak = [x for x in open("/proc/self/status") if x.startswith("VmHWM:")][0].split()[1]
    open(sys.argv[1], "w").write(peak)
"""


def test_a_zip_bomb_clip_is_refused_before_it_is_unpacked(tmp_path):
    bomb = tmp_path / "bomb.fcclip"
    _bomb(bomb)
    assert bomb.stat().st_size < 2 << 20
    peak = tmp_path / "peak"
    r = subprocess.run(
        [sys.executable, "-c", PEAK, str(peak), "gesticon", "import", str(bomb),
         "--db", str(tmp_path / "g.db")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 1, r.stderr
    assert "unpacks to" in r.stderr and "bomb.fcclip" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    kib = int(peak.read_text())
    print(f"peak resident {kib / 1024:.0f} MiB")
    assert kib < 150 * 1024  # far below the 300 MiB it would unpack to
