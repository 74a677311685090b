"""Clip library on SQL through SQLAlchemy Core: SQLite by default, PostgreSQL (psycopg 3) for a
team's shared library, any other SQLAlchemy URL at the user's risk.

A clip holds a take's rig curves (and optionally its raw stream), the rig and mapping ids, fps,
duration and its classification: name, category (emotion, gesture, sign-language gloss, viseme,
…), intended emotion, tags, performer, notes, created/modified. The schema is created and
upgraded by named migrations, each applied in a transaction and recorded in
``gesticon_migrations`` (on PostgreSQL under an advisory lock, so that clients starting together
apply each once). SQLite runs in WAL mode with a busy timeout so that writers in several
processes wait for each other instead of failing; every write is one transaction.

Every clip carries a unique ``clip_key`` (a random one unless the caller gives its own), and
``add`` inserts only if no clip has that key: when a server goes away mid-write (a PostgreSQL
restart) the client retries for up to ``retry_seconds`` and a clip is stored exactly once, even
if the first attempt's commit reached the server before the connection broke.

Curves and raw frames are stored as the ``.fctake`` bytes of the clip's take (no pickle).
"""

from __future__ import annotations

import json
import logging
import os
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Annotated, Any, Literal, TypeVar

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
    inspect,
    or_,
    select,
    text,
    update,
)
from sqlalchemy.engine import Connection, Engine, make_url
from sqlalchemy.exc import (
    ArgumentError,
    IntegrityError,
    InterfaceError,
    OperationalError,
    SQLAlchemyError,
)

from facecast.archive import open_archive, read_json_member, read_member
from facecast.errors import FacecastError, TakeError
from facecast.models import FrozenModel, validate
from facecast.takes import Take
from facecast.textfiles import replacing

__all__ = [
    "CATEGORIES",
    "MIGRATIONS",
    "Clip",
    "Gesticon",
    "GesticonError",
    "database_url",
    "default_db_path",
]

_log = logging.getLogger(__name__)
T = TypeVar("T")

CATEGORIES = ("emotion", "gesture", "gloss", "viseme", "expression", "other")


class GesticonError(FacecastError):
    """A clip library problem (missing database, unknown clip, bad clip file)."""


#: the longest text each column holds (PostgreSQL enforces the column sizes, SQLite does not:
#: checked here so that both refuse the same clips)
LENGTHS = {"name": 200, "category": 40, "emotion": 40, "performer": 200, "tag": 100}


def _text(value: str, what: str) -> str:
    limit = LENGTHS.get(what)
    if limit is not None and len(value) > limit:
        raise ValueError(f"{what} is longer than {limit} characters")
    if "\x00" in value:
        raise ValueError(f"{what} contains a NUL character")
    return value


def _name(value: Any) -> Any:
    if not (isinstance(value, str) and value.strip()):
        raise ValueError("a clip needs a name")
    return _text(value, "name")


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
    for t in value:
        _text(t, "tag")
    return value


def _text_field(name: str):
    def check(value: Any) -> Any:
        if value is not None and not isinstance(value, str):
            raise ValueError(f"{name} must be text, not {value!r}")
        return value if value is None else _text(value, name)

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


def default_db_path() -> Path | str:
    """``$FACECAST_GESTICON``, else ``[gesticon] db`` in the configuration file, else
    ``gesticon.sqlite`` in the data folder (``facecast.config``). A file is a path; a URL
    (``postgresql://user@host/db``) is returned as given."""
    from facecast import config

    given = config.env("FACECAST_GESTICON")
    if given:
        return given if "://" in given else Path(given)
    try:
        db = config.settings().get("gesticon", {}).get("db")
    except FacecastError as e:
        raise GesticonError(e.message, file=e.file) from e
    if isinstance(db, str) and "://" in db:
        return db
    if db:
        return Path(db).expanduser()
    return config.data_dir() / "gesticon.sqlite"


