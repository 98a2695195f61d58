"""An in-process transport for tests and fixtures: ``memory:NAME``.

Every memory link opened with the same NAME (in one process) is on one bus: bytes sent on one
arrive, on the next loop iteration, at all the others. ``memory_pair(name)`` returns two such
links, unopened. ``drop(name)`` takes the bus down (each member sees ``down`` and reconnects
when a member reopens), which lets tests exercise the reconnection path without sockets.
"""

from __future__ import annotations

import asyncio
from typing import ClassVar

from bridge.links.base import Backend, Sink
from bridge.links.url import LinkUrl


class MemoryBackend(Backend):
    """One member of a named in-process bus."""

    _buses: ClassVar[dict[str, set[MemoryBackend]]] = {}
    _down: ClassVar[set[str]] = set()

    def __init__(self, url: LinkUrl, baud: int | None = None) -> None:
        assert url.device is not None
        self.bus = url.device
        self.baud = baud
        self._sink: Sink | None = None
        self._loop: asyncio.AbstractEventLoop | None = None

    async def open(self, sink: Sink) -> None:
        if self.bus in self._down:
            raise ConnectionRefusedError(111, f"memory bus {self.bus} is down")
        self._loop = asyncio.get_running_loop()
        self._sink = sink
        self._buses.setdefault(self.bus, set()).add(self)

    def retry_first_open(self, exc: OSError) -> bool:
        return True

    def write(self, data: bytes) -> bool:
        members = self._buses.get(self.bus, set())
        if self not in members or self._loop is None:
            return False
        for other in members:
            if other is not self and other._sink is not None:
                self._loop.call_soon(other._sink.received, data)
        return True

    def close(self) -> None:
        members = self._buses.get(self.bus)
        if members is not None:
            members.discard(self)
            if not members:
                del self._buses[self.bus]

    @classmethod
    def drop(cls, bus: str, *, stay_down: bool = False) -> None:
        """Every member of ``bus`` loses its connection; with ``stay_down`` reopens fail."""
        if stay_down:
            cls._down.add(bus)
        for member in list(cls._buses.get(bus, ())):
            if member._sink is not None:
                member._sink.lost(f"memory bus {bus} dropped")

    @classmethod
    def restore(cls, bus: str) -> None:
        """Let members of ``bus`` reopen after ``drop(bus, stay_down=True)``."""
        cls._down.discard(bus)
