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
    ("formats/llfcsv.py", "timecode_seconds"): "callers name the row and column",
    ("formats/__init__.py", "read_frames"): "AssertionError: unreachable (the generic reader)",
    ("config.py", "env"): "KeyError: a programmer's typo of a variable name, not user input",
    ("gesticon/library.py", "_text"): "called by the clip fields' validators only (pydantic's)",
}


_PYDANTIC_HOOKS = {"AfterValidator", "BeforeValidator", "field_validator", "model_validator"}


def _validators(tree: ast.AST) -> set[str]:
    """Functions pydantic calls while validating a model (``AfterValidator(f)``, decorated with
    ``field_validator``, ``_text_field(...)``'s inner ``check``): their ValueError becomes the
    model's validation error, which :func:`facecast.models.validate` turns into a FacecastError
    naming the file and the field."""
    hooked = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) in _PYDANTIC_HOOKS:
            hooked |= {a.id for a in node.args if isinstance(a, ast.Name)}
        if isinstance(node, ast.FunctionDef):
            for r in ast.walk(node):  # a factory returning a hooked validator (_text_field)
                if (
                    isinstance(r, ast.Return)
                    and isinstance(r.value, ast.Call)
                    and getattr(r.value.func, "id", None) in _PYDANTIC_HOOKS
                ):
                    hooked.add(node.name)
            for d in node.decorator_list:
                f = d.func if isinstance(d, ast.Call) else d
                if getattr(f, "id", None) in _PYDANTIC_HOOKS:
                    hooked.add(node.name)
    return hooked


def _raises():
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        hooked = _validators(tree)
        for fn in [
            n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)
        ]:
            if fn.name in hooked:
                continue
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


def test_pydantic_validators_are_the_only_other_exception():
    """The validators skipped above raise ValueError and nothing else: a different builtin there
    would not be turned into a validation error."""
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for fn in [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)]:
            if fn.name in _validators(tree):
                for node in ast.walk(fn):
                    if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call):
                        assert node.exc.func.id == "ValueError", (path, fn.name)
