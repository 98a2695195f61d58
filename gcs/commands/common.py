"""What the commands share: one-line errors, a run on a database, a progress bar on a tty."""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Coroutine, Iterator
from contextlib import closing, contextmanager
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    import argparse

    from sqlalchemy import Engine

    from bridge.config import Config


def error(command: str, message: str) -> int:
    """Print ``deckhand CMD: error: MESSAGE`` on stderr; the exit status of a runtime failure."""
    print(f"deckhand {command}: error: {message}", file=sys.stderr)
    return 1


def database_of(args: argparse.Namespace, config: Config) -> str | None:
    """The database of a command with ``--config``: ``--db``, else the file's ``[database] url``
    when it names one, else None: the one default (``$DECKHAND_DB``, else ``./deckhand.db``)."""
    from bridge.config import DatabaseConfig

    if args.db:
        return str(args.db)
    if config.database.url != DatabaseConfig().url:
        return config.database.url
    return None


def fresh_sqlite_file(db: str | None) -> Path | None:
    """The SQLite file ``db`` (``--db``, else the default) names, when it does not exist yet."""
    from sqlalchemy import exc, make_url

    from gcs.storage.db import resolve_url

    try:
        url = make_url(resolve_url(db))
    except (exc.ArgumentError, ValueError):
        return None
    database = url.database or ""
    if url.get_backend_name() != "sqlite" or database in ("", ":memory:"):
        return None
    path = Path(database.removeprefix("file:").split("?")[0])
    return None if path.exists() else path


def discard_if_empty(path: Path | None) -> None:
    """Remove the database file at ``path`` (and its -wal, -shm) if no table holds a row.

    For a command that failed: the file it created (the migrations' tables) goes again, but a
    row anyone recorded into it in the meantime keeps it.
    """
    import sqlite3

    if path is None or not path.exists():
        return
    try:
        with closing(sqlite3.connect(f"file:{path}?mode=ro", uri=True)) as conn:
            tables = [
                r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")
            ]
            tables = [t for t in tables if t != "alembic_version"]
            if any(conn.execute(f'SELECT 1 FROM "{t}" LIMIT 1').fetchone() for t in tables):
                return
    except sqlite3.Error:
        return
    for p in (path, Path(f"{path}-wal"), Path(f"{path}-shm")):
        p.unlink(missing_ok=True)


def created_only_on_success(db: str | None, main: Callable[[], int]) -> int:
    """Run ``main()``; if it fails (non-zero, or raises), remove the SQLite file it created.

    Nothing is created by a command that fails: ``deckhand log`` whose link cannot be opened,
    an import with nothing in it, leave no ``./deckhand.db`` behind.
    """
    fresh = fresh_sqlite_file(db)
    status = 1
    try:
        status = main()
        return status
    finally:
        if status != 0:
            discard_if_empty(fresh)


def run_on_database(
    command: str,
    db: str | None,
    main: Callable[[Engine], Coroutine[Any, Any, int]],
    speedup: float = 1.0,
) -> int:
    """Open the database, run ``main(engine)`` to the end, and dispose of the engine.

    What the recording commands (log, bridge, console) share: a database that cannot be opened
    or written is a one-line error and exit status 1, never a traceback; a database file this
    run created is removed again when it fails without recording anything. ``speedup`` other
    than 1 runs ``main`` on a clock that many times faster than real time (``bridge.clock``).
    """
    return created_only_on_success(db, lambda: _run_on_database(command, db, main, speedup))


def _run_on_database(
    command: str,
    db: str | None,
    main: Callable[[Engine], Coroutine[Any, Any, int]],
    speedup: float,
) -> int:
    from sqlalchemy import exc

    from bridge import clock
    from gcs.storage.db import StorageError, describe_error, open_database, safe_url

    try:
        engine = open_database(db)
    except StorageError as e:
        return error(command, str(e))
    try:
        return clock.run(main(engine), speedup=speedup)
    except StorageError as e:
        return error(command, str(e))
    except exc.SQLAlchemyError as e:
        return error(command, f"cannot record into {safe_url(engine)}: {describe_error(e)}")
    finally:
        engine.dispose()
        sys.stderr.flush()


class StopSignals:
    """SIGTERM and Ctrl-C (SIGINT) noted, not fatal, while the ``with`` block runs.

    A run polls ``received`` and ends as it would at its own end (the session closed, the
    report written); a second signal of the same kind acts at once (the handler it replaced).
    ``status`` is the conventional exit status then: 128 + the signal's number.
    """

    SIGNALS = (signal.SIGTERM, signal.SIGINT)

    def __init__(self) -> None:
        self.received: signal.Signals | None = None
        self._old: dict[signal.Signals, Any] = {}

    def __enter__(self) -> StopSignals:
        self._old = {sig: signal.signal(sig, self._on) for sig in self.SIGNALS}
        return self

    def __exit__(self, *_exc: object) -> None:
        for sig, handler in self._old.items():
            signal.signal(sig, handler)

    def _on(self, signum: int, _frame: FrameType | None) -> None:
        sig = signal.Signals(signum)
        self.received = self.received or sig
        signal.signal(sig, self._old[sig])

    @property
    def status(self) -> int:
        assert self.received is not None
        return 128 + int(self.received)


class Progress(Protocol):
    def advance(self, amount: float) -> None: ...


class _Quiet:
    def advance(self, amount: float) -> None:
        pass


class _Bar:
    def __init__(self, bar: object, task: object) -> None:
        self._bar = bar
        self._task = task

    def advance(self, amount: float) -> None:
        self._bar.advance(self._task, amount)  # type: ignore[attr-defined]


@contextmanager
def progress(description: str, total: float | None) -> Iterator[Progress]:
    """A rich progress bar on stderr when it is a terminal; nothing at all when piped."""
    if not sys.stderr.isatty():
        yield _Quiet()
        return
    from rich.console import Console
    from rich.progress import Progress as RichProgress

    with RichProgress(console=Console(stderr=True), transient=True) as bar:
        yield _Bar(bar, bar.add_task(description, total=total))
