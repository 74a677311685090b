"""Clip library on SQL through SQLAlchemy Core (SQLite by default; any SQLAlchemy URL works).

A clip holds a take's rig curves (and optionally its raw stream), the rig and mapping ids, fps,
duration and its classification: name, category (emotion, gesture, sign-language gloss, viseme,
…), intended emotion, tags, performer, notes, created/modified. The schema is created and
upgraded by named migrations, each applied in a transaction and recorded in
``gesticon_migrations``. SQLite runs in WAL mode with a busy timeout so that writers in several
processes wait for each other instead of failing; every write is one transaction.

Curves and raw frames are stored as the ``.fctake`` bytes of the clip's take (no pickle).
"""

from __future__ import annotations

import json
import logging
import os
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, ConfigDict, Strict
from sqlalchemy import (
    Column,
    Float,
    ForeignKey,
    Integer,
    LargeBinary,
    MetaData,
    String,
    Table,
    Text,
    create_engine,
    delete,
    event,
    func,
    insert,
    or_,
    select,
    update,
)
from sqlalchemy.engine import Engine
from sqlalchemy.exc import SQLAlchemyError

from facecast.archive import open_archive, read_json_member, read_member
from facecast.errors import FacecastError, TakeError
from facecast.models import FrozenModel, validate
from facecast.takes import Take
from facecast.textfiles import replacing

__all__ = ["CATEGORIES", "MIGRATIONS", "Clip", "Gesticon", "GesticonError", "default_db_path"]

_log = logging.getLogger(__name__)

CATEGORIES = ("emotion", "gesture", "gloss", "viseme", "expression", "other")


class GesticonError(FacecastError):
    """A clip library problem (missing database, unknown clip, bad clip file)."""


def _name(value: Any) -> Any:
    if not (isinstance(value, str) and value.strip()):
        raise ValueError("a clip needs a name")
    return value


def _category(value: Any) -> Any:
    if value not in CATEGORIES:
        raise ValueError(f"unknown category {value!r} (categories: {', '.join(CATEGORIES)})")
    return value


def _tags(value: Any) -> Any:
    if (
        isinstance(value, str)
        or not isinstance(value, list | tuple)
        or not all(isinstance(t, str) and t.strip() for t in value)
    ):
        raise ValueError(f"tags must be a list of non-empty words, not {value!r}")
    return value


def _text_field(name: str):
    def check(value: Any) -> Any:
        if value is not None and not isinstance(value, str):
            raise ValueError(f"{name} must be text, not {value!r}")
        return value

    return BeforeValidator(check)


class ClipFields(FrozenModel):
    """A clip's classification, the same rules for ``add``, ``update`` and an imported clip
    file: a non-empty name, a known category, text (or None) for emotion, performer and notes,
    tags as a list of non-empty words. A field left None is not being set."""

    name: Annotated[str | None, BeforeValidator(_name)] = None
    category: Annotated[str | None, BeforeValidator(_category)] = None
    emotion: Annotated[str | None, _text_field("emotion")] = None
    performer: Annotated[str | None, _text_field("performer")] = None
    notes: Annotated[str | None, _text_field("notes")] = None
    tags: Annotated[tuple[str, ...] | None, BeforeValidator(_tags)] = None


class _ClipFile(ClipFields):
    """``clip.json`` in a ``.fcclip``: the fields, and what the library wrote beside them."""

    model_config = ConfigDict(frozen=True, extra="allow")

    format: Literal["facecast.clip"]
    version: Literal[1]
    name: Annotated[str, BeforeValidator(_name)]
    category: Annotated[str, BeforeValidator(_category)] = "other"
    tags: Annotated[tuple[str, ...], BeforeValidator(_tags)] = ()
    has_raw: Annotated[bool, Strict()] = True


def _check_fields(fields: dict[str, Any], file: str | None = None) -> None:
    """The classification rules (:class:`ClipFields`), one line naming the field."""
    validate(ClipFields, fields, file, GesticonError)


