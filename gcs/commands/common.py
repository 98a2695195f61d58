"""What the commands share: one-line errors, a run on a database, a progress bar on a tty."""

from __future__ import annotations

import sys
from collections.abc import Callable, Coroutine, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from sqlalchemy import Engine


def error(command: str, message: str) -> int:
    """Print ``deckhand CMD: error: MESSAGE`` on stderr; the exit status of a runtime failure."""
    print(f"deckhand {command}: error: {message}", file=sys.stderr)
    return 1


def run_on_database(
    command: str,
    db: str | None,
    main: Callable[[Engine], Coroutine[Any, Any, int]],
    speedup: float = 1.0,
) -> int:
    """Open the database, run ``main(engine)`` to the end, and dispose of the engine.

    What the recording commands (log, bridge, console) share: a database that cannot be opened
    or written is a one-line error and exit status 1, never a traceback. ``speedup`` other than
    1 runs ``main`` on a clock that many times faster than real time (``bridge.clock``).
    """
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
