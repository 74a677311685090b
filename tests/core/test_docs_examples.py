"""The README and docs as a user reads them (issue 14 item 6): every ``facecast …`` command they
show names commands and options that exist (checked against the CLI itself, so
``facecast edit TAKE key-insert`` — the wrong order — fails), the shell examples in fenced blocks
run as written where they need no device, and no document points at a file outside the
repository."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys

import pytest
import typer

from facecast.cli.main import app
from tests.conftest import ROOT

DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: names the docs give in the ``facecast …`` form that are not commands: Blender NLA tracks
NOT_COMMANDS = {"facecast capture", "facecast layer NAME"}
OUTSIDE = re.compile(r"\.\./shared|DESIGN\.md|CONVENTIONS\.md|`specs/")


def _examples() -> list[tuple[str, str]]:
    """``(document, command)`` for every ``facecast …`` in a code span or a fenced block."""
    out = []
    for doc in DOCS:
        text = doc.read_text(encoding="utf-8")
        spans = re.findall(r"`(facecast [^`]+)`", text)
        # fenced blocks from their opening to their closing fence (so a ```python block's
        # closing fence never opens one); shell blocks only
        for lang, block in re.findall(r"^```(\w*)\n(.*?)^```", text, flags=re.S | re.M):
            if lang in ("", "sh", "bash"):
                spans += [ln.split("#")[0].strip() for ln in block.splitlines()]
        out += [(doc.name, s) for s in spans if s.startswith("facecast ") and s not in NOT_COMMANDS]
    return out


def _expand(cmd: str) -> list[list[str]]:
    """The command's words with ``{a,b}`` alternatives expanded and ``[...]``, ``|``, ``…`` and
    ``\\|`` (a table's escaped bar) treated as the documentation's notation."""
    cmd = cmd.replace("\\|", "|").replace("…", " ").replace("...", " ")
    m = re.search(r"\{([^{}]+)\}", cmd) or re.match(r"facecast (\w+(?:\|\w+)+) ", cmd)
    if m and " " not in m[1]:
        braces = m[0].startswith("{")
        start, end = m.span() if braces else m.span(1)
        alts = m[1].split("," if braces else "|")
        return [w for alt in alts for w in _expand(cmd[:start] + alt + cmd[end:])]
    try:
        words = shlex.split(
            cmd.replace("[", " ").replace("]", " ").replace("(", " ").replace(")", " ")
        )
    except ValueError:
        words = cmd.split()
    return [words]


def _check(words: list[str]) -> str | None:
    """None when the words name a real command and real options of it, else what is wrong."""
    cmd = typer.main.get_command(app)
    i = 1
    while hasattr(cmd, "commands") and i < len(words) and words[i] in cmd.commands:
        cmd = cmd.commands[words[i]]
        i += 1
    if hasattr(cmd, "commands"):
        if i < len(words) and not words[i].startswith("-"):
            return f"no command {words[i]!r} under {' '.join(words[:i])!r}"
        return None  # a group shown with its options only (facecast --help)
    options = {o for p in cmd.params for o in (*p.opts, *p.secondary_opts)}
    for w in words[i:]:
        for part in w.split("|"):
            opt = part.split("=")[0]
            if opt.startswith("-") and opt not in options and opt not in ("--help", "-"):
                return f"{' '.join(words[:i])!r} has no option {opt!r}"
    return None


EXAMPLES = _examples()


def test_the_docs_show_commands():
    assert len(EXAMPLES) > 60  # the README's command table alone has more


@pytest.mark.parametrize(("doc", "cmd"), EXAMPLES, ids=[f"{d}:{c[:50]}" for d, c in EXAMPLES])
def test_every_documented_command_exists_with_its_options(doc, cmd):
    for words in _expand(cmd):
        problem = _check(words)
        assert problem is None, f"{doc}: `{cmd}`: {problem}"


def test_the_wrong_order_the_issue_found_is_caught():
    assert _check(["facecast", "edit", "TAKE", "key-insert"]) is not None
    assert _check(["facecast", "edit", "key-insert", "TAKE", "--falloff", "3"]) is None
    assert _check(["facecast", "export", "T", "--nope"]) is not None


def test_no_document_points_outside_the_repository():
    found = [
        f"{doc.name}:{n}: {line.strip()}"
        for doc in DOCS
        for n, line in enumerate(doc.read_text(encoding="utf-8").splitlines(), 1)
        if OUTSIDE.search(line)
    ]
    assert found == []
    for doc in DOCS:  # relative links resolve inside the clone
        for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", doc.read_text(encoding="utf-8")):
            assert (doc.parent / target).exists(), f"{doc.name} links to missing {target}"


def test_the_readme_quick_examples_run(tmp_path):
    """The phone walkthrough's offline steps, as written: import a phone take, bake, export."""
    csv = ROOT / "tests" / "data" / "llf_take_alex_rom_3_excerpt60.csv"
    steps = [
        f"facecast take import {csv} -o take.fctake",
        "facecast bake take.fctake",
        "facecast edit key-insert take.fctake --channel PJaw.z --frame 10 --value 0.1 --falloff 4",
        "facecast export take.fctake -o take.glb",
    ]
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "facecast take import MySlate_1_iPhone.csv -o take.fctake" in readme
    assert "facecast bake take.fctake" in readme
    for step in steps:
        r = subprocess.run([sys.executable, "-m", *shlex.split(step)], capture_output=True,
                           text=True, cwd=tmp_path)  # fmt: skip
        if r.returncode != 0 and "MakeHuman data" in r.stderr:
            pytest.skip(r.stderr.strip())
        assert r.returncode == 0, f"{step}: {r.stderr}"
    assert (tmp_path / "take.glb").read_bytes()[:4] == b"glTF"
