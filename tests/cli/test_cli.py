"""The command line through its real entry point, in a subprocess."""

import csv
import json
import subprocess
import sys

import pytest

from facecast import __version__
from facecast.rig import load_rig

LLF_EXCERPT = "llf_take_alex_rom_3_excerpt60.csv"


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "facecast", *map(str, args)], capture_output=True, text=True, cwd=cwd
    )


def test_version_and_help():
    r = run("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"facecast {__version__}"
    r = run("--help")
    assert r.returncode == 0
    for command in ("retarget", "mapping", "demo"):
        assert command in r.stdout


def _commands(group=None, path=()):
    """Every command of the CLI as its word path, walked from the Typer app itself."""
    import typer

    from facecast.cli.main import app

    group = group or typer.main.get_command(app)
    for name, cmd in sorted(group.commands.items()):
        if hasattr(cmd, "commands"):
            yield from _commands(cmd, (*path, name))
        else:
            yield (*path, name)


COMMANDS = list(_commands())


def test_the_walk_finds_every_command():
    assert (
        len(COMMANDS) >= 40
        and ("edit", "key-insert") in COMMANDS
        and ("take", "import") in COMMANDS
    )


@pytest.mark.parametrize("command", COMMANDS, ids=[" ".join(c) for c in COMMANDS])
def test_every_command_has_help(command):
    """Each command (generated from the app, none typed by hand) prints its usage and a
    sentence of help."""
    import typer
    from typer.testing import CliRunner

    from facecast.cli.main import app

    r = CliRunner().invoke(app, [*command, "--help"], terminal_width=100)
    assert r.exit_code == 0 and "Usage" in r.output, r.output
    node = typer.main.get_command(app)
    for word in command:
        node = node.commands[word]
    assert (node.help or "").strip(), f"{' '.join(command)} has no help text"


def test_retarget_generic_csv(tmp_path):
    src = tmp_path / "in.csv"
    src.write_text("time,tracked,EyeBlink_L,JawLeft\n0.0,1,1.0,0\n0.04,0,0.2,1\n0.08,1,0,1\n")
    out = tmp_path / "rig.csv"
    r = run("retarget", src, "-o", out, "--mapping", "paper")  # the paper's arithmetic
    assert r.returncode == 0, r.stderr
    rows = list(csv.reader(out.open()))
    rig = load_rig("mhx-panel")
    assert rows[0] == ["time", "tracked", *rig.channels]
    assert len(rows) == 4
    col = {name: i for i, name in enumerate(rows[0])}
    assert float(rows[1][col["PUpLid_R.z"]]) == pytest.approx(0.178121, abs=1e-6)
    assert (
        rows[2][col["tracked"]] == "0" and rows[2][col["PUpLid_R.z"]] == rows[1][col["PUpLid_R.z"]]
    )
    assert float(rows[3][col["Jaw.rot_z"]]) == pytest.approx(5.0)
    assert float(rows[3][col["time"]]) == pytest.approx(0.08)
    assert "3 frames (faceshift51, 1 untracked)" in r.stderr


def test_retarget_live_link_face_take(testdata, tmp_path):
    out = tmp_path / "rig.csv"
    take = testdata / LLF_EXCERPT
    r = run("retarget", take, "-o", out, "--mapping", "paper", "--rig", "mhx-panel")
    assert r.returncode == 0, r.stderr
    rows = list(csv.reader(out.open()))
    assert len(rows) == 61 and len(rows[0]) == 2 + len(load_rig("mhx-panel").channels)
    assert "livelinkface61" in r.stderr


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        ("time,jawOpen,wiggle\n0,0.1,0\n", "row 1, column 'wiggle': unknown channel column"),
        ("jawOpen\n0.1\n", "row 1: no 'time' column"),
        ("time,jawOpen\n0,0.1\n0.1,oops\n", "row 3, column 'jawOpen': 'oops' is not a number"),
        ("time,jawOpen\n0,NaN\n", "row 2, column 'jawOpen': 'NaN' is not a finite number"),
        ("", "empty file"),
    ],
)
def test_bad_input_is_one_line_and_exit_1(tmp_path, text, expect):
    src = tmp_path / "in.csv"
    src.write_text(text)
    out = tmp_path / "rig.csv"
    r = run("retarget", src, "-o", out)
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"facecast: error: {src}") and expect in lines[0]
    assert "Traceback" not in r.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == [src]  # nothing half-written


