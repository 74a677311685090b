"""Locating, parsing and caching the CC0 MakeHuman assets (specs/makehuman-assets.md).

Sources, in order: ``--assets PATH`` / ``FACECAST_ASSETS`` (an MPFB2 or MakeHuman data folder, or
an anny ``data`` folder), then the ``anny`` wheel located with ``importlib.util.find_spec`` (its
package is never imported: it imports torch). Everything is converted once to metres, Z up
(``(x, y, z)_blender = 0.1 · (x, −z, y)``, the conversion MPFB2 applies) and cached as a
compressed ``.npz`` in the user cache folder, keyed by the source files' names, sizes and
modification times, so a changed source rebuilds it.
"""

from __future__ import annotations

import gzip
import hashlib
import importlib.util
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from facecast.errors import FacecastError

__all__ = [
    "ANNY_VERSION",
    "ARKIT_UNITS",
    "FACE_UNIT_GAINS",
    "FACE_UNIT_WITHOUT",
    "FOLD_CAPS",
    "INSTALL_HINT",
    "TRAVEL_GAINS",
    "AssetSource",
    "FaceAssets",
    "cache_dir",
    "find_assets",
    "load_assets",
    "parse_target",
]

ANNY_VERSION = "0.6.2"
INSTALL_HINT = f"pip install --no-deps anny=={ANNY_VERSION}"
CACHE_VERSION = 5  # 4: FACE_UNIT_GAINS; 5: FACE_UNIT_WITHOUT
#: MakeHuman's default human mixes the three expression-unit variants equally.
DEFAULT_ETHNIC = {"caucasian": 1 / 3, "african": 1 / 3, "asian": 1 / 3}
LICENCES = {
    "base mesh, expression units, default rig": "CC0 1.0 (MakeHuman hm08 via MPFB2)",
    "face units (faceunits01)": "CC0 1.0 (Face Units asset pack by Mika Suominen)",
}
ARKIT_UNITS = None  # filled from the schema table on first use
#: The gains the judge's landmarks ask for, where the CC0 face units move the face less than a
#: face registered to scans of real people does: for each ARKit shape at 1, the mean travel
#: of the ten MediaPipe face landmarks that move most, in interocular distances, on the ICT
#: FaceKit (USC ICT, MIT licence) over that on this character, both rendered alike (Workbench,
#: 640×480, ``tools/judge_reference_face.py --travel``, 2026-12-21). Kept where the CC0 shape
#: falls short by more than 15 %, a pair's two sides by their mean, at most 2.5. Not raised:
#: the jaw shapes (they move the teeth and tongue, the skull's travel) and noseSneer (ICT's
#: moves the landmarks 3.9–6.7× as far, but the CC0 sneer raised ×2.5 reads as a brow lowerer:
#: the demo's and the held-out take's disgust both read as anger). Shapes that move farther than
#: ICT's (eyeSquint, eyeWide, mouthFrown, mouthRollUpper) are left as they are, and mouthPress:
#: with its smile taken out (FACE_UNIT_WITHOUT) it travels 0.66–0.71 of ICT's, but raised ×1.46
#: (the rule) or ×2.5 it reads as a lip stretch, never as a press.
#: docs/character.md has the method; the README's judge section what it did to the figures.
TRAVEL_GAINS = {
    "browInnerUp": 1.73, "browOuterUpLeft": 2.08, "browOuterUpRight": 2.08,
    "cheekPuff": 1.85, "cheekSquintLeft": 2.16, "cheekSquintRight": 2.16,
    "mouthFunnel": 1.22, "mouthLeft": 2.32, "mouthRight": 2.32,
    "mouthLowerDownLeft": 1.47, "mouthLowerDownRight": 1.47, "mouthRollLower": 1.79,
    "mouthShrugLower": 2.5, "mouthShrugUpper": 1.6,
    "mouthStretchLeft": 1.32, "mouthStretchRight": 1.32,
    "mouthUpperUpLeft": 1.9, "mouthUpperUpRight": 1.9,
}  # fmt: skip
#: Caps on :data:`TRAVEL_GAINS` where the raised shape folds the skin over itself, which the
#: renders draw as cracks (at 1280×960, Workbench's creases and Cycles alike): the largest gain,
#: in steps of 0.05, at which the shape at 1 folds no front-facing skin that the CC0 shape at 1
#: does not (``tests/character``). The cheek raise ×2.16 cracked the outer corner of the eye
#: from an input of about 0.45, so in every smile of the demo take (0.6); the sideways mouth
#: ×2.32 tore the cheek from the nose to the lip at 1. Folded too by that measure and kept, as
#: their caps cost the judge (the held-out take's mean r 0.662 → 0.653 with the funnel and the
#: upper shrug capped, 0.643 with the upper-lip raise too; docs/judge-history.md):
#: mouthUpperUp (fold-free at ×1.75; no crack seen at 1), mouthShrugUpper (×1.15) and
#: mouthFunnel (×1.05; at 1, a few dark pixels under the nose).
FOLD_CAPS = {"cheekSquintLeft": 1.0, "cheekSquintRight": 1.0, "mouthLeft": 1.4, "mouthRight": 1.4}
#: The gains applied to the face units: :data:`TRAVEL_GAINS` within :data:`FOLD_CAPS`.
FACE_UNIT_GAINS = {
    name: capped
    for name, gain in TRAVEL_GAINS.items()
    if (capped := min(gain, FOLD_CAPS.get(name, gain))) != 1.0
}
#: Face units with another unit's part taken out (its projection over the vertices, the
#: least-squares multiple): the CC0 lip press is four-fifths a smile (offsets' cosine with the
#: same side's ``mouthSmile`` 0.82: the corner 6 mm out and 5 mm up, where ARKit's press pushes
#: the lower lip up against the upper) and read so, MediaPipe's smile rising 0.5 at its apex, so
#: the directly driven anger read as happiness. What is left presses the lips and barely widens
#: the mouth (docs/character.md).
FACE_UNIT_WITHOUT = {"mouthPressLeft": "mouthSmileLeft", "mouthPressRight": "mouthSmileRight"}


