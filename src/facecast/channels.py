"""Channel schemas and conversions between them.

A schema is an ordered list of channel names with an id (``faceshift48``, ``faceshift51``,
``arkit52``, ``mediapipe52``, ``livelinkface61``). Schemas and the conversion tables between them
are data (``facecast/data/schemas.json``, sources in ``specs/capture-protocols.md`` §2.13, §3, §4,
§5.2 and §8); this module loads them, detects a schema from column names and builds conversion
matrices.

Conversions are linear: ``weights_dst = weights_src @ conversion_matrix(src, dst)``. Where no table
joins two schemas directly, the tables along the shortest path are chained (e.g. ``mediapipe52 →
arkit52 → faceshift51``).
"""

from __future__ import annotations

import json
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from itertools import pairwise

import numpy as np

from facecast.errors import DataFileError, SchemaError

__all__ = [
    "GAZE_CHANNELS",
    "GAZE_FULL_DEG",
    "ConversionPair",
    "Schema",
    "conversion_matrix",
    "conversion_pairs",
    "detect_schema",
    "gaze_weights",
    "get_schema",
    "schema_ids",
]

#: Eye angle (degrees) that ARKit reports as an eyeLook weight of 1. Fitted on a real Live Link
#: Face take that carries both (``tests/data/llf_take_alex_rom_3_excerpt60.csv``): out − in =
#: −1.64 × left yaw and +1.69 × right yaw, up − down = −1.63 × pitch, per radian, r > 0.998 —
#: about 35° for a full weight; positive pitch looks down, positive yaw to the performer's right.
GAZE_FULL_DEG = 35.0
GAZE_CHANNELS = tuple(
    f"eyeLook{d}{s}" for s in ("Left", "Right") for d in ("Down", "In", "Out", "Up")
)


def gaze_weights(eyes: np.ndarray) -> dict[str, np.ndarray]:
    """The eight ARKit eyeLook weights for eye angles ``eyes`` (F, 4): degrees, left pitch, left
    yaw, right pitch, right yaw, in ARKit's signs (see :data:`GAZE_FULL_DEG`)."""
    e = np.asarray(eyes, np.float64) / GAZE_FULL_DEG
    out = {}
    for side, pitch, yaw, sign in (
        ("Left", e[:, 0], e[:, 1], -1.0),
        ("Right", e[:, 2], e[:, 3], 1.0),
    ):
        h, v = sign * yaw, -pitch  # outwards, upwards
        out[f"eyeLookOut{side}"] = np.clip(h, 0.0, 1.0)
        out[f"eyeLookIn{side}"] = np.clip(-h, 0.0, 1.0)
        out[f"eyeLookUp{side}"] = np.clip(v, 0.0, 1.0)
        out[f"eyeLookDown{side}"] = np.clip(-v, 0.0, 1.0)
    return out


#: Bases a conversion pair can have (capture-protocols.md §4).
BASES = ("documented", "by_name", "judged")


@dataclass(frozen=True)
class Schema:
    """An ordered set of tracker channels.

    Attributes
    ----------
    id : str
        Schema id, e.g. ``"arkit52"``.
    description : str
        What the schema is and where it comes from.
    name_space : str
        Schemas in one name space share channel names (``faceshift48`` and ``faceshift51``;
        ``arkit52`` and ``mediapipe52``), so a mapping written for one applies to the other by name.
    channels : tuple of str
        Channel names in the schema's order; the column order of ``FrameBatch.weights``.
    weight_channels : int
        How many of the leading channels are blendshape weights; the rest are angles
        (``livelinkface61``: 52 weights, then 9 head and eye angles).
    """

    id: str
    description: str
    name_space: str
    channels: tuple[str, ...]
    weight_channels: int
    index: dict[str, int] = field(repr=False, compare=False, hash=False)

    def __len__(self) -> int:
        return len(self.channels)


@dataclass(frozen=True)
class ConversionPair:
    """One row of a conversion table: ``dst += weight · src``, with its basis."""

    src: str
    dst: str
    weight: float
    basis: str