def default_db_path() -> Path:
    """``$FACECAST_GESTICON``, else ``[gesticon] db`` in the configuration file, else
    ``gesticon.sqlite`` in the data folder (``facecast.config``)."""
    from facecast import config

    given = config.env("FACECAST_GESTICON")
    if given:
        return Path(given)
    try:
        db = config.settings().get("gesticon", {}).get("db")
    except FacecastError as e:
        raise GesticonError(e.message, file=e.file) from e
    if db:
        return Path(db).expanduser()
    return config.data_dir() / "gesticon.sqlite"


metadata = MetaData()
clips = Table(
    "clips",
    metadata,
    Column("id", Integer, primary_key=True),
    Column("name", String(200), nullable=False),
    Column("category", String(40), nullable=False),
    Column("emotion", String(40)),
    Column("performer", String(200)),
    Column("notes", Text),
    Column("fps", Float, nullable=False),
    Column("duration", Float, nullable=False),
    Column("rig", String(100)),
    Column("mapping", String(100)),
    Column("has_raw", Integer, nullable=False),
    Column("take", LargeBinary, nullable=False),
    Column("created", String(40), nullable=False),
    Column("modified", String(40), nullable=False),
)
tags = Table(
    "clip_tags",
    metadata,
    Column("clip_id", Integer, ForeignKey("clips.id", ondelete="CASCADE"), nullable=False),
    Column("tag", String(100), nullable=False),
)
migrations_table = Table(
    "gesticon_migrations",
    metadata,
    Column("version", Integer, primary_key=True),
    Column("name", String(100), nullable=False),
    Column("applied", String(40), nullable=False),
)

#: (version, name, statements): applied in order, each in its own transaction.
MIGRATIONS: list[tuple[int, str, list[str]]] = [
    (1, "create clips and tags", []),  # created from the table definitions
    (
        2,
        "index classification",
        [
            "CREATE INDEX IF NOT EXISTS ix_clips_category ON clips (category)",
            "CREATE INDEX IF NOT EXISTS ix_clips_emotion ON clips (emotion)",
            "CREATE INDEX IF NOT EXISTS ix_tags_tag ON clip_tags (tag)",
        ],
    ),
]


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


@dataclass(frozen=True)
class Clip:
    """A clip's record (the take bytes are loaded only on request)."""

    id: int
    name: str
    category: str
    emotion: str | None
    performer: str | None
    notes: str | None
    fps: float
    duration: float
    rig: str | None
    mapping: str | None
    has_raw: bool
    created: str
    modified: str
    tags: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


def _take_bytes(take: Take, keep_raw: bool) -> bytes:
    if not keep_raw:
        n = min(len(take), 1)
        take = Take(take.frames.select(slice(0, n)), take.source_time[:n], take.receive_time[:n],
                    {**take.meta, "raw_dropped": True}, take.curves)  # fmt: skip
    return take.to_bytes()


