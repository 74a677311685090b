"""Atomic writes: a reader sees the old file or the new one, never a half-written one."""

import pytest

from facecast.errors import DataFileError, FacecastError
from facecast.textfiles import replacing, write_atomic


def test_write_atomic_replaces_and_leaves_no_temporary(tmp_path):
    p = tmp_path / "out.txt"
    p.write_text("old")
    assert write_atomic(p, "néw") == p
    assert p.read_bytes() == "néw".encode()
    write_atomic(p, b"\x00\x01")
    assert p.read_bytes() == b"\x00\x01"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["out.txt"]


def test_failure_inside_the_block_keeps_the_old_file(tmp_path):
    p = tmp_path / "out.txt"
    p.write_text("old")
    with pytest.raises(ZeroDivisionError), replacing(p) as tmp:
        tmp.write_text("half")
        raise ZeroDivisionError
    assert p.read_text() == "old"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["out.txt"]


def test_missing_folder_and_write_errors_name_the_file(tmp_path):
    with pytest.raises(DataFileError, match="output folder does not exist") as e:
        write_atomic(tmp_path / "nope" / "x.json", "{}", DataFileError)
    assert "x.json" in str(e.value)
    (tmp_path / "d").mkdir()
    with pytest.raises(FacecastError, match="cannot write"), replacing(tmp_path / "d") as tmp:
        tmp.write_text("a file cannot replace a folder")
    assert (tmp_path / "d").is_dir()
    assert sorted(x.name for x in tmp_path.iterdir()) == ["d"]
