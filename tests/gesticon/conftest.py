"""The Gesticon's backends: SQLite in a temporary folder, and a real PostgreSQL server started for
the run (``tests/gesticon/postgres.py``), stopped and removed at the end."""

from __future__ import annotations

import pytest

from tests.gesticon.postgres import NoPostgres, Server


@pytest.fixture(scope="session")
def pg_server():
    pytest.importorskip("psycopg", reason="the postgresql extra (psycopg 3) is not installed")
    try:
        server = Server()
    except NoPostgres as e:
        pytest.skip(str(e))
    yield server
    server.stop()


@pytest.fixture
def pg_url(pg_server) -> str:
    """The URL of a new, empty database on the test server."""
    return pg_server.new_database()


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request, tmp_path) -> str:
    """A new library's location on each backend: a SQLite file, a PostgreSQL database."""
    if request.param == "sqlite":
        return str(tmp_path / "g.sqlite")
    return request.getfixturevalue("pg_url")
