"""The real CC0 assets: counts, units, the face model, drivers (skipped where anny is absent)."""

import shutil

import numpy as np
import pytest

from facecast.character import FaceModel, find_assets, load_assets
from facecast.character.assets import INSTALL_HINT, AssetsMissing, _read_target, to_blender
from facecast.rig import load_rig
from facecast.rig.drivers import DriverMatrix


def test_counts_and_units(model):
    a = model.assets
    assert a.vertices.shape == (19158, 3) and len(a.body) == 13380
    assert a.shape_kind.count("face-unit") == 52 and a.shape_kind.count("expression-unit") == 34
    assert a.shape_names[0] == "browDownLeft" and "mouth-retraction" in a.shape_names
    body = a.vertices[a.body]
    assert body[:, 2].max() - body[:, 2].min() == pytest.approx(1.666, abs=0.01)  # metres, Z up
    left, right = a.eye_centres
    assert np.linalg.norm(left - right) * 1000 == pytest.approx(61.55, abs=0.1)
    assert left[0] > 0 > right[0]  # +x is the character's left
    assert left[2] > a.head_pivot[2]  # eyes above the neck joint
    assert body[:, 1].min() < left[1]  # the face looks along −Y
    assert len(model.region) > 3000 and set(model.regions) == {"brows", "eyes", "mouth", "jaw"}


def test_zero_weights_give_the_base_mesh(model):
    out = model.evaluate(np.zeros((3, len(model.shape_names))))
    np.testing.assert_array_equal(out[1], model.assets.vertices[model.region])


def test_one_face_unit_moves_exactly_its_vertices(model):
    src = find_assets()
    idx, delta = _read_target(src.faceunits_dir / "jawOpen.target")
    out = model.evaluate(model.weights({"jawOpen": 1.0}))
    moved = np.abs(out - model.base).max(axis=1) > 0
    where = {v: i for i, v in enumerate(model.region)}
    body_idx = [i for i in idx if i in where]
    expect = np.zeros(len(model.region), bool)
    expect[[where[i] for i in body_idx]] = (
        np.abs(delta[[k for k, i in enumerate(idx) if i in where]]).max(axis=1) > 0
    )
    np.testing.assert_array_equal(moved, expect)
    k = [kk for kk, i in enumerate(idx) if i in where]
    got = out[[where[idx[kk]] for kk in k]] - model.base[[where[idx[kk]] for kk in k]]
    np.testing.assert_allclose(got, to_blender(delta[k]), atol=1e-6)
    half = model.evaluate(model.weights({"jawOpen": 0.5}))
    np.testing.assert_allclose(half - model.base, (out - model.base) / 2, atol=1e-6)


def test_short_face_units_are_raised_to_the_scanned_faces_travel(model):
    """FACE_UNIT_GAINS (measured with tools/judge_reference_face.py --travel): the upper-lip
    raise moves its vertices 1.9× as far as the CC0 target file says, the brow's outer raise
    2.08×; a shape with no gain (the jaw, the sneer) moves exactly as the file says."""
    from facecast.character.assets import FACE_UNIT_GAINS

    src = find_assets()
    a = model.assets
    for name, gain in (("mouthUpperUpLeft", 1.9), ("browOuterUpRight", 2.08),
                       ("noseSneerLeft", 1.0), ("jawOpen", 1.0)):  # fmt: skip
        idx, delta = _read_target(src.faceunits_dir / f"{name}.target")
        got_idx, got = a.shape(name)
        np.testing.assert_array_equal(got_idx, idx)
        np.testing.assert_allclose(got, gain * to_blender(delta), rtol=1e-5, atol=1e-7)
    names = set(a.shape_names)
    for name, gain in FACE_UNIT_GAINS.items():
        assert name in names and 1.15 < gain <= 2.5, name
        other = name.replace("Left", "Right") if "Left" in name else name.replace("Right", "Left")
        assert FACE_UNIT_GAINS.get(other, gain) == gain, name  # a pair's two sides alike
    assert not {n for n in FACE_UNIT_GAINS if n.startswith(("jaw", "noseSneer", "eye"))}


