"""Solving mappings automatically (beyond the paper, whose authors posed the rig by hand).

- :func:`solve_geometric`: for each source shape, the control coordinates (inside the limits,
  sparse) whose drivers reproduce that shape's face-unit offsets best — a bounded least-squares
  problem per shape over the positive and negative part of every control axis, since every
  panel driver is linear on one side of 0. The row is then written for the mapping's
  post-processing: the coordinates themselves, or, with log compression, the offsets the paper's
  ``sign(d)·log_3.5(1+|d|)`` turns into them.
- :func:`solve_from_examples`: least squares from pairs (source frame, rig pose) that a user posed.
- :func:`set_row`: art-directed editing — one row from a given rig pose, the rest kept.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from collections.abc import Mapping as MappingType

import numpy as np

from facecast.channels import conversion_pairs, get_schema
from facecast.character.model import FaceModel
from facecast.errors import MappingError
from facecast.frames import FrameBatch
from facecast.retarget.lsq import bounded_lstsq
from facecast.retarget.mapping import Mapping, load_mapping, parse_mapping
from facecast.retarget.steps import BoneLinear, LogCompression, Steps
from facecast.rig import ControlRig, load_rig
from facecast.rig.drivers import DriverMatrix

__all__ = ["compress_inverse", "refit", "set_row", "solve_from_examples", "solve_geometric"]

BASE = 3.5
JAW_TERMS = {
    "arkit52": {"jawLeft": 5.0, "jawRight": -5.0},
    "faceshift51": {"JawLeft": 5.0, "JawRight": -5.0},
}


def compress_inverse(u: np.ndarray, base: float = BASE) -> np.ndarray:
    """The offset d whose ``sign(d)·log_base(1+|d|)`` is ``u``."""
    u = np.asarray(u, dtype=np.float64)
    return np.sign(u) * (np.power(base, np.abs(u)) - 1.0)


def _steps(log_compression: bool, jaw: dict[str, float]) -> dict:
    paper = load_mapping("paper").steps
    return Steps(
        log_compression=LogCompression(enabled=log_compression, base=BASE),
        bone_linear=(BoneLinear(channel="Jaw.rot_z", terms=jaw),) if jaw else (),
        head=paper.head,
        gaze=paper.gaze.model_copy(update={"source_eye": "each"}),
    ).to_dict()


def _entries(rig: ControlRig, rows: dict[str, np.ndarray], log_compression: bool) -> list[dict]:
    """Mapping entries from per-source control-channel vectors (n_control,)."""
    entries = []
    for source, u in rows.items():
        d = compress_inverse(u) if log_compression else np.asarray(u, dtype=np.float64)
        at = 0
        for c in rig.controls:
            offset = [0.0, 0.0, 0.0]
            for axis in c.axes:
                offset["xyz".index(axis)] = round(float(d[at]), 6)
                at += 1
            if any(offset):
                entries.append({"source": source, "control": c.name, "offset": offset})
    return entries


def solve_geometric(
    model: FaceModel | None = None,
    rig: ControlRig | str = "mhx-panel",
    source_schema: str = "arkit52",
    log_compression: bool = False,
    ridge: float = 1e-3,
    threshold: float = 1e-3,
    mapping_id: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    only: Sequence[str] | None = None,
) -> Mapping:
    """Solve a mapping from the geometry (see module docstring); ``progress(done, total)`` is
    called after each shape's solve; ``only`` limits the solve to those ARKit shapes (the rows of
    the others are left out: a partial mapping, for trying a few shapes quickly).

    Parameters
    ----------
    model : FaceModel, optional
        The character (default: the installed assets).
    rig : rig or id
        A rig whose drivers move the character's shapes (``mhx-panel``).
    source_schema : {"arkit52", "faceshift51"}
        FaceShift channels take the row of their ARKit counterpart (capture-protocols §4).
    log_compression : bool
        Write rows for the paper's compression step (the step is then enabled).
    ridge : float
        Tikhonov weight (metres² per unit²) that keeps rows small where shapes are ambiguous.
    threshold : float
        Coordinates below this are set to 0 (sparse rows).
    """
    model = model or FaceModel.load()
    rig = rig if isinstance(rig, ControlRig) else load_rig(rig)
    if source_schema not in JAW_TERMS:
        raise MappingError(f"solving supports arkit52 and faceshift51, not {source_schema!r}")
    nc = rig.n_control_channels
    design, lam, ub = _design(model, rig, ridge)
    a = np.vstack([design, lam * np.eye(2 * nc)])
    arkit_rows: dict[str, np.ndarray] = {}
    names = [n for n in get_schema("arkit52").channels if n not in ("jawLeft", "jawRight")]
    if only is not None:
        unknown = sorted(set(only) - set(get_schema("arkit52").channels))
        if unknown:
            raise MappingError(f"not ARKit shapes: {', '.join(unknown)}")
        names = [n for n in names if n in set(only)]
    for done, name in enumerate(names, 1):  # jawLeft/Right: the jaw bone carries them
        target = model.deltas[model.index[name]].astype(np.float64)
        b = np.concatenate([target, np.zeros(2 * nc)])
        x = bounded_lstsq(a, b, np.zeros(2 * nc), ub)
        u = x[:nc] - x[nc:]
        u[np.abs(u) < threshold] = 0.0
        if np.any(u):
            arkit_rows[name] = u
        if progress is not None:
            progress(done, len(names))
    if source_schema == "arkit52":
        rows = arkit_rows
    else:
        rows = {
            p.src: arkit_rows[p.dst]
            for p in conversion_pairs("faceshift51", "arkit52")
            if p.dst in arkit_rows
        }
    schema_id = source_schema
    mid = mapping_id or ("auto" if source_schema == "arkit52" else "auto-faceshift")
    data = {
        "format": "facecast.mapping",
        "version": 1,
        "id": mid,
        "description": (
            f"Solved by facecast from the CC0 face units: for each {schema_id} shape, the "
            f"{rig.id} control coordinates (inside the limits, sparse) whose drivers reproduce "
            "the shape's offsets best (bounded least squares, ridge "
            f"{ridge:g}); log compression {'on' if log_compression else 'off'}."
        ),
        "provenance": "facecast mapping solve (facecast.retarget.solve.solve_geometric)",
        "source_schema": schema_id,
        "rig": rig.id,
        "entries": _entries(rig, rows, log_compression),
        "steps": _steps(log_compression, JAW_TERMS[schema_id]),
    }
    return parse_mapping(data, f"{mid} (solved)")


def _design(model: FaceModel, rig: ControlRig, ridge: float):
    """The geometric problem: (3R + 2nc, 2nc) design with its ridge rows, and the upper bounds
    of the positive and negative parts of every control axis."""
    drivers = DriverMatrix.build(rig, model.shape_names)
    pos, neg = drivers.linear_parts()
    nc = rig.n_control_channels
    lo, hi = rig.limits
    g = np.concatenate([pos[:nc], neg[:nc]])  # (2nc, S): shape weights per unit of u+ / u−
    design = (g @ model.deltas).T.astype(np.float64)  # (3R, 2nc)
    lam = math.sqrt(ridge) * float(np.abs(design).max())
    return design, lam, np.concatenate([hi[:nc], -lo[:nc]])


def _side(name: str) -> str | None:
    for suffix, side in (("_L", "L"), ("_R", "R"), ("Left", "L"), ("Right", "R")):
        if name.endswith(suffix):
            return side
    return None


def _mirror(name: str) -> str:
    for a, b in (("Left", "Right"), ("Right", "Left"), ("_L", "_R"), ("_R", "_L")):
        if name.endswith(a):
            return name[: -len(a)] + b
    return name


def _swaps_sides(entries: list[dict]) -> bool:
    """Whether a mapping's sided sources drive mostly the opposite side's controls."""
    same = other = 0
    for e in entries:
        a, b = _side(e["source"]), _side(e["control"])
        if a and b:
            same += a == b
            other += a != b
    return other > same


def refit(
    base: Mapping | str = "paper",
    model: FaceModel | None = None,
    ridge: float = 1e-3,
    threshold: float = 1e-3,
    mapping_id: str | None = None,
    sides: str = "performer",
) -> Mapping:
    """``base`` re-solved for the CC0 face, keeping its art direction: every row keeps the
    base's entries (the same controls and axes) and only their values change (sign included), to
    the bounded least-squares values whose drivers reproduce the source shape's CC0 offsets best
    (FaceShift channels: their ARKit counterpart's shape). The base's steps stay as they are
    (log compression, the brows' range gain, jaw, head, gaze); sources with no CC0 shape keep
    their row. Entries solved below ``threshold`` (control units) are dropped (listed in the
    description).

    ``sides`` matters for a base that drives the other side's controls, as the paper's add-on
    does (mhx-face-panel §9.9): ``"performer"`` (default) moves every sided control of its
    entries to the other side, so each channel moves the performer's own side (ARKit names sides
    as the performer's, and so do the character's shapes); ``"base"`` keeps the swap and fits
    each channel to the other side's shape (the character mirrors the performer).

    Raises
    ------
    MappingError
        ``sides`` is neither.
    """
    if sides not in ("performer", "base"):
        raise MappingError(f"sides must be 'performer' or 'base', not {sides!r}")
    base = base if isinstance(base, Mapping) else load_mapping(base)
    model = model or FaceModel.load()
    rig = load_rig(base.rig)
    nc = rig.n_control_channels
    design, lam, ub = _design(model, rig, ridge)
    steps = base.steps
    log = steps.log_compression.enabled
    gain = steps.range_gain
    gained = set(gain.controls) if gain.enabled else set()
    if base.source_schema == "arkit52":
        shape_of = {n: n for n in get_schema("arkit52").channels}
    else:
        shape_of = {p.src: p.dst for p in conversion_pairs(base.source_schema, "arkit52")}
    data = base.to_dict()
    mirrored = _swaps_sides(data["entries"])
    if mirrored and sides == "base":  # the other side's shape, as the base drives it
        shape_of = {k: _mirror(v) for k, v in shape_of.items()}
    elif mirrored:  # the same entries on the performer's side
        data["entries"] = [{**e, "control": _mirror(e["control"])} for e in data["entries"]]
        moved = [_mirror(c) for c in gain.controls]
        if set(moved) != set(gain.controls):  # the paper's brows gain both sides: unchanged
            data["steps"]["range_gain"]["controls"] = moved
    by_source: dict[str, list[dict]] = {}
    for e in data["entries"]:
        by_source.setdefault(e["source"], []).append(e)
    entries, dropped = [], []
    for source, rows in by_source.items():
        shape = shape_of.get(source)
        if shape not in model.index:
            entries += rows
            continue
        cols, where = [], []
        for e in rows:
            for k, v in enumerate(e["offset"]):
                if v:  # both sides of the axis: the CC0 shape may want the other direction
                    at = rig.index[f"{e['control']}.{'xyz'[k]}"]
                    cols += [at, nc + at]
                    where.append((e, k))
        a = np.vstack([design[:, cols], lam * np.eye(len(cols))])
        b = np.concatenate(
            [model.deltas[model.index[shape]].astype(np.float64), np.zeros(len(cols))]
        )
        x = bounded_lstsq(a, b, np.zeros(len(cols)), ub[cols])
        new = {id(e): [0.0, 0.0, 0.0] for e in rows}
        for (e, k), u in zip(where, x[0::2] - x[1::2], strict=True):
            if abs(u) < threshold:
                continue
            if e["control"] in gained:  # the step doubles these before the limits
                u /= gain["gain"]
            d = float(compress_inverse(u)) if log else float(u)
            new[id(e)][k] = round(d, 6)
        for e in rows:
            if any(new[id(e)]):
                entries.append({**e, "offset": new[id(e)]})
            else:
                dropped.append(f"{source}→{e['control']}")
    mid = mapping_id or f"{base.id}-fit"
    side_note = ""
    if mirrored and sides == "performer":
        side_note = (" Sides: the performer's (the base's left/right swap undone: every sided "
                     "control moved to the other side).")  # fmt: skip
    elif mirrored:
        side_note = " Sides: the base's left/right swap kept (the character mirrors the performer)."
    data.update(
        id=mid,
        description=(
            f"{base.id} re-fitted to the CC0 face by facecast: the authors' entries (the same "
            "controls and axes), their values re-solved by bounded least squares so that "
            f"the rig reproduces each source shape's CC0 offsets (ridge {ridge:g}); steps as in "
            f"{base.id}.{side_note}"
            + (f" Solved to 0 and dropped: {', '.join(dropped)}." if dropped else "")
        ),
        provenance=f"facecast mapping refit {base.id} (facecast.retarget.solve.refit)",
        entries=entries,
    )
    return parse_mapping(data, f"{mid} (refitted)")


def solve_from_examples(
    frames: FrameBatch,
    rig_poses: np.ndarray,
    rig: ControlRig | str = "mhx-panel",
    log_compression: bool = False,
    ridge: float = 1e-6,
    mapping_id: str = "examples",
) -> Mapping:
    """A mapping from example pairs: each frame of ``frames`` and the rig pose a user set for it.

    Parameters
    ----------
    frames : FrameBatch
        N source frames (any schema; the mapping takes that schema).
    rig_poses : (N, C) float
        Rig channel values in ``rig.channels`` order (only the control channels are used).
    """
    rig = rig if isinstance(rig, ControlRig) else load_rig(rig)
    nc = rig.n_control_channels
    u = np.asarray(rig_poses, dtype=np.float64)[:, :nc]
    if u.shape[0] != len(frames):
        raise MappingError(f"{len(frames)} frames but {u.shape[0]} rig poses")
    target = compress_inverse(u) if log_compression else u
    x = frames.weights.astype(np.float64)
    k = x.shape[1]
    a = np.vstack([x, math.sqrt(ridge) * np.eye(k)])
    b = np.vstack([target, np.zeros((k, nc))])
    m, *_ = np.linalg.lstsq(a, b, rcond=None)  # (K, nc)
    rows = {name: m[i] for i, name in enumerate(frames.channels) if np.abs(m[i]).max() > 1e-9}
    jaw = JAW_TERMS.get(frames.schema.id, {})
    data = {
        "format": "facecast.mapping",
        "version": 1,
        "id": mapping_id,
        "description": f"Solved by facecast from {len(frames)} example poses (least squares).",
        "source_schema": frames.schema.id,
        "rig": rig.id,
        "entries": _entries(rig, rows, False),
        "steps": _steps(log_compression, jaw),
    }
    return parse_mapping(data, f"{mapping_id} (solved)")


def set_row(
    mapping: Mapping, source: str, rig_pose: MappingType[str, float], rig: ControlRig | None = None
) -> Mapping:
    """Replace the row of ``source`` by the controls of a rig pose (channel → value), keeping
    every other row; with log compression on, the row is the offset that compresses to the pose."""
    rig = rig or load_rig(mapping.rig)
    unknown = [c for c in rig_pose if c not in rig.index or rig.index[c] >= rig.n_control_channels]
    if unknown:
        raise MappingError(f"not control channels of {rig.id}: {', '.join(unknown)}")
    u = np.zeros(rig.n_control_channels)
    for channel, value in rig_pose.items():
        u[rig.index[channel]] = value
    log = mapping.steps.log_compression.enabled
    data = mapping.to_dict()
    data["entries"] = [e for e in data["entries"] if e["source"] != source]
    data["entries"] += _entries(rig, {source: u}, log)
    return parse_mapping(data, f"{mapping.id} (edited)")
