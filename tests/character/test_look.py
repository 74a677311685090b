"""How the character looks (``facecast.character.look``): eyes with an iris and a pupil that look
forward, eyebrows above the eyes where the brow shapes move, lips below the nose."""

import numpy as np
import pytest

from facecast.character.look import (
    BROW,
    EYE_COLOURS,
    IRIS_DEG,
    PUPIL_DEG,
    SKIN,
    eyeball,
    skin_colours,
)


def test_the_eyeball_is_a_closed_sphere_with_its_pupil_forward():
    centre, radius = np.array([0.03, -0.12, 0.73]), 0.015
    v, loops, start, total, colours = eyeball(centre, radius)
    np.testing.assert_allclose(np.linalg.norm(v - centre, axis=1), radius, rtol=1e-5)
    # closed: every edge is shared by exactly two polygons
    edges = {}
    for s, t in zip(start, total, strict=True):
        poly = loops[s : s + t]
        for a, b in zip(poly, np.roll(poly, -1), strict=True):
            key = (min(a, b), max(a, b))
            edges[key] = edges.get(key, 0) + 1
    assert set(edges.values()) == {2}
    # the polygons face outwards (Newell normals point away from the centre)
    for s, t in zip(start[:40], total[:40], strict=True):
        p = v[loops[s : s + t]].astype(np.float64)
        n = np.cross(p - p.mean(0), np.roll(p, -1, axis=0) - p.mean(0)).sum(0)
        assert n @ (p.mean(0) - centre) > 0
    # colours by the angle from the forward axis (−Y), computed here from the vertices
    angle = np.degrees(np.arccos(np.clip(-(v[:, 1] - centre[1]) / radius, -1, 1)))
    pupil = angle < PUPIL_DEG - 0.5
    assert pupil.sum() >= 33  # the pole and the first ring
    np.testing.assert_allclose(colours[pupil, :3], [EYE_COLOURS["pupil"]] * pupil.sum(), atol=1e-6)
    iris = (angle > PUPIL_DEG + 0.5) & (angle < IRIS_DEG - 0.5)
    assert iris.sum() >= 3 * 32  # at least three rings of the 32-segment sphere
    np.testing.assert_allclose(colours[iris, :3], [EYE_COLOURS["iris"]] * iris.sum(), atol=1e-6)
    back = angle > 90
    np.testing.assert_allclose(colours[back, :3], [EYE_COLOURS["sclera"]] * back.sum(), atol=1e-6)
    assert (colours[:, 3] == 1).all()


def test_brows_lie_above_the_eyes_and_move_with_the_brow_shapes(model):
    a = model.assets
    v = a.vertices[a.body]
    colours = skin_colours(a)
    assert colours.shape == (len(a.body), 4)
    from facecast.character.look import mpfb_regions

    mouth = np.isin(a.body, mpfb_regions()["inside_mouth"])  # dark too, but not a brow
    dark = (colours[:, :3].sum(1) < 0.5 * sum(SKIN)) & ~mouth  # half-way from skin to brow
    assert dark.sum() >= 16  # measured 24 (the hm08 brow region is coarse)
    assert colours[dark, :3].min() == pytest.approx(min(BROW), abs=1e-6)
    # above each eye centre, in front of the eyes, within the head's width
    eye_z, eye_y = a.eye_centres[:, 2].mean(), a.eye_centres[:, 1].mean()
    assert (v[dark, 2] > eye_z + 0.005).all() and (v[dark, 2] < eye_z + 0.035).all()
    assert (v[dark, 1] < eye_y).all()
    left, right = (v[dark, 0] > 0).sum(), (v[dark, 0] < 0).sum()
    assert abs(left - right) <= 0.2 * max(left, right)  # both brows, near symmetric
    # every brow vertex is one the brow shapes move (so the brows move with them)
    where = {int(b): i for i, b in enumerate(a.body)}
    moved = set()
    for name in ("browDownLeft", "browDownRight", "browInnerUp", "browOuterUpLeft",
                 "browOuterUpRight"):  # fmt: skip
        idx, _ = a.shape(name)
        moved |= {where[int(i)] for i in idx if int(i) in where}
    assert set(np.flatnonzero(dark)) <= moved
    # the rest of the face is skin, except the lips and the inside of the mouth (below the nose)
    painted = np.abs(colours[:, :3] - SKIN).max(1) > 1e-6
    red = colours[:, 0] / colours[:, 1] > 1.7  # skin and brow blends are 1.55-1.6, the lips 1.87
    assert (painted == (red | (colours[:, :3].sum(1) < sum(SKIN) - 1e-6))).all()
    lips = painted & red & ~mouth
    assert lips.sum() > 100 and (v[lips, 2] < eye_z - 0.03).all()


