"""A generated matrix of corrupt files through every command that reads a file: each ends with exit
0 or with one line naming the file and exit 1, never an internal error (exit 2), and a failed
command leaves its input unchanged and writes no output (issue 13)."""

from __future__ import annotations

import io
import json
import shutil
import struct
import zipfile
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest

from facecast.cli.main import main

DATA = Path(__file__).resolve().parents[1] / "data"
PRESETS = Path(__file__).resolve().parents[2] / "src" / "facecast" / "retarget" / "presets"
RIGS = Path(__file__).resolve().parents[2] / "src" / "facecast" / "rig" / "data"


def run(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with redirect_stderr(err), redirect_stdout(io.StringIO()):
        try:
            main([str(a) for a in argv])
            code = 0
        except SystemExit as e:
            code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    return code, err.getvalue()


# ---------------------------------------------------------------- valid seeds


@pytest.fixture(scope="module")
def seeds(tmp_path_factory) -> dict[str, Path]:
    from facecast.frames import FrameBatch
    from facecast.gesticon import Gesticon
    from facecast.pipeline import bake_take
    from facecast.sources import faceshift as fs
    from facecast.takes import Take, load_take

    d = tmp_path_factory.mktemp("seeds")
    n = 40
    w = np.zeros((n, 61), np.float32)
    w[:, 17] = np.linspace(0, 0.8, n)  # JawOpen
    w[:, 0] = np.abs(np.sin(np.arange(n) / 5))
    raw = Take.from_frames(FrameBatch(time=np.arange(n) / 30, weights=w, schema="livelinkface61"))
    raw.save(d / "raw.fctake")
    shutil.copy(d / "raw.fctake", d / "baked.fctake")
    bake_take(d / "baked.fctake", fps=30)
    g = Gesticon(d / "lib.db", create=True)
    clip = g.add(load_take(d / "baked.fctake"), name="jaw", category="gesture")
    g.export_clip(clip, d / "clip.fcclip")
    cols = ["jawOpen", "eyeBlinkLeft", "mouthSmileLeft"]
    rows = [f"{i / 30:.4f},{i / n:.3f},0.1,0.2" for i in range(n)]
    (d / "frames.csv").write_text("time," + ",".join(cols) + "\n" + "\n".join(rows) + "\n")
    shutil.copy(DATA / "llf_take_alex_rom_3_excerpt60.csv", d / "llf.csv")
    shutil.copy(DATA / "llv_debug-jawopen.gesichter", d / "take.gesichter")
    names = fs.encode_names(["EyeBlink_L", "JawOpen"])
    states = b"".join(
        fs.encode_tracking_state(i * 33.3, True, (0, 0, 0, 1), (0, 0, 0), [0.1, i / n],
                                 (0, 0, 0, 0))
        for i in range(n)
    )  # fmt: skip
    (d / "take.fsb").write_bytes(names + states)
    shutil.copy(PRESETS / "paper-fit.json", d / "mapping.json")
    shutil.copy(RIGS / "mhx-panel.json", d / "rig.json")
    assert run(["eval", "design", "-o", d / "design.json"])[0] == 0
    code, err = run(["eval", "simulate", "-d", d / "design.json", "-o", d / "responses.csv",
                     "--respondents", "6"])  # fmt: skip
    assert code == 0, err
    code, err = run(["eval", "import", d / "responses.csv", "-d", d / "design.json",
                     "-o", d / "study.json"])  # fmt: skip
    assert code == 0, err
    (d / "table.csv").write_text("0.5,0.2\n0.1,0.7\n")
    from facecast.takes.journal import JournalWriter, frame_dtype

    rec = np.zeros(n, frame_dtype(61))
    rec["source_time"] = rec["receive_time"] = np.arange(n) / 30
    rec["weights"] = w
    rec["head_rotation"][:, 0] = 1.0
    with JournalWriter(d / "take.journal", "livelinkface61", {"source": {"protocol": "x"}}) as j:
        j.append(rec)
    return {p.name: p for p in d.iterdir()}


# ---------------------------------------------------------------- mutations


def byte_mutations(data: bytes, seed: int) -> list[tuple[str, bytes]]:
    """Truncations, bit flips, garbage, doubling, emptiness: what a disk or a copy does."""
    rng = np.random.default_rng(seed)
    out = [("empty", b""), ("doubled", data + data), ("garbage", rng.bytes(len(data)))]
    for frac in (0.02, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99):
        out.append((f"cut{frac}", data[: int(len(data) * frac)]))
    for k in range(8):
        b = bytearray(data)
        for i in rng.integers(0, len(b), int(rng.integers(1, 6))):
            b[i] ^= 1 << int(rng.integers(0, 8))
        out.append((f"flip{k}", bytes(b)))
    return out


def _npy_header(shape, descr="<f4") -> bytes:
    h = repr({"descr": descr, "fortran_order": False, "shape": shape}).encode()
    h += b" " * (-(len(h) + 11) % 64) + b"\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(h)) + h


def zip_mutations(data: bytes, json_member: str) -> list[tuple[str, bytes]]:
    """Structured damage inside a take or clip archive: its JSON and its arrays."""
    src = zipfile.ZipFile(io.BytesIO(data))
    header = json.loads(src.read(json_member))
    members = src.namelist()

    def rebuilt(replace: dict[str, bytes | None], raw: dict[str, bytes] | None = None) -> bytes:
        out = io.BytesIO()
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
            for m in members:
                if m in replace:
                    if replace[m] is not None:
                        z.writestr(m, replace[m])
                else:
                    z.writestr(m, src.read(m))
            for m, b in (raw or {}).items():
                z.writestr(m, b)
        return out.getvalue()

    def with_header(**changes) -> bytes:
        h = dict(header)
        for k, v in changes.items():
            if v is _DROP:
                h.pop(k, None)
            else:
                h[k] = v
        return rebuilt({json_member: json.dumps(h).encode()})

    out = [
        ("json-list", rebuilt({json_member: b"[1, 2, 3]"})),
        ("json-null", rebuilt({json_member: b"null"})),
        ("json-bad", rebuilt({json_member: b"{not json"})),
        ("json-deep", rebuilt({json_member: b"[" * 100_000 + b"]" * 100_000})),
        ("json-latin1", rebuilt({json_member: '{"x": "\xe9"}'.encode("latin-1")})),
        ("json-missing", rebuilt({json_member: None})),
    ]
    for key in header:
        for label, value in (("drop", _DROP), ("str", "abc"), ("num", 5), ("list", [1]),
                             ("nan", float("nan")), ("dict", {"a": 1})):  # fmt: skip
            out.append((f"{key}-{label}", with_header(**{key: value})))
    if "curves" in header and isinstance(header["curves"], dict):
        for fps in ("abc", 0, -30, float("inf"), float("nan"), 1e308, None, [30]):
            c = {**header["curves"], "fps": fps}
            out.append((f"curves-fps-{fps}", with_header(curves=c)))
        out.append(("curves-channels-str", with_header(curves={**header["curves"],
                                                               "channels": "abc"})))  # fmt: skip
    npys = [m for m in members if m.endswith(".npy")]
    for m in npys[:4] + npys[-2:]:
        tag = m.replace("/", "_")
        out += [
            (f"{tag}-huge", rebuilt({m: _npy_header((2**40, 61)) + b"\x00" * 64})),
            (f"{tag}-negative", rebuilt({m: _npy_header((-1, 61))})),
            (f"{tag}-object", rebuilt({m: _npy_header((2,), "|O") + b"\x00" * 16})),
            (f"{tag}-shape", rebuilt({m: _npy_header((3, 7)) + b"\x00" * 84})),
            (f"{tag}-nan", rebuilt({m: _nan_like(src.read(m))})),
            (f"{tag}-notnpy", rebuilt({m: b"hello"})),
            (f"{tag}-missing", rebuilt({m: None})),
            (f"{tag}-short", rebuilt({m: src.read(m)[:-8]})),
        ]
    # the compressed bytes of one member damaged, its CRC and sizes left as they were
    raw = bytearray(data)
    info = max(src.infolist(), key=lambda i: i.compress_size)
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    for k in range(3):
        b = bytearray(raw)
        b[start + 2 + k : start + 6 + k] = b"\xff\x00\xff\x00"
        out.append((f"deflate{k}", bytes(b)))
    # a member declaring a size far beyond what it holds (a zip that lies)
    lie = bytearray(data)
    off = info.header_offset
    lie[off + 22 : off + 26] = struct.pack("<I", 0xFFFFFFF0)
    out.append(("declared-size", bytes(lie)))
    return out


_DROP = object()


def _nan_like(npy: bytes) -> bytes:
    try:
        a = np.load(io.BytesIO(npy), allow_pickle=False)
    except ValueError:
        return npy
    if a.dtype.kind == "f" and a.size:
        a = a.copy()
        a.flat[0] = np.nan
    buf = io.BytesIO()
    np.save(buf, a, allow_pickle=False)
    return buf.getvalue()


def text_mutations(data: bytes, seed: int) -> list[tuple[str, bytes]]:
    """Damage to a text file: cells, encodings, lines."""
    text = data.decode("utf-8", "replace")
    lines = text.splitlines()
    out = byte_mutations(data, seed)
    out += [
        ("latin1", text.replace(",", ",\xe9", 1).encode("latin-1", "replace")),
        ("nul", data[: len(data) // 2] + b"\x00" + data[len(data) // 2 :]),
        ("header-only", (lines[0] + "\n").encode()),
        (
            "cell-abc",
            "\n".join(
                [lines[0], *(line.replace(",", ",abc,", 1) for line in lines[1:3]), *lines[3:]]
            ).encode(),
        ),
        (
            "cell-nan",
            "\n".join(
                [lines[0], *(line.replace(",", ",nan,", 1) for line in lines[1:3]), *lines[3:]]
            ).encode(),
        ),
        (
            "cell-inf",
            "\n".join([lines[0], "inf," + lines[1].split(",", 1)[-1], *lines[2:]]).encode(),
        ),
        ("long-line", (lines[0] + "\n" + "1," * 200_000 + "\n").encode()),
        ("bom", b"\xef\xbb\xbf" + data),
        ("crlf", data.replace(b"\n", b"\r\n")),
        (
            "short-rows",
            "\n".join([lines[0], *(line[: len(line) // 2] for line in lines[1:])]).encode(),
        ),
    ]
    return out


def json_mutations(data: bytes, seed: int) -> list[tuple[str, bytes]]:
    doc = json.loads(data)
    out = byte_mutations(data, seed)[:10]
    out += [("list", b"[]"), ("null", b"null"), ("deep", b"[" * 100_000 + b"]" * 100_000),
            ("number", b"5")]  # fmt: skip
    if isinstance(doc, dict):
        for key in list(doc)[:12]:
            for label, value in (("drop", _DROP), ("str", "abc"), ("num", 5), ("nan", "NaN"),
                                 ("list", [1]), ("null", None)):  # fmt: skip
                d = dict(doc)
                if value is _DROP:
                    d.pop(key)
                else:
                    d[key] = value
                out.append((f"{key}-{label}", json.dumps(d).replace('"NaN"', "NaN").encode()))
    return out


# ---------------------------------------------------------------- commands per kind


def take_commands(t: Path, o: Path) -> list[list]:
    return [
        ["bake", t, "-o", o / "b.fctake"],
        ["simplify", t, "--max-error", "0.01", "-o", o / "s.fctake"],
        # one writer of each kind: the Live Link Face CSV and BVH writers read the take as the
        # JSON one does (their output is tested on good takes in tests/anim/test_exports.py)
        ["export", t, "-o", o / "x.json"],
        ["export", t, "-o", o / "r.csv", "--raw"],
        ["export", t, "-o", o / "s.csv", "--sampled"],
        ["edit", "key-insert", t, "--channel", "PJaw.z", "--frame", "3", "--value", "0.1",
         "-o", o / "e.fctake"],
        ["edit", "undo", t],
        ["gesticon", "add", t, "--name", "x", "--db", o / "g.db"],
        ["send", t, "--protocol", "vmc", "--rate", "max", "--port", "9"],
    ]  # fmt: skip


def frames_commands(f: Path, o: Path) -> list[list]:
    return [
        ["retarget", f, "-o", o / "r.csv"],
        ["send", f, "--protocol", "livelinkface", "--rate", "max", "--port", "9"],
    ]


KINDS = {
    # seed file: (mutations, commands)
    "raw.fctake": ("zip", take_commands),
    "baked.fctake": ("zip", take_commands),
    "take.journal": ("bytes", lambda p, o: take_commands(p, o)[:5]),
    "frames.csv": ("text", frames_commands),
    "llf.csv": ("text", frames_commands),
    "take.gesichter": ("bytes", lambda p, o: frames_commands(p, o)[1:]),
    "take.fsb": ("bytes", lambda p, o: frames_commands(p, o)[1:]),
    "clip.fcclip": ("clip", lambda p, o: [["gesticon", "import", p, "--db", o / "g.db"]]),
    "mapping.json": ("json", lambda p, o: [["mapping", "show", p]]),
    "rig.json": (
        "json",
        lambda p, o: [
            ["mapping", "show", "paper-fit"],
            ["retarget", o / "frames.csv", "-o", o / "r.csv", "--rig", p],
        ],
    ),
    "design.json": (
        "json",
        lambda p, o: [["eval", "import", o / "responses.csv", "-d", p, "-o", o / "s.json"]],
    ),
    "responses.csv": (
        "text",
        lambda p, o: [["eval", "import", p, "-d", o / "design.json", "-o", o / "s.json"]],
    ),
    "study.json": (
        "json",
        lambda p, o: [["eval", "tables", p], ["eval", "report", p, "-o", o / "r.html"]],
    ),
    "table.csv": ("text", lambda p, o: [["eval", "jaccard", p, o / "table.csv"]]),
}


def mutations(kind: str, data: bytes, seed: int) -> list[tuple[str, bytes]]:
    if kind == "zip":
        return byte_mutations(data, seed) + zip_mutations(data, "take.json")
    if kind == "clip":
        return byte_mutations(data, seed) + zip_mutations(data, "clip.json")
    if kind == "text":
        return text_mutations(data, seed)
    if kind == "json":
        return json_mutations(data, seed)
    return byte_mutations(data, seed)


def _check_case(seeds, tmp_path, name, label, bad: bytes, argv_for) -> str | None:
    """Run every command on one corrupt file; a description of what went wrong, or None."""
    work = tmp_path / label.replace("/", "_")[:60]
    work.mkdir()
    for s in ("frames.csv", "responses.csv", "design.json", "table.csv"):
        shutil.copy(seeds[s], work / s)
    target = work / f"bad{Path(name).suffix}"
    problems = []
    for argv in argv_for(target, work):
        target.write_bytes(bad)
        before = {p.name for p in work.iterdir()}
        code, err = run(argv)
        lines = err.strip().splitlines()
        where = f"{name}/{label}: facecast {' '.join(str(a) for a in argv[:2])}"
        if code not in (0, 1) or "internal error" in err or "Traceback" in err:
            problems.append(f"{where}: exit {code}: {err.strip()[-300:]}")
        elif code == 1:
            if len(lines) != 1 or not lines[0].startswith("facecast: error:"):
                problems.append(f"{where}: not one line: {err!r}")
            if target.read_bytes() != bad:
                problems.append(f"{where}: the input was changed by a failed command")
            new = {p.name for p in work.iterdir() if not p.name.startswith("g.db")} - before
            if new:
                problems.append(f"{where}: a failed command left {sorted(new)}")
    return "\n".join(problems) or None


CASES = [(name, kind) for name, (kind, _) in KINDS.items()]


@pytest.mark.parametrize(("name", "kind"), CASES)
def test_corrupt_files_never_cause_an_internal_error(seeds, tmp_path, name, kind):
    data = seeds[name].read_bytes()
    argv_for = KINDS[name][1]
    problems, runs = [], 0
    for i, (label, bad) in enumerate(mutations(kind, data, seed=len(name))):
        p = _check_case(seeds, tmp_path, name, f"{i:03d}-{label}", bad, argv_for)
        runs += len(argv_for(Path("x"), Path(".")))
        if p:
            problems.append(p)
    assert not problems, f"{len(problems)} of the cases failed:\n" + "\n".join(problems)
    assert runs >= 10


def test_the_matrix_has_at_least_500_cases(seeds):
    total = sum(
        len(mutations(kind, seeds[name].read_bytes(), len(name))) * len(cmd(Path("x"), Path(".")))
        for name, (kind, cmd) in KINDS.items()
    )
    print(f"corrupt-file matrix: {total} cases")
    assert total >= 500, total


BAD_ARGUMENTS = [
    (["bake", "{raw}", "--fps", "inf", "-o", "{o}/b.fctake"], "--fps"),
    (["bake", "{raw}", "--fps", "0", "-o", "{o}/b.fctake"], "fps"),
    (["bake", "{raw}", "--fps", "nan", "-o", "{o}/b.fctake"], "fps"),
    (["bake", "{raw}", "--fps", "1e9", "-o", "{o}/b.fctake"], "at most 1000"),
    (["export", "{baked}", "--sampled", "--fps", "nan", "-o", "{o}/s.csv"], "fps"),
    (["export", "{baked}", "--sampled", "--fps", "-5", "-o", "{o}/s.csv"], "fps"),
    (["simplify", "{baked}", "--max-error", "nan", "-o", "{o}/s.fctake"], "max-error"),
    (["simplify", "{baked}", "--max-error", "-1", "-o", "{o}/s.fctake"], "max-error"),
    (["edit", "key-insert", "{baked}", "--channel", "PJaw.z", "--frame", "3", "--value", "nan",
      "-o", "{o}/e.fctake"], "value"),
    (["edit", "key-insert", "{baked}", "--channel", "PJaw.z", "--frame", "inf", "--value", "0.1",
      "-o", "{o}/e.fctake"], "frame"),
    (["edit", "pose", "{baked}", "--frame", "3", "--set", "PJaw.z=inf", "-o", "{o}/e.fctake"],
     "value"),
    (["edit", "pose", "{baked}", "--frame", "nan", "--set", "PJaw.z=0.1", "-o", "{o}/e.fctake"],
     "frame"),
    (["edit", "pose", "{baked}", "--frame", "3", "--set", "PJaw.z=abc", "-o", "{o}/e.fctake"],
     "CHANNEL=VALUE"),
    (["send", "{raw}", "--protocol", "vmc", "--speed", "nan", "--port", "9"], "speed"),
    (["send", "{raw}", "--protocol", "vmc", "--speed", "0", "--port", "9"], "speed"),
    (["send", "{raw}", "--protocol", "vmc", "--port", "70000"], "port"),
]  # fmt: skip


@pytest.mark.parametrize(("argv", "field"), BAD_ARGUMENTS)
def test_non_finite_and_out_of_range_arguments_are_one_line_errors(seeds, tmp_path, argv, field):
    args = [a.format(raw=seeds["raw.fctake"], baked=seeds["baked.fctake"], o=tmp_path)
            for a in argv]  # fmt: skip
    before = seeds["baked.fctake"].read_bytes()
    code, err = run(args)
    assert code == 1, err
    assert len(err.strip().splitlines()) == 1 and field in err, err
    assert list(tmp_path.iterdir()) == [] and seeds["baked.fctake"].read_bytes() == before


def test_a_report_with_no_respondents_is_a_one_line_error(seeds, tmp_path):
    study = json.loads(seeds["study.json"].read_text())
    key = next(k for k in ("respondents", "responses") if k in study)
    study[key] = [] if isinstance(study[key], list) else {}
    (tmp_path / "empty.json").write_text(json.dumps(study))
    for argv in (["eval", "report", tmp_path / "empty.json", "-o", tmp_path / "r.html"],
                 ["eval", "tables", tmp_path / "empty.json"]):  # fmt: skip
        code, err = run(argv)
        assert code == 1 and "respondent" in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "r.html").exists()
