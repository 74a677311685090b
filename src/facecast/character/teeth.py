"""Teeth, one by one, built inside the hm08 helper teeth (no ``bpy``).

The CC0 helper teeth are one smooth band per jaw: a strip of 16 × 3 quads following the dental
arch, its rows the labial side at the gum, the labial face, the biting edge and the lingual side.
Seen at a turned head, or close, it shows as a white slab. :func:`build_teeth` fills each band
with sixteen crowns (central and lateral incisor, canine, two premolars, three molars each side),
their widths in proportion to a person's average crown widths, scaled to fill the band's arch,
each a rounded section lofted from the biting edge to the gum and bent along the arch, inside the
band's volume: gaps open between them where a person's do (the embrasures at the biting edge),
and the dark of the mouth shows through. The band's edge is level with the lips' closing line;
the upper incisors (and a little the canines) are lengthened past it, leaning out, so that they
show below the upper lip when the lips part and overlap the lower ones in front, as a person's
do (``SHOW``).

The crowns move with their band: :func:`follow` fits, for every shape, the affine map that takes
the band's rest positions to its moved ones (least squares, exact for a rigid motion) and applies
it to the crowns, so the lower teeth open with the jaw as the band does. (The CC0 ``jawOpen``
bends the lower band itself by a little over a millimetre; the crowns, moved by one map, bend no
more than that.)
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from facecast.errors import DataFileError

__all__ = ["CROWN_WIDTHS", "REACH", "SHOW", "Teeth", "band_grid", "build_teeth", "follow"]

#: Mean mesiodistal crown widths (mm), central incisor → third molar, of the permanent maxillary
#: and mandibular teeth (Ash & Nelson, *Wheeler's Dental Anatomy, Physiology and Occlusion*, the
#: table of tooth measurements): their proportions set each crown's share of its band's arch.
CROWN_WIDTHS = {
    "upper": (8.5, 6.5, 7.5, 7.0, 6.5, 10.0, 9.0, 8.5),
    "lower": (5.0, 5.5, 7.0, 7.0, 7.0, 11.0, 10.5, 10.0),
}
#: Heights along a crown (0: biting edge, 1: gum) of its rings, and at each the crown's width
#: (along the arch) and thickness (labial to lingual) as fractions of its full width and of the
#: band's thickness: rounded at the edge, narrowing at the neck; the incisors thin to a blade at
#: the edge, the molars stay thick.
LEVELS = np.array([0.04, 0.1, 0.2, 0.4, 0.7, 1.0])
WIDTH = np.array([0.86, 0.96, 1.0, 1.0, 0.93, 0.82])
THICK_FRONT = np.array([0.5, 0.7, 0.85, 0.95, 0.95, 0.9])
THICK_BACK = np.array([0.8, 0.9, 0.95, 0.95, 0.95, 0.9])
#: Each crown's share of the arch that it fills; the rest is the gap at its widest.
FILL = 0.97
#: How far the upper front teeth reach below their band's biting edge (m), leaning out as they
#: go (``LEAN`` of the drop, labially), and each kind's share of it (central incisor … third
#: molar). The band's edge is level with the lips' closing line, so its teeth stay hidden behind
#: the upper lip when the jaw drops; a person's upper incisors show below the relaxed upper lip
#: by 1.9 mm (men) to 3.4 mm (women) on average (Vig & Brundo 1978, *J. Prosthet. Dent.*
#: 39(5)), and overlap the lower incisors in front (the overbite). Lengthened from the edge,
#: the gum end kept; the back teeth, which meet their opposites, not at all.
SHOW = 0.0025
LEAN = 0.5
REACH = (1.0, 0.9, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0)
SEGMENTS = 12  # corners of a crown's section
SQUARENESS = 4.0  # superellipse exponent of the section (2: an ellipse)


@dataclass(frozen=True)
class Teeth:
    """The crowns of both jaws as one mesh.

    Attributes
    ----------
    vertices : (T, 3) float32, metres
    loops, loop_start, loop_total : polygon corners (into ``vertices``), each polygon's first
        corner and corner count, wound outwards
    jaw : (T,) int8 — 0 for the upper teeth, 1 for the lower
    height : (T,) float32 — each vertex's place from the biting edge (0) to the gum (1)
    tooth : (T,) int16 — which crown (0–15 upper, 16–31 lower, from the character's right)
    bands : ((N,) int64, (N,) int64) — the hm08 vertex numbers of the upper and lower band
    """

    vertices: np.ndarray
    loops: np.ndarray
    loop_start: np.ndarray
    loop_total: np.ndarray
    jaw: np.ndarray
    height: np.ndarray
    tooth: np.ndarray
    bands: tuple[np.ndarray, np.ndarray]


def band_grid(faces: np.ndarray, index: np.ndarray) -> list[np.ndarray]:
    """The helper teeth's bands as vertex grids: for each connected strip of quads among the
    vertices ``index``, a (columns, rows) array of hm08 vertex numbers, columns along the arch
    (from one end to the other) and rows across the strip, from one long boundary to the other.

    Raises
    ------
    DataFileError
        A strip is not a grid of quads (not hm08's helper teeth).
    """
    inside = np.zeros(int(max(faces.max(), index.max())) + 1, bool)
    inside[index] = True
    among = faces[(inside[np.maximum(faces, 0)] | (faces < 0)).all(axis=1)]
    if any((q < 0).any() for q in among):
        raise DataFileError("the helper teeth are not a strip of quads (a triangle among them)")
    quads = [tuple(int(i) for i in q) for q in among]
    of_vertex = defaultdict(list)
    for f, q in enumerate(quads):
        for i in q:
            of_vertex[i].append(f)
    edge_faces = defaultdict(list)
    for f, q in enumerate(quads):
        for k in range(4):
            edge_faces[frozenset((q[k], q[(k + 1) % 4]))].append(f)
    boundary = defaultdict(list)
    for e, fs in edge_faces.items():
        if len(fs) == 1:
            x, y = tuple(e)
            boundary[x].append(y)
            boundary[y].append(x)
    corners = {i for i, fs in of_vertex.items() if len(fs) == 1}
    grids, seen = [], set()
    for start in sorted(corners):
        if start in seen:
            continue
        # the two boundary paths from this corner: the shorter runs across the strip's end
        paths = []
        for nxt in boundary[start]:
            path = [start, nxt]
            while path[-1] not in corners:
                path.append(next(n for n in boundary[path[-1]] if n != path[-2]))
            paths.append(path)
        if len(paths) != 2:
            raise DataFileError("the helper teeth are not a strip of quads")
        column = min(paths, key=len)
        columns, used = [column], set()
        while True:
            nxt = []
            for a, b in pairwise(column):
                fs = [f for f in edge_faces[frozenset((a, b))] if f not in used]
                if not fs:
                    break
                used.add(fs[0])
                q = quads[fs[0]]
                ka = q.index(a)
                # in a quad the corners opposite a and b across the strip are a's and b's
                # neighbours that are not each other
                na = q[(ka + 1) % 4] if q[(ka + 1) % 4] != b else q[(ka - 1) % 4]
                nb = q[(ka + 2) % 4]
                nxt += [na, nb] if not nxt else [nb]
                if nxt[-2] != na:
                    raise DataFileError("the helper teeth are not a strip of quads")
            if len(nxt) != len(column):
                break
            columns.append(nxt)
            column = nxt
        grid = np.asarray(columns, np.int64)
        seen |= set(grid.ravel().tolist())
        grids.append(grid)
    cells = sum((len(g) - 1) * (g.shape[1] - 1) for g in grids)
    if cells != len(quads) or len(seen) != len(set(index.tolist())):
        raise DataFileError("the helper teeth are not a strip of quads (the quads do not tile it)")
    return grids


def _frame(grid: np.ndarray, v: np.ndarray, upper: bool) -> dict:
    """Per column of a band, its section as two chains of points (C, k, 3), m: the labial one
    from the biting edge over the labial face to the gum, the lingual one from the edge to the
    lingual side."""
    p = v[grid]  # (C, R, 3)
    mid = len(grid) // 2
    # which row is which, read at the middle column: the edge is the lowest (upper jaw) or
    # highest (lower jaw); of the two long boundaries the labial one is the farther forward
    edge_row = int(np.argmin(p[mid, :, 2]) if upper else np.argmax(p[mid, :, 2]))
    ends = (0, grid.shape[1] - 1)
    labial_row = min(ends, key=lambda r: p[mid, r, 1])
    lingual_row = ends[1] if labial_row == ends[0] else ends[0]
    face = [r for r in range(grid.shape[1]) if r not in (edge_row, labial_row, lingual_row)]
    return {"labial": p[:, [edge_row, *face, labial_row]], "lingual": p[:, [edge_row, lingual_row]]}


def _at(frame: dict, s_cols: np.ndarray, s: np.ndarray) -> dict:
    """The chains at arch positions ``s`` (linear between columns): {name: (len(s), k, 3)}."""
    s = np.clip(s, s_cols[0], s_cols[-1])
    i = np.clip(np.searchsorted(s_cols, s) - 1, 0, len(s_cols) - 2)
    t = ((s - s_cols[i]) / (s_cols[i + 1] - s_cols[i]))[:, None, None]
    return {name: (1 - t) * chain[i] + t * chain[i + 1] for name, chain in frame.items()}


def _along(chains: np.ndarray, h: float) -> np.ndarray:
    """The points (N, 3) a fraction ``h`` of the way along each of ``chains`` (N, k, 3)."""
    step = np.linalg.norm(np.diff(chains, axis=1), axis=2)
    cum = np.concatenate([np.zeros((len(chains), 1)), np.cumsum(step, axis=1)], axis=1)
    goal = h * cum[:, -1]
    i = np.clip((cum <= goal[:, None]).sum(axis=1) - 1, 0, step.shape[1] - 1)
    rows = np.arange(len(chains))
    t = ((goal - cum[rows, i]) / np.maximum(step[rows, i], 1e-12))[:, None]
    return (1 - t) * chains[rows, i] + t * chains[rows, i + 1]


def _crowns(grid: np.ndarray, v: np.ndarray, upper: bool, first: int):
    """The sixteen crowns of one band: vertices, polygons (lists of local vertex numbers) and
    per vertex the height fraction and tooth number."""
    frame = _frame(grid, v, upper)
    step = np.linalg.norm(np.diff(frame["labial"][:, 0, :2], axis=0), axis=1)  # along the edge
    s_cols = np.concatenate([[0.0], np.cumsum(step)])
    half = s_cols[-1] / 2
    s_cols -= half  # 0 at the midline
    widths = np.asarray(CROWN_WIDTHS["upper" if upper else "lower"], np.float64)
    widths *= half / widths.sum()
    starts = np.concatenate([[0.0], np.cumsum(widths)[:-1]])
    centres = np.concatenate([-(starts + widths / 2)[::-1], starts + widths / 2])
    width = np.concatenate([widths[::-1], widths])
    kind = np.concatenate([np.arange(8)[::-1], np.arange(8)])  # 0 central incisor … 7 molar
    phi = np.linspace(0.0, 2 * np.pi, SEGMENTS, endpoint=False)
    c, s = np.cos(phi), np.sin(phi)
    su = np.sign(c) * np.abs(c) ** (2 / SQUARENESS)  # the superellipse |u|^n + |w|^n = 1
    sw = np.sign(s) * np.abs(s) ** (2 / SQUARENESS)
    verts, polys, heights, teeth = [], [], [], []
    for t, (centre, w, k) in enumerate(zip(centres, width, kind, strict=True)):
        back = min(k / 3.0, 1.0)  # incisors thin at the edge, premolars and molars thick
        thick = (1 - back) * THICK_FRONT + back * THICK_BACK
        base, mine = len(verts), len(polys)
        for level, h in enumerate(LEVELS):
            u = centre + su * (FILL * w / 2) * WIDTH[level]
            f = _at(frame, s_cols, u)
            # the section runs across the band, from its lingual chain to its labial chain at
            # this height, narrowed about its middle by the crown's thickness
            labial, lingual = _along(f["labial"], h), _along(f["lingual"], h)
            across = (1 + sw * thick[level]) / 2  # 0 lingual … 1 labial
            ring = lingual + across[:, None] * (labial - lingual)
            if upper and REACH[k]:
                out = (labial - lingual).mean(axis=0) * [1, 1, 0]
                drop = SHOW * REACH[k] * (1 - h)
                ring += drop * (LEAN * out / np.linalg.norm(out) - [0, 0, 1])
            verts += ring.tolist()
            heights += [h] * SEGMENTS
            if level:
                r0, r1 = base + (level - 1) * SEGMENTS, base + level * SEGMENTS
                for j in range(SEGMENTS):
                    j1 = (j + 1) % SEGMENTS
                    polys.append([r0 + j, r0 + j1, r1 + j1, r1 + j])
        # caps: the biting edge rounded past the first ring (the canine's to a cusp), the gum
        # end closed flat
        ring0 = np.asarray(verts[base : base + SEGMENTS]).mean(axis=0)
        ring1 = np.asarray(verts[base + SEGMENTS : base + 2 * SEGMENTS]).mean(axis=0)
        cap_edge = ring0.copy()
        cap_edge[2] += (ring0[2] - ring1[2]) * (1.5 if k == 2 else 0.5)
        cap_gum = np.asarray(verts[base + (len(LEVELS) - 1) * SEGMENTS :]).mean(axis=0)
        e, g = len(verts), len(verts) + 1
        verts += [cap_edge.tolist(), cap_gum.tolist()]
        heights += [0.0, 1.0]
        last = base + (len(LEVELS) - 1) * SEGMENTS
        for j in range(SEGMENTS):
            j1 = (j + 1) % SEGMENTS
            polys.append([base + j1, base + j, e])
            polys.append([last + j, last + j1, g])
        teeth += [first + t] * (len(verts) - base)
        if _volume(np.asarray(verts), polys[mine:]) < 0:  # wound inwards: turn its faces
            polys[mine:] = [p[::-1] for p in polys[mine:]]
    return np.asarray(verts), polys, np.asarray(heights), np.asarray(teeth)


def _volume(v: np.ndarray, polys: list) -> float:
    """The signed volume the polygons enclose (positive when they face outwards)."""
    fan = np.array([[p[0], p[k], p[k + 1]] for p in polys for k in range(1, len(p) - 1)])
    corner = np.cross(v[fan[:, 1]], v[fan[:, 2]])
    return float(np.einsum("ij,ij->i", v[fan[:, 0]], corner).sum() / 6)


def build_teeth(vertices: np.ndarray, faces: np.ndarray, teeth_index) -> Teeth | None:
    """Sixteen crowns in each band of the helper teeth ``teeth_index`` (hm08 vertex numbers)
    of the base mesh ``vertices``/``faces``; None without helper teeth."""
    teeth_index = np.asarray(teeth_index, np.int64)
    if teeth_index.size == 0:
        return None
    v = np.asarray(vertices, np.float64)
    grids = band_grid(np.asarray(faces), teeth_index)
    if len(grids) != 2:
        raise DataFileError(f"the helper teeth have {len(grids)} bands, not 2")
    grids.sort(key=lambda g: -v[g, 2].mean())  # upper first
    # columns from the character's right (−X) to its left
    grids = [g if v[g[0], 0].mean() < v[g[-1], 0].mean() else g[::-1] for g in grids]
    parts, count = [], 0
    for jaw, grid in enumerate(grids):
        verts, polys, h, tooth = _crowns(grid, v, jaw == 0, 16 * jaw)
        parts.append((verts, [np.asarray(p) + count for p in polys], h, tooth, jaw))
        count += len(verts)
    polys = [p for part in parts for p in part[1]]
    total = np.array([len(p) for p in polys], np.int32)
    return Teeth(
        vertices=np.concatenate([p[0] for p in parts]).astype(np.float32),
        loops=np.concatenate(polys).astype(np.int32),
        loop_start=np.concatenate([[0], np.cumsum(total)[:-1]]).astype(np.int32),
        loop_total=total,
        jaw=np.concatenate([np.full(len(p[0]), p[4], np.int8) for p in parts]),
        height=np.concatenate([p[2] for p in parts]).astype(np.float32),
        tooth=np.concatenate([p[3] for p in parts]).astype(np.int16),
        bands=(np.unique(grids[0]), np.unique(grids[1])),
    )


def follow(band_rest: np.ndarray, band_offsets: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Offsets (P, 3) that move ``points`` (P, 3) as the band whose rest positions
    ``band_rest`` (N, 3) a shape moves by ``band_offsets`` (N, 3): the least-squares affine map
    from the band's rest to its moved positions, applied to the points (zero where the band
    does not move)."""
    d = np.asarray(band_offsets, np.float64)
    if not d.any():
        return np.zeros((len(points), 3), np.float32)
    x = np.column_stack([band_rest, np.ones(len(band_rest))]).astype(np.float64)
    a, *_ = np.linalg.lstsq(x, d, rcond=None)  # (4, 3): the map's change from the identity
    return (np.column_stack([points, np.ones(len(points))]) @ a).astype(np.float32)
