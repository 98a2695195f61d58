"""The one seam every transport sits behind: ``Link`` owns the shared behaviour.

A backend (serial, UDP, TCP, memory) only knows how to open, write and close, and calls back
``received(data)``, ``lost(reason)``, ``peer(kind, detail)`` and ``foreign(source, detail)``.
``Link`` does the rest once: arrival stamps (``loop.time()`` taken once per chunk, at the
link), byte counters, link events, non-blocking ``send`` and reconnection with exponential
back-off after a drop.

Foreign input (a datagram or a connection from someone other than the pinned peer, see
``bridge.links.peers``) never reaches ``on_data``: the backend drops it and calls ``foreign``,
which counts it in ``counters.foreign`` and announces each new source once as a ``foreign``
link event (up to ``MAX_FOREIGN_SOURCES``, then once more to say the rest go unannounced).

Opening: ``await link.open()`` raises ``LinkOpenError`` (one line) when the link cannot work
at all (a listener's port in use, a bad host, a serial device missing at the first open). A
TCP client whose server is not up yet is not an error: it retries with back-off and reports
``reconnecting`` events. Everything after the first open is an event, never an exception.
"""

from __future__ import annotations

import asyncio
import contextlib
from abc import ABC, abstractmethod
from dataclasses import dataclass

from bridge.links.events import (
    DataCallback,
    EventCallback,
    LinkEvent,
    LinkEventKind,
    LinkOpenError,
    describe,
)
from bridge.links.url import LinkUrl


@dataclass(frozen=True, slots=True)
class Backoff:
    """Reconnection delays: ``initial_s``, multiplied by ``factor`` per failure, capped."""

    initial_s: float = 0.25
    max_s: float = 5.0
    factor: float = 2.0

    def next(self, delay_s: float) -> float:
        return min(self.max_s, delay_s * self.factor)


@dataclass(slots=True)
class LinkCounters:
    """Raw counts of one link since it was created."""

    bytes_in: int = 0
    bytes_out: int = 0
    chunks_in: int = 0
    sends: int = 0
    sends_dropped: int = 0
    ups: int = 0
    downs: int = 0
    errors: int = 0
    #: Datagrams or connections from someone other than the pinned peer: dropped, refused.
    foreign: int = 0


class Sink(ABC):
    """What a backend calls back; implemented by ``Link``."""

    @abstractmethod
    def received(self, data: bytes) -> None: ...

    @abstractmethod
    def lost(self, reason: str) -> None: ...

    @abstractmethod
    def peer(self, kind: LinkEventKind, detail: str) -> None: ...

    @abstractmethod
    def foreign(self, source: str, detail: str) -> None:
        """Input from ``source`` (not the pinned peer) was dropped; ``detail`` says how."""


class Backend(ABC):
    """One transport. ``open`` raises ``OSError`` on failure; ``write`` never blocks."""

    #: Serial baud rate, or None for sockets.
    baud: int | None = None

    @abstractmethod
    async def open(self, sink: Sink) -> None: ...

    @abstractmethod
    def write(self, data: bytes) -> bool: ...

    @abstractmethod
    def close(self) -> None: ...

    def retry_first_open(self, exc: OSError) -> bool:
        """Whether a failed first open is retried (True) or raised as ``LinkOpenError``."""
        return False

    @property
    def local_address(self) -> tuple[str, int] | None:
        """The bound socket address (a listener on port 0 learns its port here)."""
        return None


