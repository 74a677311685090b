"""Issue 16 item 4: dependencies point down only. The layer order is the block in
``docs/README.md``; every import in ``src/facecast`` (at the top of a module or inside a
function) must point to the module's own package or to a lower layer, and no two packages may
import each other, directly or round a longer cycle."""

from __future__ import annotations

import ast
import re

from tests.conftest import ROOT

SRC = ROOT / "src" / "facecast"


def _layers() -> dict[str, int]:
    text = (ROOT / "docs" / "README.md").read_text(encoding="utf-8")
    block = re.search(r"```layers\n(.*?)```", text, re.S)
    assert block, "docs/README.md has no layers block"
    out = {}
    for line in block[1].strip().splitlines():
        level, names = line.split(":")
        for name in names.split():
            out[name] = int(level)
    return out


def _package(path) -> str:
    rel = path.relative_to(SRC).parts
    name = rel[0].removesuffix(".py")
    return "facecast" if name == "__init__" else name  # the package root: the public API


def _imports():
    """(importing package, imported package, file, line) for every facecast import."""
    for path in sorted(SRC.rglob("*.py")):
        here = _package(path)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets = []
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                parts = node.module.split(".")
                if parts[0] == "facecast":
                    targets = [parts[1]] if len(parts) > 1 else [a.name for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [
                    a.name.split(".")[1] for a in node.names if a.name.startswith("facecast.")
                ]
            for t in targets:
                if t != here and t not in ("__version__", "__init__"):
                    yield here, t, path.relative_to(SRC).as_posix(), node.lineno


def test_every_package_has_a_layer():
    layers = _layers()
    packages = {_package(p) for p in SRC.rglob("*.py")} - {"__main__"}
    assert sorted(packages - set(layers)) == []


def test_imports_point_down():
    layers = _layers()
    layers["__main__"] = max(layers.values()) + 1
    wrong = [
        f"{file}:{line}: {a} (layer {layers[a]}) imports {b} (layer {layers[b]})"
        for a, b, file, line in _imports()
        if layers[b] >= layers[a]
    ]
    assert wrong == []


def test_no_import_cycle_between_packages():
    edges: dict[str, set[str]] = {}
    for a, b, _, _ in _imports():
        edges.setdefault(a, set()).add(b)
    # a package reaches itself through others only in a cycle
    for start in edges:
        seen, todo = set(), list(edges[start])
        while todo:
            n = todo.pop()
            assert n != start, f"{start} reaches itself through its imports"
            if n not in seen:
                seen.add(n)
                todo.extend(edges.get(n, ()))


def test_the_check_sees_the_imports():
    found = {(a, b) for a, b, _, _ in _imports()}
    assert ("cli", "anim") in found and ("anim", "takes") in found  # the scan works
