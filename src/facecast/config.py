"""facecast's configuration in one place: the environment variables it reads, its folders and
its configuration file.

=========================== =================================================================
variable                    meaning
=========================== =================================================================
``FACECAST_ASSETS``         the MakeHuman data folder or packed ``.npz`` (``--assets``)
``FACECAST_GESTICON``       the clip library (path or SQLAlchemy URL; ``--db``)
``FACECAST_GESTICON_RETRY`` seconds a PostgreSQL client retries a lost connection (default 30)
``FACECAST_BLENDER_PYTHON`` a Python with Blender's ``bpy`` wheel and ``facecast_blender``
``FACECAST_MEDIAPIPE_MODEL`` another ``face_landmarker.task`` (``--model``)
``FACECAST_DEBUG``          set: a failure prints its traceback, not only its one line
``FACECAST_LOG``            the log level on stderr: debug, info, warning (default), error
=========================== =================================================================

Folders come from platformdirs: on Linux the XDG base directories (``$XDG_CONFIG_HOME``,
``$XDG_DATA_HOME``, ``$XDG_CACHE_HOME``, defaulting to ``~/.config``, ``~/.local/share``,
``~/.cache``), each with a ``facecast`` folder; macOS and Windows get their own conventions.
The configuration file is ``config.toml`` in the config folder; today it holds ``[gesticon] db``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import platformdirs

from facecast.errors import DataFileError

__all__ = [
    "ENV",
    "cache_dir",
    "config_path",
    "data_dir",
    "debug",
    "env",
    "settings",
]

#: every environment variable facecast reads, with what it means
ENV = {
    "FACECAST_ASSETS": "the MakeHuman data folder or packed .npz",
    "FACECAST_GESTICON": "the clip library (path or SQLAlchemy URL)",
    "FACECAST_GESTICON_RETRY": "seconds a PostgreSQL client retries a lost connection (30)",
    "FACECAST_BLENDER_PYTHON": "a Python with Blender's bpy wheel and facecast_blender",
    "FACECAST_MEDIAPIPE_MODEL": "another face_landmarker.task",
    "FACECAST_DEBUG": "set: failures print their traceback",
    "FACECAST_LOG": "the log level on stderr: debug, info, warning (default), error",
}


def env(name: str) -> str | None:
    """The value of one of facecast's environment variables (:data:`ENV`), None when unset or
    empty."""
    if name not in ENV:
        raise KeyError(f"{name} is not one of facecast's environment variables")
    return os.environ.get(name) or None


def debug() -> bool:
    return env("FACECAST_DEBUG") is not None


def config_path() -> Path:
    """``config.toml`` in the user's configuration folder (Linux: ``$XDG_CONFIG_HOME/facecast``,
    default ``~/.config/facecast``; macOS and Windows: their own, through platformdirs)."""
    return platformdirs.user_config_path("facecast", appauthor=False) / "config.toml"


def data_dir() -> Path:
    """The user's data folder (Linux: ``$XDG_DATA_HOME/facecast``, default
    ``~/.local/share/facecast``): the default clip library lives here."""
    return platformdirs.user_data_path("facecast", appauthor=False)


def cache_dir() -> Path:
    """The user's cache folder (Linux: ``$XDG_CACHE_HOME/facecast``, default
    ``~/.cache/facecast``): the converted character data."""
    return platformdirs.user_cache_path("facecast", appauthor=False)


def settings() -> dict[str, Any]:
    """The configuration file's contents (empty when there is none).

    Raises
    ------
    DataFileError
        A file that is not TOML (naming it).
    """
    import tomllib

    path = config_path()
    if not path.is_file():
        return {}
    try:
        return tomllib.loads(path.read_text("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise DataFileError(f"bad configuration: {e}", file=str(path)) from e
