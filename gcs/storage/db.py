"""Opening a database: a URL or a path in, a checked, migrated engine out.

``--db`` takes any SQLAlchemy URL (``postgresql+psycopg://user:pw@host/db``) or a file path,
which means SQLite; the default is ``$DECKHAND_DB``, else ``./deckhand.db`` (the
configuration's default too). SQLite runs in WAL mode with ``synchronous=NORMAL`` (a commit
survives the process being killed; only a power cut can take the last one), foreign keys on,
and real transactions (DDL included) through SQLAlchemy's pysqlite recipe. Every failure is a
``StorageError`` with a one-line message.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, create_engine, event, exc, make_url
from sqlalchemy.engine import URL

DEFAULT_DB = "deckhand.db"
ENV_DB = "DECKHAND_DB"


class StorageError(Exception):
    """A database that cannot be used; the message is one line for the operator."""


def resolve_url(db: str | None) -> str:
    """The SQLAlchemy URL for ``--db`` (a URL, a path, or nothing for the default)."""
    db = db or os.environ.get(ENV_DB) or DEFAULT_DB
    if "://" in db:
        return db
    return f"sqlite:///{Path(db).expanduser().resolve()}"


def _parse(url: str) -> URL:
    try:
        return make_url(url)
    except (exc.ArgumentError, ValueError):
        raise StorageError(
            f"not a database URL or path: {url!r} (try a file path, sqlite:///PATH or "
            "postgresql+psycopg://USER:PASSWORD@HOST/DB)"
        ) from None


def _check_sqlite_path(url: URL, must_exist: bool) -> None:
    database = url.database or ""
    if database in ("", ":memory:") or database.startswith("file:"):
        return
    path = Path(database)
    if not path.parent.is_dir():
        raise StorageError(f"database directory {path.parent} does not exist")
    if must_exist and not path.exists():
        raise StorageError(f"no database at {path}")
    if path.exists() and not os.access(path, os.R_OK):
        raise StorageError(f"database {path} is not readable")


def _sqlite_pragmas(dbapi_conn: Any, _record: Any) -> None:
    dbapi_conn.isolation_level = None  # we emit BEGIN ourselves, below
    cur = dbapi_conn.cursor()
    cur.execute("PRAGMA busy_timeout=10000")
    cur.execute("PRAGMA journal_mode=WAL")
    cur.execute("PRAGMA synchronous=NORMAL")
    cur.execute("PRAGMA foreign_keys=ON")
    cur.close()


def _sqlite_begin(conn: Any) -> None:
    conn.exec_driver_sql("BEGIN")


def create_engine_for(db: str | None, *, must_exist: bool = False) -> Engine:
    """An engine for ``--db``, with SQLite's pragmas; no connection is made yet."""
    url = _parse(resolve_url(db))
    if url.get_backend_name() == "sqlite":
        _check_sqlite_path(url, must_exist)
    try:
        engine = create_engine(url, pool_pre_ping=url.get_backend_name() != "sqlite")
    except exc.NoSuchModuleError:
        raise StorageError(f"unknown kind of database in {url.drivername!r}") from None
    except (exc.ArgumentError, ImportError) as e:
        raise StorageError(f"cannot use database {url.render_as_string()}: {e}") from None
    if url.get_backend_name() == "sqlite":
        event.listen(engine, "connect", _sqlite_pragmas)
        event.listen(engine, "begin", _sqlite_begin)
    return engine


def describe_error(e: BaseException) -> str:
    """One line for a database error: the driver's own first line, without SQL or a URL."""
    orig = getattr(e, "orig", None) or e
    text = str(orig).strip().splitlines()
    return text[0] if text else type(orig).__name__


def open_database(db: str | None, *, create: bool = True) -> Engine:
    """An engine on a database at this deckhand's schema revision.

    A new, empty database is created by running the migrations (when ``create``); one at an
    older revision is refused with a pointer to ``deckhand db upgrade``; one from a newer
    deckhand is refused outright.
    """
    from gcs.storage import migrate

    engine = create_engine_for(db, must_exist=not create)
    try:
        migrate.ensure_current(engine, create=create)
    except exc.SQLAlchemyError as e:
        engine.dispose()
        raise StorageError(
            f"cannot open database {safe_url(engine)}: {describe_error(e)}"
        ) from None
    except StorageError:
        engine.dispose()
        raise
    return engine


def safe_url(engine: Engine) -> str:
    """The engine's URL with any password hidden, for messages and logs."""
    return engine.url.render_as_string(hide_password=True)