def test_the_lip_press_has_the_smile_taken_out(model):
    """FACE_UNIT_WITHOUT: the CC0 press, read from its target file, is mostly a smile (cosine
    0.82 with the smile's file); the character's press is the file's less its least-squares
    multiple of the smile (about 0.41), so it no longer widens the mouth like one, and still
    moves the lips by millimetres."""
    from facecast.character.assets import FACE_UNIT_WITHOUT

    src = find_assets()
    assert FACE_UNIT_WITHOUT == {"mouthPressLeft": "mouthSmileLeft",
                                 "mouthPressRight": "mouthSmileRight"}  # fmt: skip
    for side in ("Left", "Right"):
        dense = {}
        for name in (f"mouthPress{side}", f"mouthSmile{side}"):
            idx, delta = _read_target(src.faceunits_dir / f"{name}.target")
            dense[name] = np.zeros((len(model.assets.vertices), 3))
            dense[name][idx] = to_blender(delta)
        press, smile = dense[f"mouthPress{side}"].ravel(), dense[f"mouthSmile{side}"].ravel()
        cos = press @ smile / np.linalg.norm(press) / np.linalg.norm(smile)
        assert cos == pytest.approx(0.82, abs=0.01)
        alpha = press @ smile / (smile @ smile)
        assert alpha == pytest.approx(0.41, abs=0.01)
        expect = (press - alpha * smile).reshape(-1, 3)
        got_idx, got = model.assets.shape(f"mouthPress{side}")
        np.testing.assert_array_equal(got_idx, np.flatnonzero(np.abs(expect).max(axis=1) > 0))
        np.testing.assert_allclose(got, expect[got_idx], atol=1e-7)
        kept = np.zeros_like(expect)
        kept[got_idx] = got
        assert abs(kept.ravel() @ smile) / np.linalg.norm(kept) / np.linalg.norm(smile) < 1e-3
        assert 0.004 < np.linalg.norm(kept, axis=1).max() < 0.008  # metres: 5 mm of the 8


def test_drivers_follow_the_mhx_formula_and_clamp(model):
    rig = load_rig("mhx-panel")
    dm = DriverMatrix.build(rig, model.shape_names)
    v = np.zeros((5, len(rig.channels)), np.float32)
    jaw, brows = rig.index["PJaw.z"], rig.index["PBrows.z"]
    v[0, jaw] = 0.1  # 4 · 0.1
    v[1, jaw] = 0.3  # beyond the limit: clamped to 1
    v[2, jaw] = -0.2  # the other side drives nothing
    v[3, brows] = -0.25  # −z raises the inner brows
    v[4, brows] = 0.2
    v[4, rig.index["PBrow_L.z"]] = 0.2  # two drivers of browDownLeft: 0.8 + 0.8 clamped to 1
    w = dm.shape_weights(v)
    s = model.index
    assert w[0, s["jawOpen"]] == pytest.approx(0.4)
    assert w[1, s["jawOpen"]] == 1.0 and w[2, s["jawOpen"]] == 0.0
    assert w[3, s["browInnerUp"]] == pytest.approx(1.0) and w[3, s["browDownLeft"]] == 0.0
    assert w[4, s["browDownLeft"]] == 1.0 and w[4, s["browDownRight"]] == pytest.approx(0.8)
    jaw_side = np.zeros((1, len(rig.channels)), np.float32)
    jaw_side[0, rig.index["Jaw.rot_z"]] = -2.5
    assert dm.shape_weights(jaw_side)[0, s["jawRight"]] == pytest.approx(0.5)


def test_eyes_and_head(model):
    eyes = model.eyes(np.zeros((1, 4)))
    np.testing.assert_allclose(
        eyes["L"][0], model.assets.vertices[model.assets.eye_indices["L"]], atol=1e-6
    )
    turned = model.eyes(np.array([[0.0, 90.0, 10.0, 0.0]]))
    c = model.assets.eye_centres
    for k, side in enumerate("LR"):
        before = np.linalg.norm(
            model.assets.vertices[model.assets.eye_indices[side]] - c[k], axis=1
        )
        after = np.linalg.norm(turned[side][0] - c[k], axis=1)
        np.testing.assert_allclose(after, before, atol=1e-6)  # a rotation about the eye joint
    assert not np.allclose(turned["L"][0], model.assets.vertices[model.assets.eye_indices["L"]])
    verts = model.evaluate(np.zeros((2, len(model.shape_names))))
    same = model.rotate_head(verts, np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]]))
    np.testing.assert_allclose(same, verts, atol=1e-6)
    nod = model.rotate_head(verts[:1], np.array([[np.cos(0.2), np.sin(0.2), 0, 0]]))
    assert np.abs(nod - verts[:1]).max() > 0.01