def test_lips_and_the_inside_of_the_mouth_come_from_mpfb2s_region_textures(model):
    """The region lists are the CC0 textures sampled at the vertices' UVs (re-derived here from
    the installed data); the lips are the frontmost part of the mouth, the inside of the mouth
    lies behind them, and is painted dark."""
    import sys

    from facecast.character.look import MOUTH, mpfb_regions
    from tests.conftest import ROOT

    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from build_look_data import build, materials
    finally:
        sys.path.pop(0)
    fresh = build()
    shipped = mpfb_regions()
    for name in ("inside_mouth", "lips"):
        assert shipped[name].tolist() == fresh[name], name
    from facecast.character.look import mpfb_materials

    assert mpfb_materials() == {k: v for k, v in materials().items() if k != "source"}
    assert mpfb_materials()["skin"]["Roughness"] == 0.45  # MPFB2's enhanced skin
    a = model.assets
    lips, mouth = a.vertices[shipped["lips"]], a.vertices[shipped["inside_mouth"]]
    assert len(lips) > 200 and len(mouth) > 300
    eye_z = a.eye_centres[:, 2].mean()
    assert (lips[:, 2] < eye_z - 0.04).all() and (np.abs(lips[:, 0]) < 0.035).all()
    assert np.median(mouth[:, 1]) > lips[:, 1].max()  # behind the lips
    colours = skin_colours(a)
    rows = np.isin(a.body, shipped["inside_mouth"])
    np.testing.assert_allclose(colours[rows, :3], [MOUTH] * rows.sum(), atol=1e-6)


def test_the_lit_engines_paint_the_inside_of_the_mouth_lighter_and_light_it(model):
    """EEVEE's and Cycles' colours differ from Workbench's only inside the mouth and on the
    tongue, a red there several times lighter; the mouth light sits on the midline inside the
    dental arch (between the upper and the lower teeth, behind the front teeth and the lips,
    above the tongue), so it stays in the mouth at any jaw opening."""
    from facecast.character.look import (
        MOUTH,
        MOUTH_LIT,
        TONGUE,
        TONGUE_LIT,
        mouth_light_position,
        mpfb_regions,
    )
    from facecast.character.scene import character_scene
    from facecast.rig.model import load_rig

    a = model.assets
    shown = np.concatenate([a.body, a.parts["lashes"], a.parts["teeth"], a.parts["tongue"]])
    flat, lit = skin_colours(a, shown), skin_colours(a, shown, lit=True)
    inside = np.isin(shown, mpfb_regions()["inside_mouth"]) & np.isin(shown, a.body)
    tongue = np.isin(shown, a.parts["tongue"])
    differ = np.abs(flat - lit).max(axis=1) > 1e-6
    assert differ.tolist() == (inside | tongue).tolist()
    np.testing.assert_allclose(lit[inside, :3], [MOUTH_LIT] * inside.sum(), atol=1e-6)
    np.testing.assert_allclose(lit[tongue, :3], [TONGUE_LIT] * tongue.sum(), atol=1e-6)
    assert MOUTH_LIT[0] > 3 * MOUTH[0]  # lighter where the engine draws the shadow itself
    np.testing.assert_allclose(TONGUE, 0.7 * np.asarray(TONGUE_LIT), atol=1e-3)
    assert TONGUE[0] > 2 * MOUTH[0]  # in Workbench too the tongue is lighter than the cavity
    for red in (MOUTH_LIT, TONGUE_LIT, TONGUE):
        assert red[0] > 2 * max(red[1:])
    p = mouth_light_position(a)
    teeth = a.vertices[a.parts["teeth"]]
    upper = teeth[teeth[:, 2] > np.median(teeth[:, 2])]
    lower = teeth[teeth[:, 2] <= np.median(teeth[:, 2])]
    assert p[0] == 0.0
    assert lower[:, 2].min() < p[2] < upper[:, 2].max()
    assert teeth[:, 1].min() + 0.005 < p[1] < teeth[:, 1].max()  # behind the front teeth
    lips = a.vertices[mpfb_regions()["lips"]]
    assert p[1] > lips[:, 1].max()
    # the scene carries both colour sets and the light's place; old data without teeth: none
    scene = character_scene(model, load_rig("mhx-panel"))
    assert scene.lit_colours.shape == scene.colours.shape
    np.testing.assert_allclose(scene.mouth_light, p)
    n = len(a.body) + len(a.parts["lashes"])
    tongue_top = scene.vertices[n : n + len(a.parts["tongue"]), 2].max()  # after the lashes
    assert p[2] > tongue_top + 0.002  # above the tongue, not in it

    from types import SimpleNamespace

    assert mouth_light_position(SimpleNamespace(parts={})) is None


def test_the_scene_carries_the_colours(model):
    from facecast.character.scene import character_scene
    from facecast.rig.model import load_rig

    scene = character_scene(model, load_rig("mhx-panel"))
    assert scene.colours.shape == (len(scene.vertices), 4)
    for side in ("L", "R"):
        v = scene.eyes[side][0]
        assert scene.eye_colours[side].shape == (len(v), 4)
        centre = model.assets.eye_centres[0 if side == "L" else 1]
        # the pupil is the eye's most forward point (−Y)
        front = np.argmin(v[:, 1])
        assert np.linalg.norm(v[front] - centre) == pytest.approx(0.01495, abs=2e-4)
        np.testing.assert_allclose(scene.eye_colours[side][front, :3], EYE_COLOURS["pupil"])