@cache
def _load() -> tuple[dict[str, Schema], dict[tuple[str, str], tuple[ConversionPair, ...]]]:
    name = "schemas.json"
    try:
        raw = json.loads(resources.files("facecast.data").joinpath(name).read_text("utf-8"))
    except (OSError, ValueError) as e:  # a broken installation, not user input
        raise DataFileError(f"cannot read the packaged schema table: {e}", file=name) from e
    if raw.get("format") != "facecast.schemas" or raw.get("version") != 1:
        raise DataFileError("not a version-1 facecast schema table", file=name, column="version")
    schemas: dict[str, Schema] = {}
    for sid, s in raw["schemas"].items():
        chans = tuple(s["channels"])
        if len(set(chans)) != len(chans):
            raise DataFileError(f"schema {sid} repeats a channel", file=name, column="channels")
        schemas[sid] = Schema(
            id=sid,
            description=s["description"],
            name_space=s["name_space"],
            channels=chans,
            weight_channels=int(s.get("weight_channels", len(chans))),
            index={c: i for i, c in enumerate(chans)},
        )
    tables: dict[tuple[str, str], tuple[ConversionPair, ...]] = {}
    for t in raw["conversions"]:
        src, dst = t["from"], t["to"]
        pairs = tuple(ConversionPair(a, b, float(w), basis) for a, b, w, basis in t["pairs"])
        for p in pairs:
            if p.src not in schemas[src].index or p.dst not in schemas[dst].index:
                raise DataFileError(
                    f"conversion {src}->{dst} names an unknown channel {p}", file=name
                )
            if p.basis not in BASES:
                raise DataFileError(f"unknown basis {p.basis!r}", file=name, column="pairs")
        tables[(src, dst)] = pairs
        if t.get("reverse") == "transpose":
            tables[(dst, src)] = tuple(
                ConversionPair(p.dst, p.src, p.weight, p.basis) for p in pairs
            )
    return schemas, tables


def schema_ids() -> tuple[str, ...]:
    """Ids of all known schemas, in the order of the schema table."""
    return tuple(_load()[0])


def get_schema(schema: str | Schema) -> Schema:
    """Return the schema with this id (a :class:`Schema` passes through)."""
    if isinstance(schema, Schema):
        return schema
    schemas = _load()[0]
    try:
        return schemas[schema]
    except KeyError:
        raise SchemaError(
            f"unknown channel schema {schema!r} (known: {', '.join(schemas)})"
        ) from None


def detect_schema(names: Iterable[str]) -> Schema:
    """Detect the schema that a list of column names belongs to.

    Every name must be a channel of the detected schema; channels missing from ``names`` are
    allowed (they read as 0). A schema holding exactly these names wins; otherwise the first
    candidate in the order of the schema table (``faceshift51`` before ``faceshift48``,
    ``arkit52`` before ``mediapipe52``).

    Parameters
    ----------
    names : iterable of str
        Column names, without ``time``/``tracked``.

    Raises
    ------
    SchemaError
        If no schema holds every name; the message names the columns that fit none.
    """
    names = list(names)
    if not names:
        raise SchemaError("no channel columns")
    wanted = set(names)
    candidates = [s for s in _load()[0].values() if wanted <= s.index.keys()]
    if not candidates:
        best = max(_load()[0].values(), key=lambda s: len(wanted & s.index.keys()))
        unknown = [n for n in names if n not in best.index]
        raise SchemaError(
            f"unknown channel column(s) {', '.join(map(repr, unknown[:5]))}"
            + (f" and {len(unknown) - 5} more" if len(unknown) > 5 else "")
            + f" (closest schema: {best.id}; known schemas: {', '.join(schema_ids())})"
        )
    exact = [s for s in candidates if len(s) == len(wanted)]
    return exact[0] if exact else candidates[0]


def _path(src: str, dst: str) -> list[str]:
    tables = _load()[1]
    prev: dict[str, str | None] = {src: None}
    queue = deque([src])
    while queue:
        node = queue.popleft()
        if node == dst:
            break
        for a, b in tables:
            if a == node and b not in prev:
                prev[b] = node
                queue.append(b)
    if dst not in prev:
        raise SchemaError(f"no conversion from {src} to {dst}")
    path = [dst]
    while (p := prev[path[-1]]) is not None:
        path.append(p)
    return path[::-1]


def conversion_pairs(src: str | Schema, dst: str | Schema) -> tuple[ConversionPair, ...]:
    """The table that converts ``src`` into ``dst`` directly (both directions are data)."""
    a, b = get_schema(src).id, get_schema(dst).id
    try:
        return _load()[1][(a, b)]
    except KeyError:
        raise SchemaError(f"no direct conversion table from {a} to {b}") from None


@cache
def _matrix(src: str, dst: str) -> np.ndarray:
    schemas, tables = _load()
    path = _path(src, dst)
    out = np.eye(len(schemas[src]), dtype=np.float64)
    for a, b in pairwise(path):
        step = np.zeros((len(schemas[a]), len(schemas[b])))
        for p in tables[(a, b)]:
            step[schemas[a].index[p.src], schemas[b].index[p.dst]] += p.weight
        out = out @ step
    out.setflags(write=False)
    return out


def conversion_matrix(src: str | Schema, dst: str | Schema) -> np.ndarray:
    """Linear conversion between two schemas.

    Returns
    -------
    (K_src, K_dst) float64, read-only
        ``weights_dst = weights_src @ matrix``. Identity when ``src == dst``.
    """
    return _matrix(get_schema(src).id, get_schema(dst).id)
