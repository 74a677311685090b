"""Issue 16 item 5: a failure caused by the user's input or environment is a FacecastError (the
CLI turns it into one line and exit code 1; the extension reports it), never a bare ValueError
or RuntimeError. The test reads every ``raise`` in the package (its syntax tree) and allows a
builtin exception only where the function's own callers convert it, listed here with why."""

from __future__ import annotations

import ast

from tests.conftest import ROOT

SRC = ROOT / "src" / "facecast"
BUILTIN = {"ValueError", "RuntimeError", "TypeError", "KeyError", "Exception", "OSError"}
#: (file, function): the builtin exception is caught by that function's callers and re-raised as
#: a FacecastError naming the file
ALLOWED = {
    ("archive.py", "_npy_header"): "read_npy converts it to the caller's error with the file",
    ("sources/livelinkface.py", "timecode_seconds"): "callers name the row and column",
    ("sources/files.py", "read_frames"): "AssertionError: unreachable (the generic reader)",
    ("config.py", "env"): "KeyError: a programmer's typo of a variable name, not user input",
}


def _raises():
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for fn in [
            n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)
        ]:
            for node in ast.walk(fn):
                if isinstance(node, ast.Raise) and node.exc is not None:
                    exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
                    name = exc.id if isinstance(exc, ast.Name) else None
                    yield path.relative_to(SRC).as_posix(), fn.name, name, node.lineno


def test_no_bare_builtin_exceptions_escape():
    found = [
        f"{file}:{line} {func} raises {name}"
        for file, func, name, line in _raises()
        if name in BUILTIN | {"AssertionError"} and (file, func) not in ALLOWED
    ]
    assert found == []


def test_the_scan_sees_raises():
    names = {name for _, _, name, _ in _raises()}
    assert {"TakeError", "FacecastError", "DataFileError"} <= names  # the scan works
    assert any(f == "archive.py" and n == "ValueError" for f, _, n, _ in _raises())