def test_lashes_teeth_and_tongue_come_with_the_body_and_follow_the_face_units(model):
    from facecast.character.look import LASHES, TEETH, TEETH_NECK, TONGUE
    from facecast.character.scene import character_scene
    from facecast.rig.model import load_rig

    a = model.assets
    assert {k: len(v) for k, v in a.parts.items()} == {"lashes": 122, "teeth": 136, "tongue": 226}
    # the lashes kept are the upper lids' (above each eye's centre)
    lash = a.vertices[a.parts["lashes"]]
    side = np.where(lash[:, 0] > 0, 0, 1)
    assert (lash[:, 2] >= a.eye_centres[side, 2]).all()
    scene = character_scene(model, load_rig("mhx-panel"))
    n_body = len(a.body)
    # the body, the lashes and the tongue, then the crowns built inside the helper teeth (which
    # are not shown): 32 crowns of 6 rings of 12 and two caps each
    n_crowns = 32 * (6 * 12 + 2)
    assert len(scene.vertices) == n_body + 122 + 226 + n_crowns
    order = np.concatenate([a.body, a.parts["lashes"], a.parts["tongue"]])
    hm08 = len(order)
    tongue = np.isin(order, a.parts["tongue"])
    np.testing.assert_allclose(scene.vertices[:hm08][~tongue], a.vertices[order[~tongue]],
                               atol=1e-7)  # fmt: skip
    # the tongue, 1 cm lower and 3 mm back than the CC0 proxy (whose back rises level with the
    # lower teeth's edge): its top now below that edge, its tip still behind the lower teeth
    np.testing.assert_allclose(scene.vertices[:hm08][tongue] - a.vertices[order[tongue]],
                               [[0.0, 0.003, -0.010]] * tongue.sum(), atol=1e-6)  # fmt: skip
    idx, d = a.shape("jawOpen")
    lower = a.vertices[np.intersect1d(a.parts["teeth"], idx)]
    assert scene.vertices[:hm08][tongue][:, 2].max() < lower[:, 2].max() - 0.008
    assert scene.vertices[:hm08][tongue][:, 1].min() > lower[:, 1].min() + 0.005
    for part, colour in (("lashes", LASHES), ("tongue", TONGUE)):
        rows = np.isin(order, a.parts[part])
        np.testing.assert_allclose(scene.colours[:hm08][rows, :3], [colour] * rows.sum(),
                                   atol=1e-6)  # fmt: skip
    # the crowns: enamel at the biting edge, yellowing towards the gum
    crowns = scene.colours[hm08:, :3]
    assert np.isclose(crowns, TEETH, atol=1e-6).all(axis=1).sum() > n_crowns / 2
    assert np.isclose(crowns, TEETH_NECK, atol=1e-6).all(axis=1).sum() >= 32 * 13  # gum ring, cap
    # jawOpen moves the tongue in the scene exactly as the CC0 target does, and the lower
    # crowns as the CC0 lower teeth move: as one rigid body, by as much as they (the upper ones
    # stay with the skull)
    s = scene.shapes.index("jawOpen")
    pos = {int(v): i for i, v in enumerate(order)}
    moved = [(pos[int(i)], dd) for i, dd in zip(idx, d, strict=True) if int(i) in pos]
    rows = np.array([r for r, _ in moved])
    np.testing.assert_allclose(scene.shape_offsets[s, rows], np.array([dd for _, dd in moved]),
                               atol=1e-7)  # fmt: skip
    assert np.isin(order[rows], a.parts["tongue"]).sum() == 226
    crown = scene.vertices[hm08:].astype(np.float64)
    shift = scene.shape_offsets[s, hm08:].astype(np.float64)
    lower_crowns = np.linalg.norm(shift, axis=1) > 0
    assert lower_crowns.sum() == n_crowns / 2
    assert crown[lower_crowns, 2].max() < crown[~lower_crowns, 2].max()  # the lower ones
    band = np.intersect1d(a.parts["teeth"], idx)
    full = np.zeros((len(a.vertices), 3))
    full[idx] = d
    band_move = np.linalg.norm(full[band], axis=1)
    crown_move = np.linalg.norm(shift[lower_crowns], axis=1)
    assert band_move.min() - 5e-4 < crown_move.min() and crown_move.max() < band_move.max() + 5e-4

    def stretch(p, q):  # the most any distance between two points changes
        return np.abs(np.linalg.norm(q[:, None] - q[None], axis=2)
                      - np.linalg.norm(p[:, None] - p[None], axis=2)).max()  # fmt: skip

    band_rest = a.vertices[band].astype(np.float64)
    band_stretch = stretch(band_rest, band_rest + full[band])
    assert 0 < band_stretch < 0.002  # the CC0 band itself bends by a little over a millimetre
    p = crown[lower_crowns][::7]
    assert stretch(p, p + shift[lower_crowns][::7]) <= band_stretch  # the crowns no more
    # and the faces of every part are in the mesh (all corners inside the kept vertices)
    assert scene.loops.max() < len(scene.vertices)
    assert scene.loop_start[-1] + scene.loop_total[-1] == len(scene.loops)
