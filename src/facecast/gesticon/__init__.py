"""The Gesticon: the paper's repository of classified, reusable animation units, on SQL
(SQLAlchemy; a SQLite file by default)."""

from facecast.gesticon.library import Clip, Gesticon, default_db_path

__all__ = ["Clip", "Gesticon", "default_db_path"]