def test_missing_input_file(tmp_path):
    r = run("retarget", tmp_path / "nope.csv", "-o", tmp_path / "o.csv")
    assert r.returncode == 1
    assert r.stderr.strip() == f"facecast: error: {tmp_path / 'nope.csv'}: no such file"


@pytest.mark.parametrize(
    ("args", "expect"),
    [
        (
            ["--mapping", "nonesuch"],
            "nonesuch: no such mapping (presets: auto, auto-faceshift, paper, paper-fit)",
        ),
        (["--rig", "nonesuch"], "nonesuch: no such rig (built-in rigs: arkit-board, mhx-panel)"),
    ],
)
def test_bad_mapping_or_rig(tmp_path, args, expect):
    src = tmp_path / "in.csv"
    src.write_text("time,jawOpen\n0,0\n")
    r = run("retarget", src, "-o", tmp_path / "o.csv", *args)
    assert r.returncode == 1 and r.stderr.strip() == f"facecast: error: {expect}"


def test_output_must_be_csv_in_an_existing_folder(tmp_path):
    src = tmp_path / "in.csv"
    src.write_text("time,jawOpen\n0,0\n")
    r = run("retarget", src, "-o", tmp_path / "o.txt")
    assert r.returncode == 1 and "the output must be a .csv file" in r.stderr
    r = run("retarget", src, "-o", tmp_path / "no" / "o.csv")
    assert r.returncode == 1 and "the output folder does not exist" in r.stderr


def test_mapping_show_text_and_json():
    r = run("mapping", "show")
    assert r.returncode == 0
    for text in ("faceshift51", "mhx-panel", "PMouth_R", "log_compression", "mouth_retraction"):
        assert text in r.stdout
    r = run("mapping", "show", "paper", "--json")
    info = json.loads(r.stdout)
    assert info["controls"]["PUpLid_R"]["nonzero"] == 4
    assert info["controls"]["PJaw"]["nonzero"] == 2  # JawOpen, JawChew
    assert [s["step"] for s in info["steps"]][:3] == [
        "input_clamp",
        "hold_untracked",
        "log_compression",
    ]
    off = [s for s in info["steps"] if not s["enabled"]]
    # the paper's doubled brow range (off: the add-on's arithmetic) and the lip hack (no effect)
    assert [s["step"] for s in off] == ["range_gain", "extra_clamp"]


def test_mapping_show_bad_file(tmp_path):
    p = tmp_path / "m.json"
    p.write_text('{"format": "facecast.mapping", "version": 1}')
    r = run("mapping", "show", p)
    assert (
        r.returncode == 1 and r.stderr.strip() == f"facecast: error: {p}, column 'id': is required"
    )


def test_demo_writes_outputs_and_prints_the_emotions(tmp_path):
    # the Blender half (the .blend and the render in one Blender run, the judge) is tested in
    # tests/blender: test_cli_blender.py (app.render_take with blend=) and test_judge.py
    r = run("demo", "--no-blender", "--out", tmp_path / "demo")
    assert r.returncode == 0, r.stderr
    for emotion in ("happiness", "anger", "disgust", "surprise", "fear", "sadness"):
        assert emotion in r.stdout
    rows = list(csv.reader((tmp_path / "demo" / "rig_mhx-panel.csv").open()))
    assert len(rows) > 600
    perf = (tmp_path / "demo" / "performance_arkit52.csv").read_text().splitlines()
    assert perf[0].startswith("time,tracked,browDownLeft")
    assert (tmp_path / "demo" / "take_baked.fctake").exists() and "report" in r.stdout
    assert "no .blend, no renders" in r.stdout and not (tmp_path / "demo" / "take.mp4").exists()
