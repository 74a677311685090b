"""Build the Blender extension zip: ``make addon`` → ``dist/facecast_blender-<version>.zip``.

Stages ``blender/facecast_blender`` with, under ``wheels/``, the facecast core as a wheel and its
dependencies as downloaded from PyPI, unmodified (numpy excluded: Blender ships it), for
CPython 3.11 on linux-x64 (the Python of Blender 4.2–5.0); under ``data/`` the packed CC0 face
data (``facecast assets pack``). Fills in the manifest's ``wheels`` and ``platforms``, then runs
Blender's own extension builder and validator (``blender_ext.py`` from the bpy wheel, headless).

Usage: ``python tools/build_addon.py --blender-python .venv-blender/bin/python``.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "blender" / "facecast_blender"
PLATFORMS = ["manylinux_2_28_x86_64", "manylinux_2_17_x86_64", "manylinux2014_x86_64"]
EXTRA = ["imageio-ffmpeg"]  # the extension's own needs besides the core (render encoding)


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
    plat = [f"--platform={p}" for p in PLATFORMS]
    run([py, "-m", "pip", "download", "--quiet", "--only-binary=:all:", "--python-version=3.11",
         *plat, "-d", str(wheels), str(core), *EXTRA])  # fmt: skip
    for w in wheels.glob("numpy-*.whl"):  # Blender ships numpy
        w.unlink()
    (stage / "data").mkdir()
    run([py, "-m", "facecast", "assets", "pack", "-o", str(stage / "data" / "face.npz")])
    manifest = stage / "blender_manifest.toml"
    names = sorted(p.name for p in wheels.glob("*.whl"))
    text = manifest.read_text()
    text = re.sub(
        r"^wheels = \[\]$",
        "wheels = [\n" + "".join(f'    "./wheels/{n}",\n' for n in names) + "]\n"
        'platforms = ["linux-x64"]',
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
         "--output-dir", str(built)])  # fmt: skip
    made = next(built.glob("*.zip"))
    final = args.out / f"facecast_blender-{version}.zip"
    final.unlink(missing_ok=True)
    made.rename(final)
    shutil.rmtree(built)
    run([str(args.blender_python), str(tool), "validate", str(final)])
    size = final.stat().st_size / 1e6
    print(f"{final.relative_to(ROOT)}: {size:.1f} MB, {len(names)} wheels, validated by Blender")


if __name__ == "__main__":
    main()