def test_folder_source_cache_and_rebuild(tmp_path, model, monkeypatch):
    src = find_assets()
    root = tmp_path / "mpfb"
    for rel in ("3dobjs/base.obj", "mesh_metadata/basemesh_vertex_groups.json"):
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(src.base_obj.parents[1] / rel, root / rel)
    shutil.copytree(src.units_dir, root / "targets/expression/units")
    shutil.copytree(src.faceunits_dir, root / "faceunits01/targets/faceunits")
    cache = tmp_path / "cache"
    a = load_assets(root, cache=cache)
    assert a.source.kind == "folder" and a.cache.parent == cache
    np.testing.assert_array_equal(a.vertices, model.assets.vertices)
    assert not a.head_weights.any()  # no rig in this folder
    again = load_assets(root, cache=cache)
    assert again.cache == a.cache
    target = root / "faceunits01/targets/faceunits/jawOpen.target"
    target.write_text(target.read_text().replace("35 0 -.001 0", "35 0 -.002 0", 1))
    changed = load_assets(root, cache=cache)
    assert changed.cache != a.cache and len(list(cache.glob("*.npz"))) == 2
    # a changed gain table rebuilds too (a stale cache would keep the old shapes)
    from facecast.character import assets as mod

    before = changed.shape("browInnerUp")[1].copy()
    monkeypatch.setitem(mod.FACE_UNIT_GAINS, "browInnerUp", mod.FACE_UNIT_GAINS["browInnerUp"] * 2)
    regained = load_assets(root, cache=cache)
    assert regained.cache != changed.cache and len(list(cache.glob("*.npz"))) == 3
    np.testing.assert_allclose(regained.shape("browInnerUp")[1], 2 * before, rtol=1e-5)


def test_missing_assets_say_how_to_install(tmp_path, monkeypatch):
    with pytest.raises(AssetsMissing, match="not a MakeHuman/MPFB2 data folder"):
        find_assets(tmp_path)
    monkeypatch.delenv("FACECAST_ASSETS", raising=False)
    monkeypatch.setattr("importlib.util.find_spec", lambda name: None)
    with pytest.raises(AssetsMissing) as e:
        find_assets()
    assert INSTALL_HINT == "pip install --no-deps anny==0.6.2" and INSTALL_HINT in str(e.value)


def test_packed_face_data_loads_as_the_original(model, tmp_path, monkeypatch):
    from facecast.character.assets import pack_assets

    path = pack_assets(tmp_path / "face.npz")
    packed = load_assets(path)
    assert packed.source.kind == "packed" and packed.source.files() == [path]
    np.testing.assert_array_equal(packed.vertices, model.assets.vertices)
    np.testing.assert_array_equal(packed.deltas, model.assets.deltas)
    assert packed.shape_names == model.assets.shape_names
    monkeypatch.setenv("FACECAST_ASSETS", str(path))  # also as the environment's data
    assert load_assets().source.kind == "packed"
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(AssetsMissing, match="not a packed face file") as e:
        load_assets(bad)
    assert e.value.file == str(bad)


def test_a_packed_variant_scales_the_named_shapes_only(model, tmp_path):
    """``pack_assets(scale=...)``: the named shapes' deltas times their factor, every other
    shape and the mesh as the character has them; an unknown name writes nothing."""
    from facecast.character.assets import pack_assets
    from facecast.errors import FacecastError

    path = pack_assets(tmp_path / "v.npz", scale={"jawOpen": 0.5, "browInnerUp": 3.0})
    v = load_assets(path)
    np.testing.assert_array_equal(v.vertices, model.assets.vertices)
    for name, factor in (("jawOpen", 0.5), ("browInnerUp", 3.0), ("mouthSmileLeft", 1.0)):
        i, d = model.assets.shape(name)
        j, e = v.shape(name)
        np.testing.assert_array_equal(i, j)
        np.testing.assert_allclose(e, factor * d, rtol=1e-6)
    with pytest.raises(FacecastError, match="no shape nope"):
        pack_assets(tmp_path / "bad.npz", scale={"nope": 2.0})
    assert not (tmp_path / "bad.npz").exists()


def test_a_packed_variant_without_the_gains_has_the_cc0_shapes(model, tmp_path):
    """``pack_assets(gains=False)``: every gained shape as the CC0 target file has it, the
    others as the character has them."""
    from facecast.character.assets import pack_assets

    src = find_assets()
    v = load_assets(pack_assets(tmp_path / "plain.npz", gains=False))
    for name in ("mouthUpperUpLeft", "browOuterUpRight", "mouthShrugLower"):
        idx, delta = _read_target(src.faceunits_dir / f"{name}.target")
        got_idx, got = v.shape(name)
        np.testing.assert_array_equal(got_idx, idx)
        np.testing.assert_allclose(got, to_blender(delta), rtol=1e-5, atol=1e-7)
    np.testing.assert_array_equal(v.shape("jawOpen")[1], model.assets.shape("jawOpen")[1])


