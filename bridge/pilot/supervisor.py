"""The pilot's supervisor: whatever raises inside it is a fault, never the end of the bridge.

``Supervisor(on_fault)`` wraps every step the pilot takes (``call(where, fn, *args)``: a station
event, a mission tick, a heartbeat, an operator action, a command to the backend) and every task
it runs (``run(tasks)``, each kept by ``keep(where, factory)``: restarted ``RESTART_S`` after it
raises, or after it ends when it should not; ``cancel()`` ends them). A fault is counted
(``faults``). One not seen before (by its one-line text: the same exception met on two paths is
one fault) is logged with its traceback on the ``deckhand.pilot`` logger and handed to
``on_fault(where, text)``, which raises the alarm and puts the helicopter in its safe state. A
fault repeating at 20 Hz is therefore one alarm and one traceback, and at most
``MAX_FAULT_ALARMS`` different ones are reported (the rest are only counted).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass
from typing import ParamSpec

P = ParamSpec("P")
log = logging.getLogger("deckhand.pilot")

#: Different faults reported (alarm and traceback); further ones are counted only.
MAX_FAULT_ALARMS = 16
#: Loop time before a task that raised (or ended) is started again.
RESTART_S = 1.0

FaultHandler = Callable[[str, str], None]


@dataclass(frozen=True, slots=True)
class Task:
    """A task the supervisor keeps running: its name (where a fault is), what it runs, and
    whether it may end (the event stream ends with the station) or must not (a timer)."""

    where: str
    factory: Callable[[], Awaitable[None]]
    may_end: bool = False


def one_line(exc: BaseException) -> str:
    """The exception as one line: its type and the first line of its message."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


class Supervisor:
    """Turns exceptions into counted faults; ``on_fault`` hears each new one once."""

    def __init__(self, on_fault: FaultHandler) -> None:
        self.on_fault = on_fault
        self.faults = 0
        self._seen: set[str] = set()
        self._tasks: list[asyncio.Task[None]] = []

    async def run(self, tasks: Sequence[Task]) -> None:
        """Run every task under ``keep`` until the first that may end ends (or one is
        cancelled); then the others are cancelled."""
        loop = asyncio.get_running_loop()
        self._tasks = [
            loop.create_task(self.keep(t.where, t.factory, may_end=t.may_end), name=t.where)
            for t in tasks
        ]
        try:
            done, _ = await asyncio.wait(self._tasks, return_when=asyncio.FIRST_COMPLETED)
            for task in done:
                task.result()
        finally:
            await self.cancel()

    async def cancel(self) -> None:
        """Cancel the tasks ``run`` started and wait for them to end."""
        tasks, self._tasks = self._tasks, []
        for task in tasks:
            task.cancel()
        for task in tasks:
            with contextlib.suppress(asyncio.CancelledError):
                await task

    def call(self, where: str, fn: Callable[P, object], *args: P.args, **kwargs: P.kwargs) -> None:
        """``fn(*args)``; an exception from it is a fault at ``where``."""
        try:
            fn(*args, **kwargs)
        except Exception as exc:
            self.fault(where, exc)

    def fault(self, where: str, exc: BaseException) -> None:
        """Count a fault; a new one is logged with its traceback and handed to ``on_fault``."""
        self.faults += 1
        text = one_line(exc)
        if text in self._seen or len(self._seen) >= MAX_FAULT_ALARMS:
            return
        self._seen.add(text)
        log.error("internal fault in %s: %s", where, text, exc_info=exc)
        try:
            self.on_fault(where, text)
        except Exception:
            log.exception("handling the internal fault in %s failed", where)

    async def keep(
        self, where: str, factory: Callable[[], Awaitable[None]], *, may_end: bool = False
    ) -> None:
        """Run ``factory()`` until cancelled, again after each fault.

        With ``may_end`` a return ends it (the pilot's event stream ends with the station);
        otherwise a return is a fault too: a timer or the backend stopping on its own.
        """
        while True:
            try:
                await factory()
                if may_end:
                    return
                raise RuntimeError(f"{where} stopped on its own")
            except Exception as exc:
                self.fault(where, exc)
            await asyncio.sleep(RESTART_S)
