"""How the character looks, as plain arrays: eyeballs with an iris and a pupil, and skin colours
with eyebrows and lips painted on the CC0 mesh (no ``bpy``).

The hm08 helper eyeballs have 72 vertices each, too few to carry an iris, and the CC0 data has no
eyebrow asset. So :func:`eyeball` builds a finer sphere at each helper eye's centre and radius
(its pole on the character's forward axis, −Y) coloured sclera → limbal ring → iris → pupil, and
:func:`skin_colours` colours the body's vertices: a skin tone, the eyebrows (the vertices the
brow shapes move, in a band above each eye, darkest along the brow's centre line), the lips
(MPFB2's lips texture), the inside of the mouth (MPFB2's inside-mouth texture), and the
helper upper lashes and tongue that the face units move with the body; :func:`teeth_colours`
paints the crowns of :mod:`facecast.character.teeth`. Colours are per
vertex, linear RGBA in [0, 1], so they follow every shape key; Workbench shows them as the colour
attribute, and EEVEE and Cycles through a material that reads the attribute.

The inside of the mouth has two colours. Workbench has no shadows, so there it is painted dark
(:data:`MOUTH`) for an open mouth to read as open. EEVEE and Cycles shadow it themselves: with
that dark paint an open mouth rendered nearly black. There it gets a mucosa's red
(:data:`MOUTH_LIT`, ``skin_colours(..., lit=True)``), the tongue too (:data:`TONGUE`,
:data:`TONGUE_LIT`), lit by a small light in the mouth
(:func:`mouth_light_position`) that stands in for the light a real mouth lets in and bounces.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources

import numpy as np

__all__ = [
    "EYE_COLOURS",
    "SKIN",
    "eye_radius",
    "eyeball",
    "mouth_light_position",
    "mpfb_materials",
    "mpfb_regions",
    "skin_colours",
    "teeth_colours",
]

#: Linear RGB (Blender's scene-linear) of the painted regions.
SKIN = (0.62, 0.40, 0.30)
BROW = (0.035, 0.022, 0.015)
LIPS = (0.50, 0.20, 0.18)
LASHES = (0.02, 0.015, 0.012)
TEETH = (0.78, 0.74, 0.64)
#: The crowns' colour at the gum: enamel thins towards the neck and the dentine's yellow shows
TEETH_NECK = (0.66, 0.56, 0.42)
MOUTH = (0.09, 0.02, 0.02)  # Workbench: no shadows, so the paint darkens an open mouth
MOUTH_LIT = (0.30, 0.08, 0.07)  # EEVEE, Cycles: their shadows darken it (module docstring)
TONGUE_LIT = (0.36, 0.11, 0.10)
#: Workbench: the tongue's red darkened by 30 %, the shadow Workbench does not draw (the tongue
#: lies near the opening, lit where the inside of the mouth is not)
TONGUE = tuple(round(0.7 * c, 3) for c in TONGUE_LIT)
EYE_COLOURS = {
    "sclera": (0.80, 0.78, 0.74),
    "limbus": (0.05, 0.035, 0.025),
    "iris": (0.16, 0.09, 0.04),
    "pupil": (0.004, 0.004, 0.004),
}
#: Angular radii (degrees from the eye's forward axis) of the pupil, iris and limbal ring.
PUPIL_DEG, IRIS_DEG, LIMBUS_DEG = 11.0, 27.0, 31.0


def eyeball(centre, radius: float, rings: int = 24, segments: int = 32):
    """A UV sphere at ``centre`` whose pole looks along −Y, with per-vertex colours.

    Returns
    -------
    vertices (V, 3) float32, loops (L,) int64, loop_start (P,), loop_total (P,), colours (V, 4)
    """
    centre = np.asarray(centre, np.float64)
    # polar angle from the forward pole: rings every 3° over the cornea (a round pupil and iris),
    # coarser behind it
    front_rings = np.arange(3.0, 40.0, 3.0)
    theta = np.radians(
        np.concatenate([[0.0], front_rings, np.linspace(45.0, 180.0, max(rings - 12, 4))])
    )
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    th, ph = np.meshgrid(theta[1:-1], phi, indexing="ij")
    # forward is −Y; x and z span the cross-section
    ring = np.stack(
        [np.sin(th) * np.cos(ph), -np.cos(th), np.sin(th) * np.sin(ph)], axis=-1
    ).reshape(-1, 3)
    verts = np.vstack([[0.0, -1.0, 0.0], ring, [0.0, 1.0, 0.0]]) * radius + centre
    n_ring = len(theta) - 2
    front, back = 0, len(verts) - 1

    def vid(r, s):
        return 1 + r * segments + (s % segments)

    polys = []  # wound so that every polygon faces outwards
    for s in range(segments):
        polys.append([front, vid(0, s), vid(0, s + 1)])
    for r in range(n_ring - 1):
        for s in range(segments):
            polys.append([vid(r, s), vid(r + 1, s), vid(r + 1, s + 1), vid(r, s + 1)])
    for s in range(segments):
        polys.append([vid(n_ring - 1, s + 1), vid(n_ring - 1, s), back])
    loops = np.concatenate([np.asarray(p, np.int64) for p in polys])
    total = np.array([len(p) for p in polys], np.int64)
    start = np.concatenate([[0], np.cumsum(total)[:-1]]).astype(np.int64)
    angle = np.degrees(np.arccos(np.clip(-(verts[:, 1] - centre[1]) / radius, -1, 1)))
    colours = np.empty((len(verts), 4), np.float32)
    colours[:] = (*EYE_COLOURS["sclera"], 1.0)
    colours[angle < LIMBUS_DEG, :3] = EYE_COLOURS["limbus"]
    colours[angle < IRIS_DEG, :3] = EYE_COLOURS["iris"]
    colours[angle < PUPIL_DEG, :3] = EYE_COLOURS["pupil"]
    return verts.astype(np.float32), loops, start, total, colours


def eye_radius(assets, side: str) -> float:
    """The radius (m) of the helper eyeball ``side`` ("L" or "R") about its joint centre."""
    centre = assets.eye_centres["LR".index(side)]
    return float(np.linalg.norm(assets.vertices[assets.eye_indices[side]] - centre, axis=1).mean())


def _moved(assets, names, body_index: np.ndarray) -> np.ndarray:
    """Per body vertex, the largest displacement (m) any of the shapes ``names`` gives it."""
    where = np.full(len(assets.vertices), -1, np.int64)
    keep = body_index >= 0
    where[body_index[keep]] = np.flatnonzero(keep)
    out = np.zeros(len(body_index))
    for name in names:
        if name not in assets.shape_names:
            continue
        idx, d = assets.shape(name)
        ok = where[idx] >= 0
        np.maximum.at(out, where[idx[ok]], np.linalg.norm(d[ok], axis=1))
    return out


def _look_data(name: str) -> dict:
    """``data/<name>.json`` of this package (written by ``tools/build_look_data.py`` from
    MPFB2's CC0 files), without its ``source`` note."""
    text = resources.files("facecast.character").joinpath(f"data/{name}.json").read_text()
    return {k: v for k, v in json.loads(text).items() if k != "source"}


@cache
def mpfb_regions() -> dict[str, np.ndarray]:
    """hm08 vertex numbers of MPFB2's region textures: ``inside_mouth`` and ``lips``."""
    return {k: np.asarray(v, np.int64) for k, v in _look_data("regions").items()}


@cache
def mpfb_materials() -> dict[str, dict[str, float]]:
    """MPFB2's skin and eye surface settings as Principled BSDF inputs: ``skin`` and ``eye``."""
    return {k: dict(v) for k, v in _look_data("materials").items()}


def skin_colours(assets, body_index: np.ndarray | None = None, *, lit: bool = False) -> np.ndarray:
    """(B, 4) linear RGBA per body vertex: skin, eyebrows and lips; the inside of the mouth and
    the tongue are :data:`MOUTH` and :data:`TONGUE`, or :data:`MOUTH_LIT` and
    :data:`TONGUE_LIT` when ``lit`` (the colours of EEVEE's and Cycles' material).

    Eyebrows: the vertices the brow shapes move by at least 35 % of their largest displacement,
    within a band from 0.55 to 1.9 eye radii above each eye centre and 0.2 to 2.4 eye radii out
    from the eye's inner side, in front of the eye; darkest along the band's centre line. Lips
    and the inside of the mouth: MPFB2's region textures (:func:`mpfb_regions`).
    """
    body_index = assets.body if body_index is None else body_index
    v = assets.vertices[body_index].astype(np.float64)
    skin = np.isin(body_index, assets.body)
    skin_index = np.where(skin, body_index, -1)  # the helpers take no part in the masks
    out = np.empty((len(v), 4), np.float32)
    out[:] = (*SKIN, 1.0)
    radius = eye_radius(assets, "L")
    brow_moved = _moved(
        assets, ["browDownLeft", "browDownRight", "browOuterUpLeft", "browOuterUpRight",
                 "browInnerUp"], skin_index,
    )  # fmt: skip
    brow = np.zeros(len(v))
    for centre in assets.eye_centres:
        up = (v[:, 2] - centre[2]) / radius
        out_x = np.abs(v[:, 0]) / radius - (abs(centre[0]) / radius - 1.0)
        front = v[:, 1] < centre[1]
        band = (up > 0.55) & (up < 1.9) & (out_x > 0.2) & (out_x < 2.4) & front
        # the brow arches: its centre line rises towards the middle of the eye
        mid = 1.15 + 0.25 * np.cos(np.clip((out_x - 1.2) / 1.2, -1, 1) * np.pi / 2)
        core = np.clip(1.0 - np.abs(up - mid) / 0.6, 0.0, 1.0)
        brow = np.maximum(brow, np.where(band, core, 0.0))
    brow *= brow_moved >= 0.35 * brow_moved.max()
    regions = mpfb_regions()
    lips = np.isin(body_index, regions["lips"])  # MPFB2's lips texture
    mouth = np.isin(body_index, regions["inside_mouth"]) & skin
    brow *= skin
    lips &= skin & ~mouth
    t = np.clip(brow * 1.6, 0.0, 1.0)[:, None]
    out[:, :3] = out[:, :3] * (1 - t) + np.asarray(BROW) * t
    out[lips, :3] = 0.5 * out[lips, :3] + 0.5 * np.asarray(LIPS)  # a tint, not paint
    out[mouth, :3] = MOUTH_LIT if lit else MOUTH
    tongue = TONGUE_LIT if lit else TONGUE
    for part, colour in (("lashes", LASHES), ("tongue", tongue)):
        out[np.isin(body_index, assets.parts.get(part, [])), :3] = colour
    return out


def teeth_colours(height: np.ndarray) -> np.ndarray:
    """(T, 4) linear RGBA of the crowns' vertices from their ``height`` (0 at the biting edge, 1
    at the gum): :data:`TEETH` over the biting half, yellowing to :data:`TEETH_NECK` at the gum.
    """
    t = np.clip(2 * np.asarray(height, np.float64) - 1, 0.0, 1.0)[:, None]
    out = np.ones((len(t), 4), np.float32)
    out[:, :3] = (1 - t) * np.asarray(TEETH) + t * np.asarray(TEETH_NECK)
    return out


#: The mouth light's place from the centre of the teeth (m): back towards the throat and up
#: towards the palate, so the front teeth and inner lips it lights are not the brightest.
MOUTH_LIGHT_OFFSET = (0.0, 0.010, 0.008)


def mouth_light_position(assets) -> np.ndarray | None:
    """Where the mouth light goes: on the midline, :data:`MOUTH_LIGHT_OFFSET` from the centre
    of the helper teeth (upper and lower), inside the mouth behind the front teeth at any jaw
    opening; None without teeth."""
    teeth = np.asarray(assets.parts.get("teeth", []), np.int64)
    if teeth.size == 0:
        return None
    centre = assets.vertices[teeth].astype(np.float64).mean(axis=0) + MOUTH_LIGHT_OFFSET
    centre[0] = 0.0
    return centre