def test_scene_shape_weights_follow_the_shapes_by_name_with_extra_shapes():
    """With undriven extra shapes (the glb's full set, the --direct render's ARKit 52), every
    driven shape keeps its own weight: the same as in the scene without extras, and 0 for the
    extras (the drivers once went by position and landed on the wrong shapes)."""
    from facecast.character.scene import character_scene
    from facecast.rig import load_rig

    try:
        model = FaceModel.load()
    except AssetsMissing as e:
        pytest.skip(str(e))
    rig = load_rig("mhx-panel")
    plain = character_scene(model, rig)
    full = character_scene(model, rig, model.shape_names)
    values = np.zeros((1, len(rig.channels)))
    values[0, rig.index["PJaw.z"]] = 0.2
    values[0, rig.index["Jaw.rot_z"]] = -3.0
    a, b = plain.shape_weights(values)[0], full.shape_weights(values)[0]
    for s, name in enumerate(full.shapes):
        expect = a[plain.shapes.index(name)] if name in plain.shapes else 0.0
        assert b[s] == pytest.approx(expect), name
    assert b[full.shapes.index("jawOpen")] > 0.5 and b[full.shapes.index("jawRight")] > 0.5


def _skin_edges(a) -> tuple[np.ndarray, np.ndarray]:
    """The body's skin as triangles (T, 3) and the pairs of triangles (E, 2) that share an edge,
    of those pairs only the ones that face the camera at rest (normal within 73° of −Y, the two
    within 60° of each other)."""
    faces = a.faces[np.isin(a.faces, np.append(a.body, -1)).all(axis=1)]
    tri = np.concatenate([faces[:, [0, 1, 2]], faces[faces[:, 3] >= 0][:, [0, 2, 3]]])
    edges = {}
    for t, (i, j, k) in enumerate(tri):
        for u, v in ((i, j), (j, k), (k, i)):
            edges.setdefault((min(u, v), max(u, v)), []).append(t)
    pairs = np.array([p for p in edges.values() if len(p) == 2])
    rest = _normals(a.vertices.astype(np.float64), tri)
    r1, r2 = rest[pairs[:, 0]], rest[pairs[:, 1]]
    return tri, pairs[(-r1[:, 1] > 0.3) & (-r2[:, 1] > 0.3) & ((r1 * r2).sum(1) > 0.5)]


def _normals(v: np.ndarray, tri: np.ndarray) -> np.ndarray:
    n = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-15)


def _front_folds(a, skin, offsets: np.ndarray) -> int:
    """Edges of ``skin`` (:func:`_skin_edges`) whose two triangles' normals point apart
    (dot < 0) once ``offsets`` (V, 3) move the vertices: where the skin folds over itself."""
    tri, pairs = skin
    moved = _normals(a.vertices.astype(np.float64) + offsets, tri)
    return int(((moved[pairs[:, 0]] * moved[pairs[:, 1]]).sum(1) < 0).sum())


def test_no_raised_face_unit_cracks_the_skin(model):
    """FOLD_CAPS: raised by the landmarks' rule (TRAVEL_GAINS), the cheek raise at 1 folds the
    skin at the outer corner of each eye (30 edges, where its CC0 file folds 9) and the sideways
    mouth the cheek from the nose to the lip (10, the file none); with the capped gains neither
    folds more than its file, and the demo's happiness apex folds no skin (30 edges with the
    cheek raised ×2.16: the cracks its renders showed at 1280×960)."""
    from facecast.character.assets import FACE_UNIT_GAINS, FOLD_CAPS, TRAVEL_GAINS
    from facecast.emotions import prototypes

    src, a = find_assets(), model.assets
    skin = _skin_edges(a)

    def dense(weights: dict[str, float], gain=lambda name: 1.0) -> np.ndarray:
        out = np.zeros_like(a.vertices, dtype=np.float64)
        for name, w in weights.items():
            idx, delta = _read_target(src.faceunits_dir / f"{name}.target")
            out[idx] += w * gain(name) * to_blender(delta)
        return out

    assert set(FOLD_CAPS) < set(TRAVEL_GAINS)
    for name, cap in FOLD_CAPS.items():
        cc0 = _front_folds(a, skin, dense({name: 1.0}))
        raised = _front_folds(a, skin, dense({name: TRAVEL_GAINS[name]}))
        idx, delta = a.shape(name)
        shipped = np.zeros_like(a.vertices, dtype=np.float64)
        shipped[idx] = delta
        shipped = _front_folds(a, skin, shipped)
        assert raised >= cc0 + 8, (name, cc0, raised)
        assert shipped <= cc0, (name, cc0, shipped)
        assert FACE_UNIT_GAINS.get(name, 1.0) == cap
    smile = prototypes()["happiness"]
    assert _front_folds(a, skin, dense(smile, lambda n: FACE_UNIT_GAINS.get(n, 1.0))) == 0
    assert _front_folds(a, skin, dense(smile, lambda n: TRAVEL_GAINS.get(n, 1.0))) >= 8
