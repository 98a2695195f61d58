"""Clocks for everything that runs: real time, real time sped up, and virtual lockstep time.

The clock of a run is its asyncio event loop's ``time()``. Every component reads ``now`` from
``loop.time()`` (or takes it as an argument, sans-IO) and waits with ``asyncio.sleep``, so the
same code runs in the field and many times faster than real time in a simulation:

- ``speedup=1``: the ordinary event loop on the monotonic clock.
- ``speedup=N``: a loop whose time runs N times faster than the monotonic clock; every wait
  is N times shorter. Real sockets and pseudo-terminals keep working. With ``elastic`` (a whole
  simulation in one process: the demo) the clock stands still while the loop is more than
  ``ELASTIC_LAG_S`` behind its own timers, so a machine too busy for N times real time runs the
  simulation slower instead of letting it fall behind its clock (a simulated platform whose
  frames, numbered at 20 Hz, arrive at 11 Hz: the bridge rightly rejects them as a jump).
- ``speedup=None`` (virtual, lockstep): a loop whose time stands still while anything is
  ready to run and jumps to the next timer when nothing is. It runs as fast as the CPU allows.
  I/O that is already readable is always handled before time jumps; ``io_grace_s`` waits that
  long in real time for late I/O (a pseudo-terminal's line discipline delivers a little later
  than a loopback socket) before each jump. Work handed to a thread with
  ``run_in_executor`` (the recorder's database writes) holds time still until it is done, so
  a slow commit never looks like a silent link or a stale target.
"""

from __future__ import annotations

import asyncio
import selectors
import time
from collections.abc import Awaitable, Callable, Coroutine
from typing import Any, TypeVar

T = TypeVar("T")


class _ScaledSelector(selectors.DefaultSelector):
    """Waits 1/speedup of what the loop asks for."""

    def __init__(self, speedup: float) -> None:
        super().__init__()
        self._speedup = speedup

    def select(self, timeout: float | None = None) -> list[tuple[selectors.SelectorKey, int]]:
        if timeout is not None and timeout > 0:
            timeout /= self._speedup
        return super().select(timeout)


class ScaledTimeLoop(asyncio.SelectorEventLoop):
    """An event loop whose clock runs ``speedup`` times faster than the monotonic clock."""

    def __init__(self, speedup: float, start: float = 0.0) -> None:
        super().__init__(_ScaledSelector(speedup))
        if speedup <= 0:
            self.close()  # built, so that it is not left half made
            raise ValueError(f"speedup must be positive, got {speedup}")
        self.speedup = speedup
        self._origin = time.monotonic()
        self._start = start

    def time(self) -> float:
        return self._start + (time.monotonic() - self._origin) * self.speedup


#: How far an elastic loop's clock may run ahead of its most overdue timer: one fix period.
ELASTIC_LAG_S = 0.05


class ElasticTimeLoop(ScaledTimeLoop):
    """A ``ScaledTimeLoop`` whose clock waits for its timers.

    Before each iteration: while the earliest timer is more than ``max_lag_s`` overdue, time
    stands still (the callbacks due run on a frozen clock); once the loop has caught up it runs
    on from where it stood, never backwards. A timer scheduled in the past on purpose stops the
    clock for one iteration only (it runs in that iteration). On an idle machine it is the
    ``ScaledTimeLoop`` itself.
    """

    def __init__(
        self, speedup: float, start: float = 0.0, max_lag_s: float = ELASTIC_LAG_S
    ) -> None:
        super().__init__(speedup, start)
        self.max_lag_s = max_lag_s
        self._frozen: float | None = None
        #: Time the clock has stood still (seconds of loop time): how much slower than N it ran.
        self.held_s = 0.0

    def time(self) -> float:
        frozen = self._frozen
        return super().time() if frozen is None else frozen

    def _overdue_s(self, now: float) -> float:
        scheduled: list[asyncio.TimerHandle] = getattr(self, "_scheduled", [])
        if not scheduled or scheduled[0].cancelled():
            return 0.0
        return now - scheduled[0].when()

    def _run_once(self) -> None:
        frozen = self._frozen
        if frozen is None:
            now = self.time()
            if self._overdue_s(now) > self.max_lag_s:
                self._frozen = now
        elif self._overdue_s(frozen) <= self.max_lag_s:
            self._frozen = None
            running = super().time()
            self.held_s += running - frozen
            self._origin += (running - frozen) / self.speedup  # on from where it stood
        super()._run_once()  # type: ignore[misc]


#: How long a virtual loop waits, for real, at a time while a worker thread is busy.
WORKER_POLL_S = 0.05