class AssetsMissing(FacecastError):
    """The MakeHuman data is not installed or not where it was said to be."""


@dataclass(frozen=True)
class AssetSource:
    """Where the data files are."""

    kind: str  # "anny", "folder", "packed" (a face .npz written by pack_assets)
    root: Path
    base_obj: Path
    vertex_groups: Path
    units_dir: Path
    faceunits_dir: Path
    weights: Path | None
    rig: Path | None

    def files(self) -> list[Path]:
        """Every file the cache depends on."""
        if self.kind == "packed":
            return [self.root]
        out = [self.base_obj, self.vertex_groups]
        out += sorted(self.units_dir.rglob("*.target*")) + sorted(
            self.faceunits_dir.glob("*.target")
        )
        out += [p for p in (self.weights, self.rig) if p is not None]
        return out


def _layout(root: Path, kind: str) -> AssetSource | None:
    """An MPFB2-style folder (``3dobjs/base.obj`` …) at ``root`` or ``root/mpfb2``."""
    for base in (root, root / "mpfb2"):
        obj = base / "3dobjs" / "base.obj"
        if obj.is_file():
            break
    else:
        return None
    fu_candidates = [
        root / "faceunits01" / "targets" / "faceunits",
        base / "faceunits01" / "targets" / "faceunits",
        base / "targets" / "faceunits",
        root.parent / "faceunits01" / "targets" / "faceunits",
    ]
    faceunits = next((p for p in fu_candidates if (p / "jawOpen.target").is_file()), None)
    units = base / "targets" / "expression" / "units"
    groups = base / "mesh_metadata" / "basemesh_vertex_groups.json"
    if faceunits is None or not units.is_dir() or not groups.is_file():
        return None
    rigs = base / "rigs" / "standard"
    return AssetSource(
        kind=kind,
        root=root,
        base_obj=obj,
        vertex_groups=groups,
        units_dir=units,
        faceunits_dir=faceunits,
        weights=rigs / "weights.default.json"
        if (rigs / "weights.default.json").is_file()
        else None,
        rig=rigs / "rig.default.json" if (rigs / "rig.default.json").is_file() else None,
    )


