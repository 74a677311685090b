"""Build the Blender extension zips: ``make addon`` → one zip per platform, Windows x64, macOS
arm64 and x64, Linux x64: ``dist/facecast_blender-<version>-<platform>.zip``.

Stages ``blender/facecast_blender`` with, under ``wheels/``, the facecast core as a wheel and, as
downloaded from PyPI and unmodified, the dependencies the extension imports, for CPython 3.11
(the Python of Blender 4.2–5.x) on each platform: pure-Python wheels once, compiled ones per
platform. Left out: numpy (Blender ships it) and what only the command line or the evaluation
use (SciPy, Typer, Rich and theirs; the mapping solver needs no SciPy, and Blender's own FFmpeg
writes the videos, so no ffmpeg binary either). Under ``data/`` the packed CC0 face data
(``facecast assets pack``). Fills in the manifest's ``wheels`` and ``platforms``, then Blender's
own extension tool (``blender_ext.py`` from the bpy wheel, headless) builds one zip per platform
(``--split-platforms``: each keeps the wheels of its platform only) and validates each.

Usage: ``python tools/build_addon.py --blender-python .venv-blender/bin/python``.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "blender" / "facecast_blender"
#: Blender's platform names → the wheel platform tags pip may take for CPython 3.11 there
PLATFORMS = {
    "windows-x64": ["win_amd64"],
    "macos-arm64": [f"macosx_{v}_0_arm64" for v in range(11, 16)],
    "macos-x64": [f"macosx_10_{v}_x86_64" for v in range(9, 16)]
    + [f"macosx_{v}_0_x86_64" for v in range(11, 16)],
    "linux-x64": ["manylinux_2_28_x86_64", "manylinux_2_17_x86_64", "manylinux2014_x86_64"],
}
#: dependencies of the core the extension never imports (the CLI's, the evaluation's, Blender's
#: own numpy; greenlet is SQLAlchemy's for asyncio only)
LEFT_OUT = {"numpy", "scipy", "typer", "rich", "click", "shellingham", "markdown-it-py", "mdurl",
            "pygments", "annotated-doc", "greenlet"}  # fmt: skip


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if proc.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    return proc


def blender_ext(blender_python: Path) -> Path:
    found = sorted(
        (blender_python.parent.parent / "lib").glob(
            "python3*/site-packages/bpy/*/scripts/addons_core/bl_pkg/cli/blender_ext.py"
        )
    )
    if not found:
        sys.exit(f"Blender's extension tool was not found next to {blender_python}")
    return found[-1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blender-python", type=Path, required=True)
    ap.add_argument("--out", type=Path, default=ROOT / "dist")
    args = ap.parse_args()
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    stage = ROOT / "build" / "addon" / "facecast_blender"
    shutil.rmtree(stage.parent, ignore_errors=True)
    shutil.copytree(SOURCE, stage, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    wheels = stage / "wheels"
    wheels.mkdir()
    py = sys.executable
    run([py, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", str(wheels), str(ROOT)])
    core = next(wheels.glob("facecast-*.whl"))
    needed = _needed(core)
    for tags in PLATFORMS.values():
        plat = [f"--platform={t}" for t in tags]
        run([py, "-m", "pip", "download", "--quiet", "--only-binary=:all:", "--no-deps",
             "--python-version=3.11", *plat, "-d", str(wheels), *needed])  # fmt: skip
    _one_wheel_per_package(wheels)
    (stage / "data").mkdir()
    run([py, "-m", "facecast", "assets", "pack", "-o", str(stage / "data" / "face.npz")])
    manifest = stage / "blender_manifest.toml"
    names = sorted(p.name for p in wheels.glob("*.whl"))
    text = manifest.read_text()
    text = re.sub(
        r"^wheels = \[\]$",
        "wheels = [\n" + "".join(f'    "./wheels/{n}",\n' for n in names) + "]\n"
        f"platforms = {json.dumps(list(PLATFORMS))}",
        text,
        flags=re.M,
    )
    text = re.sub(r'^version = ".*"$', f'version = "{version}"', text, count=1, flags=re.M)
    manifest.write_text(text)
    tool = blender_ext(args.blender_python)
    args.out.mkdir(parents=True, exist_ok=True)
    built = args.out / "build"
    shutil.rmtree(built, ignore_errors=True)
    built.mkdir()
    run([str(args.blender_python), str(tool), "build", "--source-dir", str(stage),
         "--output-dir", str(built), "--split-platforms"])  # fmt: skip
    for old in args.out.glob("facecast_blender-*.zip"):
        old.unlink()
    for platform in PLATFORMS:
        made = next(built.glob(f"*-{platform.replace('-', '_')}.zip"))
        final = args.out / f"facecast_blender-{version}-{platform}.zip"
        made.rename(final)
        run([str(args.blender_python), str(tool), "validate", str(final)])
        size = final.stat().st_size / 1e6
        with zipfile.ZipFile(final) as z:
            n = sum(1 for m in z.namelist() if m.endswith(".whl"))
        print(f"{final.relative_to(ROOT)}: {size:.1f} MB, {n} wheels, validated by Blender")
    shutil.rmtree(built)


def _one_wheel_per_package(wheels: Path) -> None:
    """Where one platform has only a pure-Python wheel of a package (SQLAlchemy on macOS x64:
    its C speed-ups are optional), every platform takes that one: a zip never holds two."""
    by_name: dict[str, list[Path]] = {}
    for w in wheels.glob("*.whl"):
        by_name.setdefault(w.name.split("-")[0].lower(), []).append(w)
    for found in by_name.values():
        pure = [w for w in found if w.name.endswith("-none-any.whl")]
        if pure and len(found) > 1:
            for w in found:
                if w not in pure:
                    w.unlink()


def _needed(core: Path) -> list[str]:
    """The core wheel and the requirements of the core the extension imports (pinned to the
    versions installed here, so every platform gets the same ones)."""
    from importlib.metadata import requires, version

    out = [str(core)]
    todo = [r for r in requires("facecast") or [] if "extra ==" not in r]
    seen: set[str] = set()
    while todo:
        name = re.split(r"[ ;<>=!~\[]", todo.pop(), maxsplit=1)[0].lower().replace("_", "-")
        if name in seen or name in LEFT_OUT:
            continue
        seen.add(name)
        out.append(f"{name}=={version(name)}")
        todo += [r for r in requires(name) or [] if "extra ==" not in r]
    return out


if __name__ == "__main__":
    main()
