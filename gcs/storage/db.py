"""Opening a database: a URL or a path in, a checked, migrated engine out.

``--db`` takes any SQLAlchemy URL (``postgresql+psycopg://user:pw@host/db``) or a file path,
which means SQLite; the default is ``$DECKHAND_DB``, else ``./deckhand.db`` (the
configuration's default too). SQLite runs in WAL mode with ``synchronous=NORMAL`` (a commit
survives the process being killed; only a power cut can take the last one), foreign keys on,
and real transactions (DDL included) through SQLAlchemy's pysqlite recipe. Every failure is a
``StorageError`` with a one-line message.

An SQLite file must pass ``PRAGMA quick_check`` before anything is read from or written to it:
a damaged file is refused, not recorded into. ``open_database(..., read_only=True)`` (what
``sessions``, ``export`` and ``replay`` use) never writes: a file this user may not write (no
permission, an immutable file, a read-only mount such as a USB stick) is opened with SQLite's
``mode=ro``, and also ``immutable=1`` when no writer can be sharing it (no ``-wal`` file, or
none that could be shared), so SQLite creates no ``-wal`` or ``-shm`` file beside it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any
from urllib.parse import quote

from sqlalchemy import Engine, create_engine, event, exc, make_url
from sqlalchemy.engine import URL

from bridge.config import ENV_DB

DEFAULT_DB = "deckhand.db"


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


def _sqlite_read_pragmas(dbapi_conn: Any, _record: Any) -> None:
    """A read-only connection: no journal mode to set (that would be a write)."""
    dbapi_conn.isolation_level = None
    cur = dbapi_conn.cursor()
    cur.execute("PRAGMA busy_timeout=10000")
    cur.close()


def _is_read_only_uri(url: URL) -> bool:
    return (url.database or "").startswith("file:") and url.query.get("mode") == "ro"


def _writable(path: Path) -> bool:
    return os.access(path, os.W_OK) and os.access(path.parent, os.W_OK)


def _read_only_url(url: URL) -> URL:
    """The URL to read a database file without writing anything beside or into it.

    A file we may write is opened as it is (a writer may be recording into it: WAL shares).
    Otherwise ``mode=ro``; with ``immutable=1`` too unless a writer's ``-wal`` file is there
    and its ``-shm`` can be used, since a read-only connection cannot create either.
    """
    database = url.database or ""
    if database in ("", ":memory:") or database.startswith("file:"):
        return url
    path = Path(database)
    if not path.exists() or _writable(path):
        return url
    wal, shm = Path(f"{path}-wal"), Path(f"{path}-shm")
    shared = wal.exists() and (shm.exists() or os.access(path.parent, os.W_OK))
    query = {"mode": "ro", "uri": "true", **({} if shared else {"immutable": "1"})}
    return url.set(database=f"file:{quote(str(path))}", query=query)


def _sqlite_begin(conn: Any) -> None:
    conn.exec_driver_sql("BEGIN")


def create_engine_for(
    db: str | None, *, must_exist: bool = False, read_only: bool = False
) -> Engine:
    """An engine for ``--db``, with SQLite's pragmas; no connection is made yet."""
    url = _parse(resolve_url(db))
    if url.get_backend_name() == "sqlite":
        _check_sqlite_path(url, must_exist)
        if read_only:
            url = _read_only_url(url)
    try:
        engine = create_engine(url, pool_pre_ping=url.get_backend_name() != "sqlite")
    except exc.NoSuchModuleError:
        raise StorageError(f"unknown kind of database in {url.drivername!r}") from None
    except (exc.ArgumentError, ImportError) as e:
        raise StorageError(f"cannot use database {url.render_as_string()}: {e}") from None
    if url.get_backend_name() == "sqlite":
        ro = _is_read_only_uri(url)
        event.listen(engine, "connect", _sqlite_read_pragmas if ro else _sqlite_pragmas)
        event.listen(engine, "begin", _sqlite_begin)
    return engine


def check_integrity(engine: Engine) -> None:
    """Refuse an SQLite database that fails ``PRAGMA quick_check`` (one line names the fault).

    It reads the whole file (seconds for gigabytes) and writes nothing. PostgreSQL checks its
    own pages; there is nothing to do for it here.
    """
    if engine.url.get_backend_name() != "sqlite":
        return
    try:
        with engine.connect() as conn:
            rows = conn.exec_driver_sql("PRAGMA quick_check(1)").scalars().all()
        fault = None if rows == ["ok"] else " ".join(str(r) for r in rows).replace("\n", " ")
    except exc.DatabaseError as e:  # "file is not a database", "disk image is malformed"
        if isinstance(e, exc.OperationalError):
            raise  # locked, cannot open: not damage; the caller's message says what it is
        fault = describe_error(e)
    if fault:
        raise StorageError(
            f"database {safe_url(engine)} is damaged (PRAGMA quick_check: {fault}): refused; "
            "keep it for recovery and use another file"
        )


def describe_error(e: BaseException) -> str:
    """One line for a database error: the driver's own first line, without SQL or a URL."""
    orig = getattr(e, "orig", None) or e
    text = str(orig).strip().splitlines()
    return text[0] if text else type(orig).__name__


def open_database(db: str | None, *, create: bool = True, read_only: bool = False) -> Engine:
    """An engine on a sound database at this deckhand's schema revision.

    A damaged SQLite file is refused (``check_integrity``). A new, empty database is created
    by running the migrations (when ``create``); one at an older revision is refused with a
    pointer to ``deckhand db upgrade``; one from a newer deckhand is refused outright.
    ``read_only`` (implies not ``create``) never writes: see the module's docstring.
    """
    from gcs.storage import migrate

    create = create and not read_only
    engine = create_engine_for(db, must_exist=not create, read_only=read_only)
    try:
        check_integrity(engine)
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