def _retry_seconds() -> float:
    from facecast import config

    given = config.env("FACECAST_GESTICON_RETRY")
    if given is None:
        return 30.0
    try:
        seconds = float(given)
    except ValueError:
        seconds = -1.0
    if not 0 <= seconds < float("inf"):
        raise GesticonError(f"FACECAST_GESTICON_RETRY is a number of seconds, not {given!r}")
    return seconds


def database_url(text: str) -> str:
    """The SQLAlchemy URL for a library URL: ``postgresql://`` and ``postgres://`` go through
    psycopg 3 (``postgresql+psycopg://``); any other URL is used as given."""
    scheme, sep, rest = text.partition("://")
    if sep and scheme in ("postgresql", "postgres"):
        return f"postgresql+psycopg://{rest}"
    return text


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
    # the idempotency key (migration 3): unique, so a retried add stores a clip once
    Column("clip_key", String(64)),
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


def _add_clip_key(conn: Connection) -> None:
    """Migration 3: the ``clip_key`` column (a library made before it has none; a new one gets it
    from the table definition) and its unique index."""
    if "clip_key" not in {c["name"] for c in inspect(conn).get_columns("clips")}:
        conn.exec_driver_sql("ALTER TABLE clips ADD COLUMN clip_key VARCHAR(64)")
    conn.exec_driver_sql("CREATE UNIQUE INDEX IF NOT EXISTS ux_clips_key ON clips (clip_key)")


#: (version, name, steps): applied in order, each in its own transaction; a step is SQL text or
#: a function of the connection.
MIGRATIONS: list[tuple[int, str, list[str | Callable[[Connection], None]]]] = [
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
    (3, "idempotency key", [_add_clip_key]),
]

#: the advisory lock PostgreSQL clients take while migrating (any constant of facecast's own)
_MIGRATION_LOCK = 0x66636173  # "fcas"


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