class Gesticon:
    """A clip library.

    Parameters
    ----------
    db : path or SQLAlchemy URL, optional
        Default :func:`default_db_path`. A path's folder must exist unless ``create``.
    create : bool
        Create the database (and its folder) when missing; otherwise a missing file is an error.
    """

    def __init__(self, db: str | os.PathLike | None = None, create: bool = True) -> None:
        target = db if db is not None else default_db_path()
        text = os.fspath(target)
        if "://" in text:
            url = text
        else:
            path = Path(text)
            if not path.exists():
                if not create:
                    raise GesticonError("no such clip library (add a clip to create it)", file=text)
                path.parent.mkdir(parents=True, exist_ok=True)
            url = f"sqlite:///{path}"
        self.url = url
        self.engine: Engine = create_engine(url, future=True)
        if url.startswith("sqlite"):

            @event.listens_for(self.engine, "connect")
            def _pragmas(dbapi_conn, _record) -> None:
                cur = dbapi_conn.cursor()
                cur.execute("PRAGMA journal_mode=WAL")
                cur.execute("PRAGMA busy_timeout=30000")
                cur.execute("PRAGMA foreign_keys=ON")
                cur.close()

        try:
            self.migrate()
        except SQLAlchemyError as e:
            raise GesticonError(
                f"cannot open the clip library: {e.__class__.__name__}: {e}", file=text
            ) from e

    def migrate(self) -> list[int]:
        """Apply pending migrations; returns the versions applied."""
        applied = []
        with self.engine.begin() as conn:
            migrations_table.create(conn, checkfirst=True)
        for version, name, statements in MIGRATIONS:
            with self.engine.begin() as conn:
                done = conn.execute(
                    select(migrations_table.c.version).where(migrations_table.c.version == version)
                ).first()
                if done:
                    continue
                if version == 1:
                    metadata.create_all(conn, tables=[clips, tags])
                for sql in statements:
                    conn.exec_driver_sql(sql)
                conn.execute(
                    insert(migrations_table).values(version=version, name=name, applied=_now())
                )
                applied.append(version)
                _log.info("clip library %s: migration %d (%s) applied", self.url, version, name)
        return applied

    def schema_version(self) -> int:
        with self.engine.connect() as conn:
            return int(conn.execute(select(func.max(migrations_table.c.version))).scalar() or 0)

    # -- writing

    def add(
        self,
        take: Take,
        name: str,
        category: str = "other",
        emotion: str | None = None,
        tags_: list[str] | None = None,
        performer: str | None = None,
        notes: str | None = None,
        keep_raw: bool = True,
    ) -> int:
        """Store a baked take as a clip; returns its id."""
        if take.curves is None:
            raise GesticonError("the take has no curves: run facecast bake first")
        _check_fields({"name": name, "category": category, "emotion": emotion,
                       "performer": performer, "notes": notes, "tags": tags_ or []})  # fmt: skip
        cs = take.curves
        last = float(cs.x.max()) if cs.keys else 0.0
        now = _now()
        row = {
            "name": name,
            "category": category,
            "emotion": emotion,
            "performer": performer or take.meta.get("performer"),
            "notes": notes,
            "fps": cs.fps,
            "duration": last / cs.fps,
            "rig": cs.meta.get("rig"),
            "mapping": cs.meta.get("mapping"),
            "has_raw": int(keep_raw),
            "take": _take_bytes(take, keep_raw),
            "created": now,
            "modified": now,
        }
        with self.engine.begin() as conn:
            cid = conn.execute(insert(clips).values(**row)).inserted_primary_key[0]
            for t in dict.fromkeys(tags_ or []):
                conn.execute(insert(tags).values(clip_id=cid, tag=t))
        return int(cid)

    def update(self, clip_id: int, **fields: Any) -> None:
        """Change classification fields (name, category, emotion, performer, notes, tags)."""
        allowed = {"name", "category", "emotion", "performer", "notes", "tags"}
        bad = set(fields) - allowed
        if bad:
            raise GesticonError(f"cannot change {', '.join(sorted(bad))}")
        _check_fields(fields)  # the rules add applies
        new_tags = fields.pop("tags", None)
        self.get(clip_id)
        with self.engine.begin() as conn:
            conn.execute(
                update(clips).where(clips.c.id == clip_id).values(**fields, modified=_now())
            )
            if new_tags is not None:
                conn.execute(delete(tags).where(tags.c.clip_id == clip_id))
                for t in dict.fromkeys(new_tags):
                    conn.execute(insert(tags).values(clip_id=clip_id, tag=t))

    def remove(self, clip_id: int) -> None:
        self.get(clip_id)
        with self.engine.begin() as conn:
            conn.execute(delete(tags).where(tags.c.clip_id == clip_id))
            conn.execute(delete(clips).where(clips.c.id == clip_id))

    # -- reading

    def _clips(self, where=None) -> list[Clip]:
        cols = [c for c in clips.c if c.name != "take"]
        q = select(*cols).order_by(clips.c.id)
        if where is not None:
            q = q.where(where)
        with self.engine.connect() as conn:
            rows = conn.execute(q).mappings().all()
            tag_rows = conn.execute(select(tags.c.clip_id, tags.c.tag)).all()
        by_clip: dict[int, list[str]] = {}
        for cid, t in tag_rows:
            by_clip.setdefault(cid, []).append(t)
        return [
            Clip(**{**dict(r), "has_raw": bool(r["has_raw"])}, tags=tuple(by_clip.get(r["id"], ())))
            for r in rows
        ]

    def list(self) -> list[Clip]:
        return self._clips()

    def get(self, clip_id: int) -> Clip:
        found = self._clips(clips.c.id == clip_id)
        if not found:
            raise GesticonError(f"no clip with id {clip_id}")
        return found[0]

    def search(
        self,
        text: str | None = None,
        tag: str | None = None,
        category: str | None = None,
        emotion: str | None = None,
        performer: str | None = None,
        name: str | None = None,
    ) -> list[Clip]:
        """Clips matching every given criterion; ``text`` looks in name, notes, performer, tags."""
        conds = []
        if category:
            conds.append(clips.c.category == category)
        if emotion:
            conds.append(clips.c.emotion == emotion)
        if performer:
            conds.append(clips.c.performer == performer)
        if name:
            conds.append(clips.c.name == name)
        if tag:
            conds.append(clips.c.id.in_(select(tags.c.clip_id).where(tags.c.tag == tag)))
        if text:
            like = f"%{text}%"
            conds.append(
                or_(
                    clips.c.name.ilike(like),
                    clips.c.notes.ilike(like),
                    clips.c.performer.ilike(like),
                    clips.c.id.in_(select(tags.c.clip_id).where(tags.c.tag.ilike(like))),
                )
            )
        where = None
        for c in conds:
            where = c if where is None else (where & c)
        return self._clips(where)

    def take(self, clip_id: int) -> Take:
        """The clip's take (curves, and the raw stream when it was kept)."""
        self.get(clip_id)
        with self.engine.connect() as conn:
            data = conn.execute(select(clips.c.take).where(clips.c.id == clip_id)).scalar_one()
        return Take.from_bytes(data, f"gesticon clip {clip_id}")

    # -- files

    def export_clip(self, clip_id: int, path: str | os.PathLike) -> Path:
        """Write a clip file (``.fcclip``: zip of ``clip.json`` and the clip's ``.fctake``)."""
        import zipfile

        clip = self.get(clip_id)
        path = Path(path)
        with self.engine.connect() as conn:
            data = conn.execute(select(clips.c.take).where(clips.c.id == clip_id)).scalar_one()
        with replacing(path, GesticonError) as tmp, zipfile.ZipFile(tmp, "w") as z:
            z.writestr(
                "clip.json", json.dumps({"format": "facecast.clip", "version": 1, **clip.to_dict()})
            )
            z.writestr("take.fctake", data)
        return path

    def import_clip(self, path: str | os.PathLike) -> int:
        """Add a clip from a ``.fcclip`` file; returns the new id (sizes and fields are checked
        before anything is stored)."""
        shown = os.fspath(path)
        with open_archive(path, shown, GesticonError, "facecast clip file") as z:
            info = read_json_member(z, "clip.json", shown, GesticonError)
            data = read_member(z, "take.fctake", shown, GesticonError)
        if (
            not isinstance(info, dict)
            or info.get("format") != "facecast.clip"
            or (info.get("version") != 1)
        ):
            raise GesticonError("not a version-1 facecast clip", file=shown, column="format")
        clip = validate(_ClipFile, info, shown, GesticonError)
        try:
            take = Take.from_bytes(data, shown)
        except TakeError as e:
            raise GesticonError(f"the clip's take is damaged: {e.message}", file=shown) from e
        return self.add(take, clip.name, clip.category, clip.emotion, list(clip.tags),
                        clip.performer, clip.notes, keep_raw=clip.has_raw)  # fmt: skip
