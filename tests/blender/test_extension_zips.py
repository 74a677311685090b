"""The four extension zips of ``make addon`` (issue 15): each validated by Blender's own tool, its
manifest naming its one platform and exactly the wheels it holds, every wheel's tags those of its
platform, every compiled file inside a binary of that platform (read from its magic bytes, not its
name), one wheel per package, none of what the extension does not import, at most 40 MB. (The
Linux one is installed and run in a clean Blender by ``test_extension.py``.)"""

from __future__ import annotations

import io
import subprocess
import tomllib
import zipfile

import pytest

from tests.blender.conftest import VERSIONS
from tests.conftest import ROOT

VERSION = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
#: platform → (the wheel platform tags it may carry, the binary format of its compiled files)
PLATFORMS = {
    "windows-x64": (("win_amd64",), "pe-x64"),
    "macos-arm64": (("macosx_", "_arm64"), "macho-arm64"),
    "macos-x64": (("macosx_", "_x86_64"), "macho-x64"),
    "linux-x64": (("manylinux", "_x86_64"), "elf-x64"),
}
LEFT_OUT = ("scipy", "numpy", "imageio_ffmpeg", "typer", "rich", "numba", "mediapipe", "pygments")


def _zip(platform: str):
    path = ROOT / "dist" / f"facecast_blender-{VERSION}-{platform}.zip"
    if not path.exists():
        pytest.skip("the extension zips are not built (make addon)")
    return path


def _binary_kind(head: bytes) -> str:
    """What a compiled file is, from its first bytes (ELF, Mach-O, PE headers)."""
    if head[:4] == b"\x7fELF":
        machine = int.from_bytes(head[18:20], "little")
        return {0x3E: "elf-x64", 0xB7: "elf-arm64"}.get(machine, f"elf-{machine:#x}")
    if head[:4] == b"\xcf\xfa\xed\xfe":  # 64-bit Mach-O, little endian
        cpu = int.from_bytes(head[4:8], "little")
        return {0x01000007: "macho-x64", 0x0100000C: "macho-arm64"}.get(cpu, f"macho-{cpu:#x}")
    if head[:4] in (b"\xca\xfe\xba\xbe", b"\xbe\xba\xfe\xca"):
        return "macho-universal"
    if head[:2] == b"MZ":
        at = int.from_bytes(head[0x3C:0x40], "little")
        if head[at : at + 4] == b"PE\0\0":
            machine = int.from_bytes(head[at + 4 : at + 6], "little")
            return {0x8664: "pe-x64", 0xAA64: "pe-arm64"}.get(machine, f"pe-{machine:#x}")
        return "pe-?"
    return "not a binary"


def _wheel_tags(name: str) -> tuple[str, str, list[str]]:
    parts = name[: -len(".whl")].split("-")
    return parts[-3], parts[-2], parts[-1].split(".")


@pytest.mark.parametrize("platform", list(PLATFORMS))
def test_each_zip_holds_its_platform_only(platform):
    path = _zip(platform)
    tags, binary = PLATFORMS[platform]
    prefix, suffix = (*tags, "")[:2]
    assert path.stat().st_size <= 40e6, path.stat().st_size
    with zipfile.ZipFile(path) as z:
        manifest = tomllib.loads(z.read("blender_manifest.toml").decode())
        inside = sorted(n.split("/")[-1] for n in z.namelist() if n.endswith(".whl"))
        generated = manifest["build"]["generated"]
        assert generated["platforms"] == [platform]
        assert sorted(w.split("/")[-1] for w in generated["wheels"]) == inside
        assert manifest["id"] == "facecast" and manifest["version"] == VERSION
        packages = [w.split("-")[0].lower() for w in inside]
        assert len(packages) == len(set(packages)), inside  # one wheel per package
        assert "facecast" in packages and "pydantic_core" in packages
        assert not set(packages) & set(LEFT_OUT), inside
        compiled = 0
        for w in inside:
            py, abi, plats = _wheel_tags(w)
            assert py in ("py3", "py2.py3", "cp311") and abi in ("none", "abi3", "cp311"), w
            if plats != ["any"]:
                assert all(t.startswith(prefix) and t.endswith(suffix) for t in plats), w
            with zipfile.ZipFile(io.BytesIO(z.read(next(n for n in z.namelist()
                                                        if n.endswith(w))))) as wheel:  # fmt: skip
                for member in wheel.namelist():
                    if member.endswith((".so", ".pyd", ".dylib", ".dll")):
                        compiled += 1
                        kind = _binary_kind(wheel.open(member).read(4096))
                        assert kind == binary, (w, member, kind)
        assert compiled >= 1  # pydantic_core's extension at least, of this platform


def test_blenders_tool_validates_every_zip():
    python = VERSIONS["4.5"]
    if not python.exists():
        pytest.skip("the bpy 4.5 wheel is not installed (make blender-env)")
    [tool] = sorted(
        python.parent.parent.glob(
            "lib/python3*/site-packages/bpy/*/scripts/addons_core/bl_pkg/cli/blender_ext.py"
        )
    )
    for platform in PLATFORMS:
        r = subprocess.run([str(python), str(tool), "validate", str(_zip(platform))],
                           capture_output=True, text=True)  # fmt: skip
        assert r.returncode == 0, (platform, r.stdout, r.stderr)
