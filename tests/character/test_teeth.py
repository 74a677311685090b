"""The crowns built inside the helper teeth (facecast.character.teeth), checked against the hm08
mesh's own faces, against each other and against rigid motions built here."""

from __future__ import annotations

from collections import Counter

import cv2
import numpy as np
import pytest
from scipy.spatial import ConvexHull, Delaunay
from scipy.spatial.transform import Rotation

import facecast.character.teeth as teeth_module
from facecast.character.teeth import CROWN_WIDTHS, LEAN, REACH, SHOW, band_grid, build_teeth, follow
from facecast.errors import DataFileError


@pytest.fixture(scope="module")
def assets(model):
    return model.assets


@pytest.fixture(scope="module")
def built(assets):
    return build_teeth(assets.vertices, assets.faces, assets.parts["teeth"])


@pytest.fixture(scope="module")
def teeth(assets):
    """The crowns as built inside their bands, the upper front teeth not lengthened."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(teeth_module, "SHOW", 0.0)
        return build_teeth(assets.vertices, assets.faces, assets.parts["teeth"])


def test_the_helper_teeth_are_read_as_two_grids_of_the_meshs_own_quads(assets):
    grids = band_grid(assets.faces, assets.parts["teeth"])
    assert [g.shape for g in grids] == [(17, 4), (17, 4)]
    together = np.concatenate([g.ravel() for g in grids])
    assert sorted(together.tolist()) == sorted(np.asarray(assets.parts["teeth"]).tolist())
    quads = {frozenset(int(i) for i in q) for q in assets.faces if (q >= 0).all()}
    for g in grids:  # every cell of the grid is one of the mesh's quads, and there are no others
        cells = {frozenset(g[c : c + 2, r : r + 2].ravel().tolist())
                 for c in range(16) for r in range(3)}  # fmt: skip
        assert cells <= quads
        inside = [q for q in quads if q <= set(g.ravel().tolist())]
        assert len(inside) == 48
        # columns run along the arch: its two ends are its two farthest-apart columns
        ends = assets.vertices[g[[0, -1]]].mean(axis=1)
        assert abs(ends[0, 0] + ends[1, 0]) < 1e-4 and abs(ends[0, 0]) > 0.02


def test_a_strip_that_is_not_a_grid_is_refused():
    # three quads in an L (a 2 × 2 patch with a corner missing), and a strip with a triangle
    ell = np.array([[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6]])
    with pytest.raises(DataFileError, match="strip of quads"):
        band_grid(ell, np.arange(8))
    strip = np.array([[0, 1, 4, 3], [1, 2, 5, 4], [2, 6, 5, -1]])
    with pytest.raises(DataFileError, match="strip of quads"):
        band_grid(strip, np.arange(7))
    # a plain strip of two quads is one grid of three columns
    assert band_grid(strip[:2], np.arange(6))[0].shape == (3, 2)


def test_sixteen_closed_outward_crowns_per_jaw_inside_their_band(assets, teeth):
    assert sorted(Counter(teeth.tooth.tolist())) == list(range(32))
    assert set(teeth.jaw[teeth.tooth < 16].tolist()) == {0}
    assert set(teeth.jaw[teeth.tooth >= 16].tolist()) == {1}
    polys = np.split(teeth.loops, teeth.loop_start[1:])
    assert teeth.loop_start[-1] + teeth.loop_total[-1] == len(teeth.loops)
    edges = Counter()
    volume = np.zeros(32)
    v = teeth.vertices.astype(np.float64)
    for p in polys:
        assert len(set(teeth.tooth[p].tolist())) == 1  # a polygon belongs to one crown
        for k in range(len(p)):
            edges[(p[k], p[(k + 1) % len(p)])] += 1
        c = v[p].mean(axis=0)  # signed volume of the cone from the crown's polygon to the origin
        for k in range(len(p)):
            a, b = v[p[k]], v[p[(k + 1) % len(p)]]
            volume[teeth.tooth[p[0]]] += np.dot(c, np.cross(a, b)) / 6
    # closed and consistently wound: every directed edge once, its reverse once
    assert all(n == 1 for n in edges.values())
    assert all(edges[(b, a)] == 1 for a, b in edges)
    assert (volume > 0).all()  # facing outwards
    # each crown a few tens of cubic millimetres to a few hundred (a person's are 100-600 mm³
    # for the crown alone; these run up to the band's gum end)
    assert (volume > 20e-9).all() and (volume < 2000e-9).all()
    quads = [q for q in assets.faces if (q >= 0).all()]
    for jaw, band in enumerate(teeth.bands):
        b = assets.vertices[band].astype(np.float64)
        mine = v[teeth.jaw == jaw]
        assert mine[:, 2].min() > b[:, 2].min() - 1e-4 and mine[:, 2].max() < b[:, 2].max() + 1e-4
        # seen from above, every corner of a crown is on the band's own quads (to 0.75 mm: the
        # crowns bend along the arch, the quads run straight between its columns)
        inside = np.isin(np.asarray(quads), band).all(axis=1)
        outlines = [assets.vertices[q, :2].astype(np.float32) * 1000
                    for q in np.asarray(quads)[inside]]  # fmt: skip
        for point in mine[:, :2] * 1000:
            best = max(cv2.pointPolygonTest(o, (float(point[0]), float(point[1])), True)
                       for o in outlines)  # fmt: skip
            assert best > -0.75, point


def test_the_crowns_do_not_overlap_and_are_mirror_images(teeth):
    v = teeth.vertices.astype(np.float64)
    for t in range(32):
        if t in (15, 31):
            continue
        a, b = v[teeth.tooth == t], v[teeth.tooth == t + 1]
        # no corner of one crown inside the next one's convex hull
        assert (Delaunay(b).find_simplex(a) < 0).all() and (Delaunay(a).find_simplex(b) < 0).all()
        # yet close: a gap of under a millimetre
        gap = np.min(np.linalg.norm(a[:, None] - b[None], axis=2))
        assert 0 < gap < 0.001
    # the character's right and left crowns mirror each other across x = 0
    for jaw in (0, 1):
        mine = v[teeth.jaw == jaw]
        mirrored = mine * [-1, 1, 1]
        dist = np.min(np.linalg.norm(mirrored[:, None] - mine[None], axis=2), axis=1)
        assert dist.max() < 1e-5


def test_the_crowns_share_the_arch_as_a_persons_widths_do(assets, teeth):
    v = teeth.vertices.astype(np.float64)
    for jaw, name in enumerate(("upper", "lower")):
        widths = np.asarray(CROWN_WIDTHS[name])
        centres = [v[teeth.tooth == t].mean(axis=0) for t in range(16 * jaw, 16 * jaw + 16)]
        # ordered from the character's right (−X) to its left, the central incisors either side
        # of the midline and the third molars at the back
        x = np.array([c[0] for c in centres])
        assert (np.diff(x) > 0).all()
        assert x[7] < 0 < x[8]
        assert centres[0][1] > centres[7][1] + 0.03  # the molars 3 cm behind the incisors
        # the central incisors, at the midline where the arch runs along x: their widths in x
        # against the rest of the half arch, as the table's
        central = v[teeth.tooth == 16 * jaw + 8]
        span = np.ptp(central[:, 0])
        grid = band_grid(assets.faces, teeth.bands[jaw])[0]
        outline = assets.vertices[grid].mean(axis=1)[:, :2].astype(np.float64)
        half_arch = np.linalg.norm(np.diff(outline, axis=0), axis=1).sum() / 2
        share = widths[0] / widths.sum()
        assert span == pytest.approx(share * half_arch, rel=0.15)


def test_follow_moves_the_points_as_the_band_rigidly_moves():
    rng = np.random.default_rng(7)
    mouth = np.array([0, -0.12, 0.65])
    band = rng.normal(0, 0.02, (68, 3)) + mouth
    points = rng.normal(0, 0.015, (200, 3)) + mouth
    turn = Rotation.from_rotvec([np.radians(18), 0.01, -0.02])
    hinge = np.array([0.0, -0.05, 0.70])
    move = lambda p: turn.apply(p - hinge) + hinge + [0.001, -0.002, 0.0005]  # noqa: E731
    got = follow(band, move(band) - band, points)
    np.testing.assert_allclose(points + got, move(points), atol=1e-6)
    # a band that does not move moves nothing, exactly
    assert not follow(band, np.zeros_like(band), points).any()


def test_no_helper_teeth_no_crowns(assets):
    assert build_teeth(assets.vertices, assets.faces, []) is None


@pytest.fixture(scope="module")
def scene(model):
    from facecast.character.scene import character_scene
    from facecast.rig.model import load_rig

    return character_scene(model, load_rig("mhx-panel"), model.shape_names[:52])


def test_the_upper_front_teeth_are_lengthened_and_nothing_else(built, teeth):
    assert SHOW > 0
    kind = np.abs(np.arange(16) - 7.5) - 0.5  # 0 central incisor … 7 third molar, both sides
    for t in range(32):
        a = teeth.vertices[teeth.tooth == t].astype(np.float64)
        b = built.vertices[built.tooth == t].astype(np.float64)
        if t >= 16 or not REACH[int(kind[t])]:
            np.testing.assert_array_equal(a, b)  # the lower teeth and the back teeth as built
            continue
        # the rings (not the two caps, placed from them): down at the edge, by less towards
        # the gum, leaning out (forward)
        drop = (b - a)[:-2]
        h = teeth.height[teeth.tooth == t][:-2]
        np.testing.assert_allclose(-drop[:, 2], SHOW * REACH[int(kind[t])] * (1 - h), atol=1e-6)
        out = np.linalg.norm(drop[:, :2], axis=1)
        np.testing.assert_allclose(out, LEAN * -drop[:, 2], atol=1e-6)
        if t in (7, 8):  # the central incisors lean forward (−Y), all but the gum ring
            assert (drop[h < 1, 1] < -1e-4).all() and not drop[h == 1].any()
    # the same polygons
    np.testing.assert_array_equal(teeth.loops, built.loops)


def test_the_upper_incisors_show_below_the_upper_lip_as_a_persons_do(model, scene):
    """With the lips apart, the upper central incisors' edge sits below the upper lip by about
    what a person's does: 1.9 mm (men) to 3.4 mm (women) on average at rest (Vig & Brundo 1978);
    built flush with their band they hid behind it (0.2 mm)."""
    a = model.assets
    n_body, n_crowns = len(a.body), 32 * 74
    jaw = scene.shape_offsets[scene.shapes.index("jawOpen")].astype(np.float64)
    front = a.vertices[a.parts["teeth"], 1].min()  # the CC0 teeth's front
    moves = np.linalg.norm(jaw[:n_body], axis=1)
    for w in (0.25, 0.5, 1.0):
        p = scene.vertices.astype(np.float64) + w * jaw
        upper = p[-n_crowns:][: n_crowns // 2]
        edge = upper[np.abs(upper[:, 0]) < 0.002, 2].min()
        body = p[:n_body]
        # the midline of the lips in front of the teeth, the upper lip the part the jaw
        # barely moves
        lips = (np.abs(body[:, 0]) < 0.002) & (body[:, 1] < front) & (abs(body[:, 2] - edge) < 0.02)
        upper_lip = lips & (moves < 0.3 * moves[lips].max())
        show = body[upper_lip, 2].min() - edge
        assert 0.0019 <= show <= 0.0034, (w, show)


def test_no_crown_enters_one_of_the_other_jaw(scene):
    """At rest and with each ARKit shape at 1, no upper crown reaches into a lower one's hull,
    nor a lower one into an upper's, but for the sideways jaw shapes at full weight, which slide
    the lower canine under the upper central incisor's lengthened edge, by under 0.6 mm (hidden
    behind it; a person opens the jaw a little to move it so far sideways)."""
    n_crowns = 32 * 74
    rest = scene.vertices[-n_crowns:].astype(np.float64)
    tooth = np.repeat(np.arange(32), 74)  # as built: one crown's vertices after another's
    hulls_checked = 0
    for s in [None, *range(len(scene.shapes))]:
        p = rest if s is None else rest + scene.shape_offsets[s, -n_crowns:]
        crowns = [p[tooth == t] for t in range(32)]
        lo = np.array([c.min(axis=0) for c in crowns])
        hi = np.array([c.max(axis=0) for c in crowns])
        for u in range(16):
            for low in range(16, 32):
                if (lo[u] > hi[low]).any() or (lo[low] > hi[u]).any():
                    continue  # their boxes do not meet
                for a, b in ((crowns[u], crowns[low]), (crowns[low], crowns[u])):
                    hull = ConvexHull(b)
                    inside = (hull.equations[:, :3] @ a.T + hull.equations[:, 3:]).max(axis=0)
                    name = scene.shapes[s] if s is not None else "rest"
                    allowed = 0.0006 if name in ("jawLeft", "jawRight") else 0.0
                    assert inside.min() >= -allowed, name
                    hulls_checked += 1
    assert hulls_checked > 0
