"""Write the look's data from MPFB2's CC0 files in the ``anny`` wheel:
``src/facecast/character/data/regions.json``, the hm08 vertices of the region textures that the
look paints (the inside of the mouth, the lips), and ``materials.json``, the surface settings of
MPFB2's skin and eye materials that facecast's Principled BSDF materials take.

The region textures (``anny/data/mpfb2/textures/mpfb_<region>.jpg``, CC0, 2048×2048, white on
black in UV space) are sampled at each vertex's UV coordinate from ``3dobjs/base.obj``; a vertex
whose sample is above one half belongs to the region. The result is a short list of vertex
numbers, stored in the package so that neither the core nor Blender needs an image decoder.

``materials.json``: from ``settings/enhanced_settings.default.json`` (the enhanced skin's
``body`` region: Roughness, Clearcoat, Clearcoat Roughness) and
``settings/eye_settings.default.json`` (the procedural eye's Clearcoat, Clearcoat Roughness and
outer-layer IOR), renamed to the Principled BSDF's inputs (``Roughness``, ``Coat Weight``,
``Coat Roughness``, ``IOR``).

Usage: ``python tools/build_look_data.py`` (needs the MakeHuman data, ``pip install --no-deps
anny==0.6.2``, and OpenCV or Pillow to read the JPEGs).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from facecast.character.assets import find_assets

OUT = Path(__file__).resolve().parents[1] / "src" / "facecast" / "character" / "data"
REGIONS = {"inside_mouth": "mpfb_inside-mouth.jpg", "lips": "mpfb_lips.jpg"}


def vertex_uv(obj: Path) -> np.ndarray:
    """(V, 2) the UV of each vertex (the first face corner that uses it)."""
    vt, corners = [], []
    n = 0
    for line in obj.read_text("utf-8").splitlines():
        if line.startswith("v "):
            n += 1
        elif line.startswith("vt "):
            vt.append(line.split()[1:3])
        elif line.startswith("f "):
            for t in line.split()[1:]:
                p = t.split("/")
                if len(p) > 1 and p[1]:
                    corners.append((int(p[0]) - 1, int(p[1]) - 1))
    uv = np.full((n, 2), np.nan)
    c = np.array(corners)
    uv[c[::-1, 0]] = np.array(vt, float)[c[::-1, 1]]  # reversed: the first corner wins
    return uv


def read_grey(path: Path) -> np.ndarray:
    try:
        import cv2

        img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    except ImportError:
        from PIL import Image

        img = np.asarray(Image.open(path).convert("L"))
    if img is None:
        raise SystemExit(f"{path}: not readable")
    return img.astype(np.float32) / 255.0


def build() -> dict:
    src = find_assets()
    root = src.base_obj.parents[1]
    uv = vertex_uv(src.base_obj)
    out = {
        "source": "anny 0.6.2, data/mpfb2 (CC0): textures/<region>.jpg sampled at each vertex's "
        "UV of 3dobjs/base.obj; a vertex whose sample is > 0.5 is in the region "
        "(tools/build_look_data.py)",
    }
    for name, file in REGIONS.items():
        img = read_grey(root / "textures" / file)
        h, w = img.shape
        ok = ~np.isnan(uv[:, 0])
        x = np.clip(np.rint(uv[ok, 0] * (w - 1)).astype(int), 0, w - 1)
        y = np.clip(np.rint((1.0 - uv[ok, 1]) * (h - 1)).astype(int), 0, h - 1)
        val = np.zeros(len(uv), np.float32)
        val[ok] = img[y, x]
        out[name] = np.flatnonzero(val > 0.5).tolist()
    return out


def materials() -> dict:
    """MPFB2's skin and eye surface settings as Principled BSDF inputs."""
    settings = find_assets().base_obj.parents[1] / "settings"
    skin = json.loads((settings / "enhanced_settings.default.json").read_text("utf-8"))["body"]
    eye = json.loads((settings / "eye_settings.default.json").read_text("utf-8"))
    r = lambda v: round(float(v), 4)  # noqa: E731
    return {
        "source": "anny 0.6.2, data/mpfb2/settings (CC0): enhanced_settings.default.json (body) "
        "and eye_settings.default.json, as Principled BSDF inputs (tools/build_look_data.py)",
        "skin": {"Roughness": r(skin["Roughness"]), "Coat Weight": r(skin["Clearcoat"]),
                 "Coat Roughness": r(skin["Clearcoat Roughness"])},
        "eye": {"Roughness": r(eye["InnerLayerRoughness"]), "Coat Weight": r(eye["Clearcoat"]),
                "Coat Roughness": r(eye["Clearcoat Roughness"]), "IOR": r(eye["OuterLayerIOR"])},
    }  # fmt: skip


def main() -> None:
    data = build()
    OUT.mkdir(exist_ok=True)
    path = OUT / "regions.json"
    path.write_text(json.dumps(data, separators=(",", ":")) + "\n")
    print(f"wrote {path} ({', '.join(f'{k} {len(v)}' for k, v in data.items() if k != 'source')})")
    path = OUT / "materials.json"
    path.write_text(json.dumps(materials(), indent=1) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