@dataclass(frozen=True)
class Clip:
    """A clip's record (the take bytes are loaded only on request); ``tags`` in alphabetical
    order."""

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
    clip_key: str | None = None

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
    db : path or URL, optional
        Default :func:`default_db_path`. A path's folder must exist unless ``create``; a
        ``postgresql://user@host:port/dbname`` URL opens a PostgreSQL database (the
        ``postgresql`` extra: psycopg 3), which must exist; the tables are created in it.
    create : bool
        Create the database (and its folder) when missing; otherwise a missing file is an error.
    retry_seconds : float, optional
        How long a PostgreSQL client keeps retrying an operation whose connection failed (a
        server restarting) before it gives up with one line: ``$FACECAST_GESTICON_RETRY``,
        else 30 s. SQLite does not retry (its busy timeout makes writers wait instead).
    """

    def __init__(
        self,
        db: str | os.PathLike | None = None,
        create: bool = True,
        retry_seconds: float | None = None,
    ) -> None:
        target = db if db is not None else default_db_path()
        text_ = os.fspath(target)
        if "://" in text_:
            url = database_url(text_)
        else:
            path = Path(text_)
            if not path.exists():
                if not create:
                    raise GesticonError(
                        "no such clip library (add a clip to create it)", file=text_
                    )
                path.parent.mkdir(parents=True, exist_ok=True)
            url = f"sqlite:///{path}"
        try:
            parsed = make_url(url)
        except (ArgumentError, ValueError) as e:
            raise GesticonError(f"not a database URL: {e}", file=text_) from None
        #: the library's URL as shown in messages (any password hidden)
        self.url = parsed.render_as_string(hide_password=True)
        shown = text_ if "://" not in text_ else self.url
        self.sqlite = parsed.get_backend_name() == "sqlite"
        self.retry_seconds = _retry_seconds() if retry_seconds is None else retry_seconds
        #: operations retried after a connection failure, since this object was made
        self.retries = 0
        options: dict[str, Any] = {}
        if parsed.get_backend_name() == "postgresql":
            options = {"pool_pre_ping": True, "connect_args": {"connect_timeout": 5}}
        try:
            self.engine: Engine = create_engine(parsed, **options)
        except ModuleNotFoundError as e:
            raise GesticonError(
                f"{parsed.get_backend_name()} needs the {e.name} module"
                + (" (pip install 'facecast[postgresql]')" if e.name == "psycopg" else ""),
                file=shown,
            ) from None
        except ArgumentError as e:  # a scheme SQLAlchemy has no dialect for
            raise GesticonError(f"not a database facecast can open: {e}", file=shown) from None
        if self.sqlite:

            @event.listens_for(self.engine, "connect")
            def _pragmas(dbapi_conn, _record) -> None:
                cur = dbapi_conn.cursor()
                cur.execute("PRAGMA journal_mode=WAL")
                cur.execute("PRAGMA busy_timeout=30000")
                cur.execute("PRAGMA foreign_keys=ON")
                cur.close()

        self._shown = shown
        self._retrying("open the clip library", self.migrate)

    def _retrying(self, what: str, fn: Callable[[], T]) -> T:
        """``fn()``, retried with a growing pause while the server cannot be reached (PostgreSQL
        only, for ``retry_seconds``); any database failure left is one line."""
        deadline = time.monotonic() + self.retry_seconds
        pause = 0.1
        while True:
            try:
                return fn()
            except (OperationalError, InterfaceError) as e:
                if self.sqlite or time.monotonic() + pause > deadline:
                    raise self._failed(what, e) from e
                self.retries += 1
                _log.warning("clip library %s: %s failed (%s); retrying", self.url, what,
                             str(e.orig or e).strip().splitlines()[0])  # fmt: skip
                time.sleep(pause)
                pause = min(pause * 2, 1.0)
            except SQLAlchemyError as e:
                raise self._failed(what, e) from e

    def _failed(self, what: str, e: SQLAlchemyError) -> GesticonError:
        first = str(e.orig if getattr(e, "orig", None) is not None else e).strip()
        first = first.splitlines()[0] if first else e.__class__.__name__
        return GesticonError(f"cannot {what}: {first}", file=self._shown)

    def migrate(self) -> list[int]:
        """Apply pending migrations; returns the versions applied."""
        applied: list[int] = []
        with self.engine.connect() as conn:
            locked = conn.dialect.name == "postgresql"
            if locked:
                conn.execute(text("SELECT pg_advisory_lock(:k)"), {"k": _MIGRATION_LOCK})
                conn.commit()
            try:
                with conn.begin():
                    migrations_table.create(conn, checkfirst=True)
                for version, name, steps in MIGRATIONS:
                    for attempt in range(3):
                        try:
                            with conn.begin():
                                if self._migrated(conn, version):
                                    break
                                if version == 1:
                                    metadata.create_all(conn, tables=[clips, tags])
                                for step in steps:
                                    if callable(step):
                                        step(conn)
                                    else:
                                        conn.exec_driver_sql(step)
                                conn.execute(insert(migrations_table).values(
                                    version=version, name=name, applied=_now()))  # fmt: skip
                            applied.append(version)
                            _log.info("clip library %s: migration %d (%s) applied",
                                      self.url, version, name)  # fmt: skip
                            break
                        except (IntegrityError, OperationalError):
                            # another SQLite process migrating at the same moment: look again
                            if not self.sqlite or attempt == 2:
                                raise
                            time.sleep(0.2)
            finally:
                if locked:
                    try:
                        if conn.in_transaction():
                            conn.rollback()
                        conn.execute(text("SELECT pg_advisory_unlock(:k)"), {"k": _MIGRATION_LOCK})
                        conn.commit()
                    except SQLAlchemyError:  # the connection broke: the server dropped the lock
                        pass
        return applied

    @staticmethod
    def _migrated(conn: Connection, version: int) -> bool:
        q = select(migrations_table.c.version).where(migrations_table.c.version == version)
        return conn.execute(q).first() is not None

    def schema_version(self) -> int:
        def read() -> int:
            with self.engine.connect() as conn:
                q = select(func.max(migrations_table.c.version))
                return int(conn.execute(q).scalar() or 0)

        return self._retrying("read the clip library", read)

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
        key: str | None = None,
    ) -> int:
        """Store a baked take as a clip; returns its id.

        ``key`` makes the add idempotent: if a clip with that key is stored already, its id is
        returned and nothing is written (a random key is drawn when none is given, which still
        makes the retries after a lost connection store the clip once)."""
        if take.curves is None:
            raise GesticonError("the take has no curves: run facecast bake first")
        _check_fields({"name": name, "category": category, "emotion": emotion,
                       "performer": performer, "notes": notes, "tags": tags_ or []})  # fmt: skip
        if key is not None and not (isinstance(key, str) and 0 < len(key) <= 64):
            raise GesticonError(f"a clip key is 1 to 64 characters, not {key!r}")
        key = key or uuid.uuid4().hex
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
            "clip_key": key,
        }

        def attempt() -> int:
            with self.engine.begin() as conn:
                found = conn.execute(select(clips.c.id).where(clips.c.clip_key == key)).scalar()
                if found is not None:
                    return int(found)
                cid = conn.execute(insert(clips).values(**row)).inserted_primary_key[0]
                for t in dict.fromkeys(tags_ or []):
                    conn.execute(insert(tags).values(clip_id=cid, tag=t))
                return int(cid)

        def once() -> int:
            try:
                return attempt()
            except IntegrityError:  # another client stored this key a moment ago
                return attempt()

        return self._retrying("store the clip", once)

    def update(self, clip_id: int, **fields: Any) -> None:
        """Change classification fields (name, category, emotion, performer, notes, tags)."""
        allowed = {"name", "category", "emotion", "performer", "notes", "tags"}
        bad = set(fields) - allowed
        if bad:
            raise GesticonError(f"cannot change {', '.join(sorted(bad))}")
        _check_fields(fields)  # the rules add applies
        new_tags = fields.pop("tags", None)
        self.get(clip_id)

        def write() -> None:
            with self.engine.begin() as conn:
                conn.execute(
                    update(clips).where(clips.c.id == clip_id).values(**fields, modified=_now())
                )
                if new_tags is not None:
                    conn.execute(delete(tags).where(tags.c.clip_id == clip_id))
                    for t in dict.fromkeys(new_tags):
                        conn.execute(insert(tags).values(clip_id=clip_id, tag=t))

        self._retrying("change the clip", write)

    def remove(self, clip_id: int) -> None:
        self.get(clip_id)

        def write() -> None:
            with self.engine.begin() as conn:
                conn.execute(delete(tags).where(tags.c.clip_id == clip_id))
                conn.execute(delete(clips).where(clips.c.id == clip_id))

        self._retrying("remove the clip", write)

    # -- reading

    def _clips(self, where=None) -> list[Clip]:
        cols = [c for c in clips.c if c.name != "take"]
        q = select(*cols).order_by(clips.c.id)
        if where is not None:
            q = q.where(where)

        def read():
            with self.engine.connect() as conn:
                rows = conn.execute(q).mappings().all()
                # in one order on every backend (PostgreSQL keeps no insertion order: after a
                # crash and recovery its rows come back in another)
                tq = select(tags.c.clip_id, tags.c.tag).order_by(tags.c.clip_id, tags.c.tag)
                if where is not None:
                    tq = tq.where(tags.c.clip_id.in_(select(clips.c.id).where(where)))
                return rows, conn.execute(tq).all()

        rows, tag_rows = self._retrying("read the clip library", read)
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
        """Clips matching every given criterion; ``text`` looks in name, notes, performer, tags
        (case-insensitive, taken literally: ``%`` and ``_`` are characters, not wildcards)."""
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
            conds.append(
                or_(
                    clips.c.name.icontains(text, autoescape=True),
                    clips.c.notes.icontains(text, autoescape=True),
                    clips.c.performer.icontains(text, autoescape=True),
                    clips.c.id.in_(
                        select(tags.c.clip_id).where(tags.c.tag.icontains(text, autoescape=True))
                    ),
                )
            )
        where = None
        for c in conds:
            where = c if where is None else (where & c)
        return self._clips(where)

    def _take_bytes(self, clip_id: int) -> bytes:
        self.get(clip_id)

        def read() -> bytes:
            with self.engine.connect() as conn:
                q = select(clips.c.take).where(clips.c.id == clip_id)
                return conn.execute(q).scalar_one()

        return self._retrying("read the clip", read)

    def take(self, clip_id: int) -> Take:
        """The clip's take (curves, and the raw stream when it was kept)."""
        return Take.from_bytes(self._take_bytes(clip_id), f"gesticon clip {clip_id}")

    def integrity(self, takes: bool = True) -> list[str]:
        """What is wrong with the library, one line each (empty: nothing): the database's own
        check (SQLite), the schema version, tags of missing clips, a tag twice on one clip, a
        key on two clips, and with ``takes`` every clip's take read back against its record
        (fps, duration, raw stream kept or not)."""
        problems: list[str] = []

        def read():
            with self.engine.connect() as conn:
                own = []
                if self.sqlite:
                    own = [r[0] for r in conn.exec_driver_sql("PRAGMA integrity_check")]
                orphans = conn.execute(
                    select(tags.c.clip_id, tags.c.tag).where(
                        tags.c.clip_id.not_in(select(clips.c.id))
                    )
                ).all()
                twice = conn.execute(
                    select(tags.c.clip_id, tags.c.tag, func.count())
                    .group_by(tags.c.clip_id, tags.c.tag)
                    .having(func.count() > 1)
                ).all()
                keys = conn.execute(
                    select(clips.c.clip_key, func.count())
                    .where(clips.c.clip_key.is_not(None))
                    .group_by(clips.c.clip_key)
                    .having(func.count() > 1)
                ).all()
                return own, orphans, twice, keys

        own, orphans, twice, keys = self._retrying("check the clip library", read)
        problems += [f"database check: {r}" for r in own if r != "ok"]
        latest = MIGRATIONS[-1][0]
        if (version := self.schema_version()) != latest:
            problems.append(f"schema version {version}, not {latest}")
        problems += [f"tag {t!r} belongs to no clip (clip id {cid})" for cid, t in orphans]
        problems += [f"clip {cid} has the tag {t!r} {n} times" for cid, t, n in twice]
        problems += [f"key {k!r} is on {n} clips" for k, n in keys]
        if takes:
            for clip in self.list():
                try:
                    t = self.take(clip.id)
                except FacecastError as e:
                    problems.append(f"clip {clip.id}: its take cannot be read: {e.message}")
                    continue
                cs = t.curves
                if cs is None:
                    problems.append(f"clip {clip.id}: its take has no curves")
                    continue
                last = float(cs.x.max()) if cs.keys else 0.0
                if cs.fps != clip.fps or abs(last / cs.fps - clip.duration) > 1e-9:
                    problems.append(f"clip {clip.id}: fps or duration differ from its take")
                if clip.has_raw == bool(t.meta.get("raw_dropped")):
                    problems.append(f"clip {clip.id}: has_raw differs from its take")
        return problems

    # -- files

    def export_clip(self, clip_id: int, path: str | os.PathLike) -> Path:
        """Write a clip file (``.fcclip``: zip of ``clip.json`` and the clip's ``.fctake``)."""
        import zipfile

        clip = self.get(clip_id)
        path = Path(path)
        data = self._take_bytes(clip_id)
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
