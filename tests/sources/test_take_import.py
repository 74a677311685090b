"""`facecast take import`: files recorded elsewhere become takes, and a Live Link Face take keeps
its timecode through to its CSV export (issue 14 item 1, first part)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from facecast.formats.gesichter import read_gesichter
from facecast.sources import faceshift as fs
from facecast.sources.livelinkface import decode_packet
from facecast.takes import JournalWriter, load_take
from facecast.takes.journal import frame_dtype

DATA = Path(__file__).resolve().parents[1] / "data"


def cli(*args):
    return subprocess.run([sys.executable, "-m", "facecast", *map(str, args)],
                          capture_output=True, text=True, timeout=120)  # fmt: skip


def imported(src, out, *extra) -> bool:
    r = cli("take", "import", src, "-o", out, *extra)
    assert r.returncode == 0, r.stderr
    return True


def timecodes(csv_path: Path) -> list[str]:
    return [line.split(",", 1)[0] for line in csv_path.read_text().splitlines()[1:] if line]


def test_a_phone_take_csv_keeps_its_timecode_through_import_and_export(tmp_path):
    src = DATA / "llf_take_alex_rom_3_excerpt60.csv"
    r = cli("take", "import", src, "-o", tmp_path / "t.fctake")
    assert r.returncode == 0, r.stderr
    assert "60 frames" in r.stderr and "from timecode 13:13:04:31.652" in r.stderr
    take = load_take(tmp_path / "t.fctake")
    assert take.frames.source["start_timecode"] == "13:13:04:31.652"
    assert take.meta["imported_from"] == {"file": src.name, "format": "livelinkface-csv"}
    assert cli("export", tmp_path / "t.fctake", "-o", tmp_path / "back.csv").returncode == 0
    assert timecodes(tmp_path / "back.csv") == timecodes(src)  # the app's own timecodes


def test_a_30_fps_timecode_is_read_and_written_at_its_rate(tmp_path):
    header = "Timecode,BlendshapeCount,JawOpen\n"
    codes = [f"10:00:{s:02d}:{f:02d}.000" for s in range(2) for f in range(30)]
    rows = "".join(f"{c},1,{i / 60:.4f}\n" for i, c in enumerate(codes))
    (tmp_path / "tc.csv").write_text(header + rows)
    r = cli("take", "import", tmp_path / "tc.csv", "--fps", 30, "-o", tmp_path / "t.fctake")
    assert r.returncode == 0, r.stderr
    take = load_take(tmp_path / "t.fctake")
    np.testing.assert_allclose(take.frames.time, np.arange(60) / 30)
    assert cli("export", tmp_path / "t.fctake", "-o", tmp_path / "back.csv").returncode == 0
    assert timecodes(tmp_path / "back.csv") == codes


def test_gesichter_fsb_frame_csv_and_journal_become_takes(tmp_path):
    # .gesichter: the frames are the recording's datagrams
    packets = read_gesichter(DATA / "llv_dao.gesichter")
    assert (
        cli("take", "import", DATA / "llv_dao.gesichter", "-o", tmp_path / "g.fctake").returncode
        == 0
    )
    g = load_take(tmp_path / "g.fctake")
    frames = sorted((decode_packet(p) for p in packets), key=lambda p: p.seconds)
    assert len(g) == len(packets)
    np.testing.assert_allclose(g.frames.weights[0, : len(frames[0].values)], frames[0].values)
    # .fsb: the coefficients sent
    coeffs = np.linspace(0, 1, 20)
    body = fs.encode_names(["JawOpen"]) + b"".join(
        fs.encode_tracking_state(i * 40.0, True, (0, 0, 0, 1), (0, 0, 0), [c], (0, 0, 0, 0))
        for i, c in enumerate(coeffs)
    )
    (tmp_path / "c.fsb").write_bytes(body)
    assert imported(tmp_path / "c.fsb", tmp_path / "f.fctake")
    f = load_take(tmp_path / "f.fctake")
    jaw = f.frames.schema.index["JawOpen"]
    np.testing.assert_allclose(f.frames.weights[:, jaw], coeffs, atol=1e-6)
    np.testing.assert_allclose(f.frames.time, np.arange(20) * 0.04)
    # generic frame CSV: its numbers
    (tmp_path / "x.csv").write_text(
        "time,jawOpen\n" + "".join(f"{i / 10},{i / 20}\n" for i in range(10))
    )
    assert imported(tmp_path / "x.csv", tmp_path / "x.fctake")
    x = load_take(tmp_path / "x.fctake")
    np.testing.assert_allclose(x.frames.weights[:, x.frames.schema.index["jawOpen"]],
                               np.arange(10) / 20)  # fmt: skip
    # an interrupted recording's journal
    rec = np.zeros(5, frame_dtype(52))
    rec["source_time"] = rec["receive_time"] = np.arange(5) / 30
    rec["head_rotation"][:, 0] = 1
    with JournalWriter(tmp_path / "r.journal", "arkit52", {"source": {"protocol": "x"}}) as j:
        j.append(rec)
    assert imported(tmp_path / "r.journal", tmp_path / "r.fctake")
    assert len(load_take(tmp_path / "r.fctake")) == 5


@pytest.mark.parametrize(
    ("args", "expect"),
    [
        (["take", "import", "{data}/llv_dao.gesichter", "-o", "{tmp}/t.take"], "in .fctake"),
        (["take", "import", "{tmp}/nope.csv", "-o", "{tmp}/t.fctake"], "no such file"),
        (["take", "import", "{data}/llf_take_alex_rom_3_excerpt60.csv", "--fps", "0",
          "-o", "{tmp}/t.fctake"], "--fps must be a positive number"),
    ],
)  # fmt: skip
def test_import_errors_are_one_line_and_write_nothing(tmp_path, args, expect):
    r = cli(*(a.format(data=DATA, tmp=tmp_path) for a in args))
    assert r.returncode == 1 and expect in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_an_existing_take_is_not_replaced_without_force(tmp_path):
    out = tmp_path / "t.fctake"
    out.write_bytes(b"keep me")
    r = cli("take", "import", DATA / "llv_dao.gesichter", "-o", out)
    assert r.returncode == 1 and "--force" in r.stderr and out.read_bytes() == b"keep me"
    assert imported(DATA / "llv_dao.gesichter", out, "--force")
    assert len(load_take(out)) > 0


def test_bake_and_export_read_a_phone_file_directly_and_never_write_over_it(tmp_path):
    src = tmp_path / "tc.csv"
    src.write_bytes((DATA / "llf_take_alex_rom_3_excerpt60.csv").read_bytes())
    before = src.read_bytes()
    r = cli("bake", src)
    assert r.returncode == 0, r.stderr
    assert str(tmp_path / "tc.fctake") in r.stderr and src.read_bytes() == before
    baked = load_take(tmp_path / "tc.fctake")
    assert baked.curves is not None and len(baked) == 60
    assert baked.frames.source["start_timecode"] == "13:13:04:31.652"
    again = cli("bake", src)  # the take beside it is not replaced by surprise
    assert again.returncode == 1 and "give -o" in again.stderr
    assert cli("export", src, "-o", tmp_path / "raw.csv", "--raw").returncode == 0
    assert len((tmp_path / "raw.csv").read_text().splitlines()) == 61