class _VirtualSelector(selectors.DefaultSelector):
    def __init__(self, loop_time: list[float], io_grace_s: float, busy: list[int]) -> None:
        super().__init__()
        self._now = loop_time
        self._grace = io_grace_s
        self._busy = busy

    def select(self, timeout: float | None = None) -> list[tuple[selectors.SelectorKey, int]]:
        events = super().select(0)
        if events or timeout == 0:
            return events
        if self._busy[0]:
            # Work handed to a thread is under way: time stands still until it is done (its
            # completion wakes the loop through its self-pipe), so a database commit does not
            # look like seconds of silence on every link.
            return super().select(WORKER_POLL_S)
        if self._grace > 0:
            events = super().select(self._grace)
            if events:
                return events
        if timeout is None:
            # No timer at all: only outside I/O can wake the loop, so wait for it for real.
            return super().select(None)
        self._now[0] += timeout
        return []


class VirtualTimeLoop(asyncio.SelectorEventLoop):
    """Lockstep virtual time: jumps to the next timer whenever nothing is ready."""

    def __init__(self, start: float = 0.0, io_grace_s: float = 0.0) -> None:
        self._vnow = [start]
        self._busy = [0]
        super().__init__(_VirtualSelector(self._vnow, io_grace_s, self._busy))
        self.speedup = float("inf")

    def time(self) -> float:
        return self._vnow[0]

    def run_in_executor(  # type: ignore[override]
        self, executor: Any, func: Callable[..., T], *args: Any
    ) -> asyncio.Future[T]:
        """As asyncio's, and virtual time does not pass while the work is under way."""
        fut = super().run_in_executor(executor, func, *args)
        self._busy[0] += 1
        fut.add_done_callback(self._worker_done)
        return fut

    def _worker_done(self, _fut: asyncio.Future[Any]) -> None:
        self._busy[0] -= 1


def new_event_loop(
    speedup: float | None = 1.0, io_grace_s: float = 0.0, elastic: bool = False
) -> asyncio.AbstractEventLoop:
    """The loop for a run: real (1), sped up (N > 1 or a slow-down below 1), or virtual (None);
    ``elastic`` (a real or sped-up clock) waits for its timers (``ElasticTimeLoop``)."""
    if speedup is None:
        return VirtualTimeLoop(io_grace_s=io_grace_s)
    if elastic:
        return ElasticTimeLoop(speedup)
    if speedup == 1.0:
        return asyncio.new_event_loop()
    return ScaledTimeLoop(speedup)


def run(
    main: Coroutine[Any, Any, T],
    speedup: float | None = 1.0,
    io_grace_s: float = 0.0,
    elastic: bool = False,
) -> T:
    """``asyncio.run`` on the clock asked for."""
    factory = lambda: new_event_loop(speedup, io_grace_s, elastic)  # noqa: E731
    with asyncio.Runner(loop_factory=factory) as runner:
        return runner.run(main)


async def every(
    period_s: float, step: Callable[[float], Awaitable[None] | None], *, catch_up: bool = True
) -> None:
    """Call ``step(now)`` at a fixed period of loop time, forever (until cancelled).

    With ``catch_up`` a late wake-up runs the missed steps at once (each with its own
    nominal ``now``), so a fixed-rate simulation keeps its rate whatever the machine's load.
    A step may return an awaitable; the next step waits for it. An exception in a step ends
    ``every`` with that exception. Steps run as timer callbacks, not as task wake-ups, which
    costs a quarter of the time per step (fixed-rate physics is hundreds of steps a second).
    """
    loop = asyncio.get_running_loop()
    done: asyncio.Future[None] = loop.create_future()
    tick = loop.time()
    handle: asyncio.Handle | None = None
    pending: asyncio.Future[None] | None = None

    def schedule() -> None:
        nonlocal tick, handle
        tick += period_s
        if not catch_up:
            now = loop.time()
            if now > tick + period_s:
                tick = now
        handle = loop.call_at(tick, fire)

    def after(fut: asyncio.Future[None]) -> None:
        nonlocal pending
        pending = None
        if fut.cancelled() or done.done():
            return
        exc = fut.exception()
        if exc is not None:
            done.set_exception(exc)
        else:
            schedule()

    def fire() -> None:
        nonlocal handle, pending
        handle = None
        try:
            result = step(tick)
        except Exception as exc:
            if not done.done():
                done.set_exception(exc)
            return
        if result is None:
            schedule()
        else:
            pending = asyncio.ensure_future(_awaited(result))
            pending.add_done_callback(after)

    handle = loop.call_soon(fire)
    try:
        await done
    finally:
        if handle is not None:
            handle.cancel()
        if pending is not None:
            pending.cancel()


async def _awaited(awaitable: Awaitable[None]) -> None:
    await awaitable