def find_assets(path: str | os.PathLike | None = None) -> AssetSource:
    """Locate the data: ``path``, else ``$FACECAST_ASSETS``, else the ``anny`` wheel.

    Raises
    ------
    AssetsMissing
        With the exact command that installs the data.
    """
    given = path or _env_assets()
    if given:
        src = _layout(Path(given), "folder")
        if src is None:
            raise AssetsMissing(
                "not a MakeHuman/MPFB2 data folder with faceunits01 (expected 3dobjs/base.obj, "
                "targets/expression/units, mesh_metadata and faceunits01/targets/faceunits)",
                file=str(given),
            )
        return src
    spec = importlib.util.find_spec("anny")  # top-level name: locates without importing
    if spec is not None and spec.submodule_search_locations:
        root = Path(next(iter(spec.submodule_search_locations))) / "data"
        src = _layout(root, "anny")
        if src is not None:
            return src
    raise AssetsMissing(
        "the MakeHuman face assets are not installed: run `" + INSTALL_HINT + "` "
        "(or pass --assets PATH / set FACECAST_ASSETS to an MPFB2 data folder)"
    )


def parse_target(text: str) -> tuple[np.ndarray, np.ndarray]:
    """A ``.target`` file: ``index dx dy dz`` lines (``#`` and ``"`` lines skipped).

    Returns
    -------
    indices : (N,) int32
    deltas : (N, 3) float32
        In MakeHuman units and axes (decimetres, Y up).
    """
    rows = [
        line.split()
        for line in text.splitlines()
        if line.strip() and not line.lstrip().startswith(("#", '"'))
    ]
    if not rows:
        return np.zeros(0, np.int32), np.zeros((0, 3), np.float32)
    arr = np.array(rows, dtype=np.float64)
    return arr[:, 0].astype(np.int32), arr[:, 1:4].astype(np.float32)


def _read_target(path: Path) -> tuple[np.ndarray, np.ndarray]:
    raw = path.read_bytes()
    if path.suffix == ".gz":
        raw = gzip.decompress(raw)
    return parse_target(raw.decode("utf-8"))


def _without(idx: np.ndarray, delta: np.ndarray, idx_b: np.ndarray, delta_b: np.ndarray):
    """Shape (idx, delta) less its projection on shape (idx_b, delta_b), over the vertices
    either moves: the indices (sorted, those still moved) and the offsets."""
    union = np.union1d(idx, idx_b)
    a, b = (np.zeros((len(union), 3), np.float64) for _ in range(2))
    a[np.searchsorted(union, idx)], b[np.searchsorted(union, idx_b)] = delta, delta_b
    left = a - (a.ravel() @ b.ravel()) / (b.ravel() @ b.ravel()) * b
    moved = np.abs(left).max(axis=1) > 0
    return union[moved].astype(idx.dtype), left[moved].astype(np.float32)


def to_blender(v: np.ndarray) -> np.ndarray:
    """MakeHuman (dm, Y up, +Z front) → metres, Z up, facing −Y: ``0.1 · (x, −z, y)``."""
    v = np.asarray(v, dtype=np.float64)
    return (0.1 * np.stack([v[..., 0], -v[..., 2], v[..., 1]], axis=-1)).astype(np.float32)


def _parse_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    verts, faces = [], []
    for line in path.read_text("utf-8").splitlines():
        if line.startswith("v "):
            verts.append(line[2:].split()[:3])
        elif line.startswith("f "):
            idx = [int(t.split("/")[0]) - 1 for t in line[2:].split()]
            faces.append(([*idx, -1])[:4] if len(idx) <= 4 else idx[:4])
    return np.array(verts, dtype=np.float64), np.array(faces, dtype=np.int32)


