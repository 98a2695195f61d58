"""What the storage commands share: one-line errors and a progress bar only on a terminal."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Protocol


def error(command: str, message: str) -> int:
    """Print ``deckhand CMD: error: MESSAGE`` on stderr; the exit status of a runtime failure."""
    print(f"deckhand {command}: error: {message}", file=sys.stderr)
    return 1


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