class Link(Sink):
    """A named link: bytes in with arrival stamps, bytes out, events, reconnection."""

    #: Distinct foreign sources announced by an event; more are counted but not announced.
    MAX_FOREIGN_SOURCES = 64

    def __init__(
        self,
        name: str,
        url: LinkUrl,
        backend: Backend,
        *,
        on_data: DataCallback | None = None,
        on_event: EventCallback | None = None,
        backoff: Backoff | None = None,
    ) -> None:
        self.name = name
        self.url = url
        self.counters = LinkCounters()
        self.on_data = on_data
        self.on_event = on_event
        self._backend = backend
        self._backoff = backoff or Backoff()
        self._up = False
        self._closing = False
        self._retry: asyncio.Task[None] | None = None
        self._lost_while_opening: str | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._foreign_sources: set[str] = set()

    # --- properties ------------------------------------------------------------------------

    @property
    def baud(self) -> int | None:
        """The serial baud rate, None for sockets."""
        return self._backend.baud

    @property
    def is_up(self) -> bool:
        return self._up

    @property
    def local_address(self) -> tuple[str, int] | None:
        return self._backend.local_address

    def transmission_time_s(self, nbytes: int) -> float:
        """Time ``nbytes`` take on the wire with 8N1 framing (10 bits a byte); 0 for sockets."""
        baud = self.baud
        return nbytes * 10.0 / baud if baud else 0.0

    # --- life cycle ------------------------------------------------------------------------

    async def open(self) -> None:
        """Open for the first time; raises ``LinkOpenError`` if the link cannot work."""
        if self._up or (self._retry is not None and not self._retry.done()):
            return
        self._loop = asyncio.get_running_loop()
        self._closing = False
        self._lost_while_opening = None
        try:
            await self._backend.open(self)
        except OSError as exc:
            if not self._backend.retry_first_open(exc):
                why = describe(exc)
                raise LinkOpenError(f"{self.name}: cannot open {self.url.text}: {why}") from None
            self.counters.errors += 1
            self._emit("error", describe(exc))
            self._start_retry()
            return
        self._set_up()

    async def close(self) -> None:
        """Close for good: no more events after the final ``down``."""
        self._closing = True
        if self._retry is not None:
            self._retry.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._retry
            self._retry = None
        was_up = self._up
        self._up = False
        self._backend.close()
        if was_up:
            self._emit("down", "closed")

    async def __aenter__(self) -> Link:
        await self.open()
        return self

    async def __aexit__(self, *_exc: object) -> None:
        await self.close()

    # --- data ------------------------------------------------------------------------------

    def send(self, data: bytes) -> bool:
        """Queue bytes for sending without blocking; False if the link cannot take them now."""
        self.counters.sends += 1
        if not self._up or not data or not self._backend.write(bytes(data)):
            self.counters.sends_dropped += 1
            return False
        self.counters.bytes_out += len(data)
        return True

    # --- Sink (called by the backend) --------------------------------------------------------

    def received(self, data: bytes) -> None:
        if not data or self._loop is None:
            return
        now = self._loop.time()
        self.counters.bytes_in += len(data)
        self.counters.chunks_in += 1
        if self.on_data is not None:
            self.on_data(data, now)

    def lost(self, reason: str) -> None:
        if self._closing:
            return
        if not self._up:
            self._lost_while_opening = reason
            return
        self._up = False
        self.counters.downs += 1
        self._backend.close()
        self._emit("down", reason)
        self._start_retry()

    def peer(self, kind: LinkEventKind, detail: str) -> None:
        if kind == "error":
            self.counters.errors += 1
        self._emit(kind, detail)

    def foreign(self, source: str, detail: str) -> None:
        self.counters.foreign += 1
        seen = self._foreign_sources
        if source in seen or len(seen) > self.MAX_FOREIGN_SOURCES:
            return
        seen.add(source)
        if len(seen) > self.MAX_FOREIGN_SOURCES:
            detail = f"more than {self.MAX_FOREIGN_SOURCES} foreign sources; no more announced"
        self._emit("foreign", detail)

    # --- internals -------------------------------------------------------------------------

    def _set_up(self) -> bool:
        """Mark the link up; False if the peer went away before the open had returned."""
        self._up = True
        self.counters.ups += 1
        self._emit("up", str(self.url))
        reason, self._lost_while_opening = self._lost_while_opening, None
        if reason is not None:
            self.lost(reason)  # inside the retry task this only marks it down; the loop retries
        return self._up

    def _emit(self, kind: LinkEventKind, detail: str) -> None:
        if self.on_event is None or self._loop is None:
            return
        self.on_event(LinkEvent(self.name, self._loop.time(), kind, detail))

    def _start_retry(self) -> None:
        if self._closing or (self._retry is not None and not self._retry.done()):
            return
        assert self._loop is not None
        self._retry = self._loop.create_task(self._reconnect(), name=f"link {self.name} retry")

    async def _reconnect(self) -> None:
        delay = self._backoff.initial_s
        while not self._closing:
            self._emit("reconnecting", f"retry in {delay:g} s")
            await asyncio.sleep(delay)
            self._lost_while_opening = None
            try:
                await self._backend.open(self)
            except OSError as exc:
                self.counters.errors += 1
                self._emit("error", describe(exc))
                delay = self._backoff.next(delay)
                continue
            if self._closing:
                self._backend.close()
                return
            if self._set_up():
                return
            delay = self._backoff.next(delay)