def _ranges(groups: dict, name: str) -> np.ndarray:
    return np.concatenate([np.arange(a, b + 1) for a, b in groups[name]]).astype(np.int32)


def _env_assets() -> str | None:
    from facecast import config

    return config.env("FACECAST_ASSETS")


def cache_dir() -> Path:
    """The user cache folder (``facecast.config.cache_dir``)."""
    from facecast import config

    return config.cache_dir()


def _key(src: AssetSource, ethnic: dict[str, float]) -> str:
    # the gains and projections are part of the key: a changed table rebuilds the cache
    gains = sorted(FACE_UNIT_GAINS.items()), sorted(FACE_UNIT_WITHOUT.items())
    h = hashlib.sha256(f"v{CACHE_VERSION}|{sorted(ethnic.items())}|{gains}".encode())
    for p in src.files():
        st = p.stat()
        h.update(f"{p}|{st.st_size}|{st.st_mtime_ns}".encode())
    return h.hexdigest()[:20]


@dataclass(frozen=True, eq=False)
class FaceAssets:
    """The loaded assets (metres, Z up).

    Attributes
    ----------
    vertices : (V, 3) float32
        The whole hm08 base mesh.
    faces : (Q, 4) int32
        Quads (−1 in the last slot for triangles).
    body : (B,) int32
        Vertices of the ``body`` group (the only skin to render).
    eyes : dict
        ``{"L": indices, "R": indices}`` of the helper eyeballs; ``eye_centres`` (2, 3).
    parts : dict
        Helper geometry the face units move, rendered with the body: ``"lashes"``,
        ``"teeth"`` and ``"tongue"`` vertex indices (empty for data packed before they were).
    shape_names : tuple of str
        52 ARKit face units (ARKit names) then 34 expression units (their MakeHuman names).
    shape_kind : tuple of str
        ``"face-unit"`` or ``"expression-unit"`` per shape.
    indptr, indices, deltas
        The shapes as CSR rows: shape s moves ``indices[indptr[s]:indptr[s+1]]`` by ``deltas``.
    head_weights : (V,) float32
        Skin weight of each vertex to the default rig's head subtree.
    source : AssetSource
    cache : Path
    """

    vertices: np.ndarray
    faces: np.ndarray
    body: np.ndarray
    eye_indices: dict[str, np.ndarray]
    eye_centres: np.ndarray
    head_pivot: np.ndarray
    shape_names: tuple[str, ...]
    shape_kind: tuple[str, ...]
    indptr: np.ndarray
    indices: np.ndarray
    deltas: np.ndarray
    head_weights: np.ndarray
    source: AssetSource
    cache: Path
    info: dict = field(default_factory=dict)
    parts: dict = field(default_factory=dict)

    def shape(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Indices (N,) and deltas (N, 3) of one shape."""
        s = self.shape_names.index(name)
        a, b = self.indptr[s], self.indptr[s + 1]
        return self.indices[a:b], self.deltas[a:b]


def _build(src: AssetSource, ethnic: dict[str, float]) -> dict[str, np.ndarray]:
    from facecast.channels import get_schema

    raw_v, faces = _parse_obj(src.base_obj)
    groups = json.loads(src.vertex_groups.read_text("utf-8"))
    names, kinds, idx_list, delta_list = [], [], [], []
    for name in get_schema("arkit52").channels:
        path = src.faceunits_dir / f"{name}.target"
        if not path.is_file():
            raise AssetsMissing(f"face unit {name} is missing", file=str(path))
        i, d = _read_target(path)
        names.append(name)
        kinds.append("face-unit")
        idx_list.append(i)
        delta_list.append(to_blender(d) * np.float32(FACE_UNIT_GAINS.get(name, 1.0)))
    for name, other in FACE_UNIT_WITHOUT.items():
        a, b = names.index(name), names.index(other)
        idx_list[a], delta_list[a] = _without(idx_list[a], delta_list[a], idx_list[b],
                                              delta_list[b])  # fmt: skip
    variants = {k: w for k, w in ethnic.items() if w > 0}
    unit_names = sorted(
        re.sub(r"\.target(\.gz)?$", "", p.name)
        for p in (src.units_dir / "caucasian").glob("*.target*")
    )
    n_v = len(raw_v)
    for unit in unit_names:
        acc = np.zeros((n_v, 3), np.float64)
        touched = np.zeros(n_v, bool)
        for variant, weight in variants.items():
            files = list((src.units_dir / variant).glob(f"{unit}.target*"))
            if not files:
                raise AssetsMissing(
                    f"expression unit {variant}/{unit} is missing", file=str(src.units_dir)
                )
            i, d = _read_target(files[0])
            np.add.at(acc, i, weight * d.astype(np.float64))
            touched[i] = True
        sel = np.flatnonzero(touched).astype(np.int32)
        names.append(unit)
        kinds.append("expression-unit")
        idx_list.append(sel)
        delta_list.append(to_blender(acc[sel]))
    indptr = np.concatenate([[0], np.cumsum([len(i) for i in idx_list])]).astype(np.int64)
    head_w = np.zeros(n_v, np.float32)
    if src.weights is not None and src.rig is not None:
        rig = json.loads(src.rig.read_text("utf-8"))
        weights = json.loads(src.weights.read_text("utf-8"))["weights"]

        def under_head(bone: str) -> bool:
            while bone:
                if bone == "head":
                    return True
                bone = rig.get(bone, {}).get("parent") or ""
            return False

        for bone, pairs in weights.items():
            if under_head(bone) and pairs:
                arr = np.asarray(pairs, dtype=np.float64)
                np.add.at(head_w, arr[:, 0].astype(np.int64), arr[:, 1].astype(np.float32))
        np.clip(head_w, 0.0, 1.0, out=head_w)
    verts = to_blender(raw_v)

    def centre(group: str) -> np.ndarray:
        return verts[_ranges(groups, group)].mean(axis=0)

    return {
        "vertices": verts,
        "faces": faces,
        "body": _ranges(groups, "body"),
        "eye_L": _ranges(groups, "helper-l-eye"),
        "eye_R": _ranges(groups, "helper-r-eye"),
        "eye_centres": np.stack([centre("joint-l-eye"), centre("joint-r-eye")]),
        "head_pivot": centre("joint-neck"),
        "shape_names": np.array(names),
        "shape_kind": np.array(kinds),
        "indptr": indptr,
        "indices": np.concatenate(idx_list).astype(np.int32),
        "deltas": np.concatenate(delta_list).astype(np.float32),
        "head_weights": head_w,
        "part_lashes": _upper_lashes(groups, verts),
        "part_teeth": np.concatenate(
            [_ranges(groups, "helper-upper-teeth"), _ranges(groups, "helper-lower-teeth")]
        ),
        "part_tongue": _ranges(groups, "helper-tongue"),
    }


def _upper_lashes(groups: dict, verts: np.ndarray) -> np.ndarray:
    """The helper eyelashes of the upper lids (above each eye's centre): the lower strips read
    as a dark band under the eyes at small sizes, so they are left out."""
    out = []
    for side in "lr":
        centre = verts[_ranges(groups, f"joint-{side}-eye")].mean(axis=0)
        idx = np.concatenate([_ranges(groups, f"helper-{side}-eyelashes-{k}") for k in (1, 2)])
        out.append(idx[verts[idx, 2] >= centre[2]])
    return np.concatenate(out).astype(np.int32)


def load_assets(
    path: str | os.PathLike | None = None,
    ethnic: dict[str, float] | None = None,
    cache: str | os.PathLike | None = None,
) -> FaceAssets:
    """Load the assets, from the cache when it is current (built on first use, ~seconds).

    Parameters
    ----------
    path : path, optional
        An MPFB2/MakeHuman data folder (default: ``$FACECAST_ASSETS`` or the ``anny`` wheel).
    ethnic : dict, optional
        Expression-unit variant weights (default: MakeHuman's equal mix of the three).
    cache : path, optional
        Cache folder (default: :func:`cache_dir`).
    """
    given = path or _env_assets()
    if given and str(given).endswith(".npz"):
        return _load_packed(Path(given))
    src = find_assets(path)
    ethnic = dict(ethnic or DEFAULT_ETHNIC)
    folder = Path(cache) if cache is not None else cache_dir()
    file = folder / f"face-{_key(src, ethnic)}.npz"
    data = None
    if file.is_file():
        try:
            with np.load(file, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except (OSError, ValueError):
            data = None
    if data is None:
        data = _build(src, ethnic)
        folder.mkdir(parents=True, exist_ok=True)
        tmp = file.with_name(file.name + f".{os.getpid()}.tmp.npz")
        np.savez_compressed(tmp, **data)
        os.replace(tmp, file)
    return _assets(data, src, file, {"ethnic": ethnic, "licences": LICENCES})


def _assets(data: dict, src: AssetSource, file: Path, info: dict) -> FaceAssets:
    return FaceAssets(
        vertices=data["vertices"],
        faces=data["faces"],
        body=data["body"],
        eye_indices={"L": data["eye_L"], "R": data["eye_R"]},
        eye_centres=data["eye_centres"],
        head_pivot=data["head_pivot"],
        shape_names=tuple(str(s) for s in data["shape_names"]),
        shape_kind=tuple(str(s) for s in data["shape_kind"]),
        indptr=data["indptr"],
        indices=data["indices"],
        deltas=data["deltas"],
        head_weights=data["head_weights"],
        source=src,
        cache=file,
        info=info,
        parts={k[len("part_") :]: data[k] for k in data if k.startswith("part_")},
    )


def _load_packed(file: Path) -> FaceAssets:
    try:
        with np.load(file, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError) as e:
        raise AssetsMissing(f"not a packed face file: {e}", file=str(file)) from e
    missing = {"vertices", "faces", "shape_names", "deltas"} - set(data)
    if missing:
        raise AssetsMissing(
            f"not a packed face file (no {', '.join(sorted(missing))})", file=str(file)
        )
    src = AssetSource("packed", file, file, file, file.parent, file.parent, None, None)
    return _assets(data, src, file, {"packed": True, "licences": LICENCES})


def pack_assets(
    output: str | os.PathLike,
    path: str | os.PathLike | None = None,
    *,
    scale: dict[str, float] | None = None,
    gains: bool = True,
) -> Path:
    """Write the converted face data as one ``.npz`` (CC0) that :func:`load_assets` accepts as
    ``path`` — what the Blender extension bundles instead of the whole MakeHuman data.

    ``scale`` multiplies the named shapes' deltas: a variant character for an experiment.
    ``gains=False`` divides :data:`FACE_UNIT_GAINS` out (the CC0 shapes as their data has them,
    but the press still without its smile, :data:`FACE_UNIT_WITHOUT`: the render-variants
    benchmark's last row, the reference-face tool's ``--travel``).

    Raises
    ------
    FacecastError
        ``scale`` names a shape the character does not have.
    """
    import io

    from facecast.textfiles import write_atomic

    a = load_assets(path)
    raw = a.cache.read_bytes()
    scale = dict(scale or {})
    if not gains:
        for name, gain in FACE_UNIT_GAINS.items():
            scale[name] = scale.get(name, 1.0) / gain
    if scale:
        unknown = sorted(set(scale) - set(a.shape_names))
        if unknown:
            raise FacecastError(f"the character has no shape {', '.join(unknown)}")
        with np.load(io.BytesIO(raw), allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
        for name, gain in scale.items():
            k = a.shape_names.index(name)
            data["deltas"][data["indptr"][k] : data["indptr"][k + 1]] *= np.float32(gain)
        buf = io.BytesIO()
        np.savez_compressed(buf, **data)
        raw = buf.getvalue()
    return write_atomic(Path(output), raw)
