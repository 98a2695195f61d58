"""Helpers shared by the link and station tests (put on sys.path by the conftest files)."""

from __future__ import annotations

import asyncio
import contextlib
import os
from collections.abc import Callable

from bridge.links import Backoff, LinkEvent

FAST = Backoff(initial_s=0.02, max_s=0.2)


class Recorder:
    """Collects what a link delivers."""

    def __init__(self) -> None:
        self.chunks: list[tuple[bytes, float]] = []
        self.events: list[LinkEvent] = []

    def data(self, data: bytes, now: float) -> None:
        self.chunks.append((data, now))

    def event(self, ev: LinkEvent) -> None:
        self.events.append(ev)

    @property
    def received(self) -> bytes:
        return b"".join(c for c, _ in self.chunks)

    def kinds(self) -> list[str]:
        return [e.kind for e in self.events]


async def wait_for(cond: Callable[[], bool], timeout_s: float = 10.0) -> None:
    """Poll ``cond`` until it holds; fail after ``timeout_s`` of loop time."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    while not cond():
        if loop.time() > deadline:
            raise AssertionError("condition not met before the deadline")
        await asyncio.sleep(0.005)


class Pty:
    """A pseudo-terminal pair; the test writes and reads the master side."""

    def __init__(self) -> None:
        self.master, self.slave = os.openpty()
        self.path = os.ttyname(self.slave)

    def close(self) -> None:
        for fd in (self.master, self.slave):
            with contextlib.suppress(OSError):
                os.close(fd)
