"""The station's events and the bounded subscriptions that deliver them.

Events are frozen values, each stamped with its arrival time ``t`` (loop time).

``t`` is taken once, at the link, when the chunk the event came from arrived; every message
decoded from that chunk carries the same stamp. ``Station.wall_time(t)`` turns it into epoch
seconds for the recorder.
"""

from __future__ import annotations

import asyncio
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, Literal

from bridge.links.events import LinkEvent
from bridge.station.vehicle_state import VehicleUpdate
from protocol import Message


@dataclass(frozen=True, slots=True)
class RawChunk:
    """Bytes as they arrived on a link (``outgoing`` True for bytes the station sent)."""

    link: str
    t: float
    data: bytes
    outgoing: bool = False


@dataclass(frozen=True, slots=True)
class PlatformMessage:
    """A platform-link message (``protocol.Targets``, ``Status``, ``Survey`` or ``Ack``)."""

    link: str
    t: float
    msg: Message


@dataclass(frozen=True, slots=True)
class VehicleMessage:
    """A MAVLink message from the vehicle link: a pymavlink ``MAVLink_message`` object.

    ``trusted`` is True only for a message from the pinned vehicle whose values passed the
    checks; the others (another system, another component, bad values, anything before the
    vehicle is pinned) are published for the record and must not be taken as data.
    ``update`` is what a trusted message meant: the part of the vehicle state it changed
    (``bridge.station.vehicle_state.interpret``), None for an untrusted one or one that says nothing
    of the vehicle. Consumers read it instead of the message's wire fields.
    """

    link: str
    t: float
    msg: Any
    trusted: bool = True
    update: VehicleUpdate | None = None

    @property
    def type(self) -> str:
        return str(self.msg.get_type())

    @property
    def system(self) -> int:
        return int(self.msg.get_srcSystem())

    @property
    def component(self) -> int:
        return int(self.msg.get_srcComponent())


StationEvent = RawChunk | PlatformMessage | VehicleMessage | LinkEvent
EVENT_TYPES: tuple[type, ...] = (RawChunk, PlatformMessage, VehicleMessage, LinkEvent)

__all__ = [
    "EVENT_TYPES",
    "LinkEvent",
    "PlatformMessage",
    "RawChunk",
    "StationEvent",
    "VehicleMessage",
]


# Bounded fan-out queues: a slow consumer loses its oldest events, never stalls a link.
#
# A ``Subscription`` is an async iterator of station events. ``offer`` never blocks: when the
# queue is full the oldest event is dropped (or, with ``drop="newest"``, the new one) and
# counted in ``dropped``. Iteration ends after the station stops (or ``close()``), once the
# events already queued have been taken.

DropPolicy = Literal["oldest", "newest"]


class Subscription:
    """One consumer's bounded view of the station's events."""

    def __init__(
        self,
        name: str,
        maxsize: int = 1024,
        kinds: Iterable[type] | None = None,
        links: Iterable[str] | None = None,
        drop: DropPolicy = "oldest",
        on_close: Callable[[Subscription], None] | None = None,
    ) -> None:
        if maxsize < 1:
            raise ValueError(f"maxsize must be at least 1, got {maxsize}")
        wanted = tuple(kinds) if kinds is not None else EVENT_TYPES
        for kind in wanted:
            if kind not in EVENT_TYPES:
                raise ValueError(f"not a station event type: {kind!r}")
        self.name = name
        self.maxsize = maxsize
        self.kinds = frozenset(wanted)
        self.links = None if links is None else frozenset(links)
        self.drop = drop
        self.dropped = 0
        self.delivered = 0
        self._queue: deque[StationEvent] = deque()
        self._waiters: list[asyncio.Future[None]] = []
        self._closed = False
        self._on_close = on_close

    def wants(self, event: StationEvent) -> bool:
        return type(event) in self.kinds and (self.links is None or event.link in self.links)

    def offer(self, event: StationEvent) -> None:
        """Queue an event without blocking (the station calls this)."""
        if self._closed or not self.wants(event):
            return
        if len(self._queue) >= self.maxsize:
            self.dropped += 1
            if self.drop == "newest":
                return
            self._queue.popleft()
        self._queue.append(event)
        self._wake()

    def _wake(self) -> None:
        waiters, self._waiters = self._waiters, []
        for waiter in waiters:
            if not waiter.done():
                waiter.set_result(None)

    @property
    def qsize(self) -> int:
        return len(self._queue)

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        """No more events; iteration ends when the queue is empty."""
        if not self._closed:
            self._closed = True
            self._wake()
            if self._on_close is not None:
                self._on_close(self)

    def get_nowait(self) -> StationEvent | None:
        if not self._queue:
            return None
        self.delivered += 1
        return self._queue.popleft()

    def drain(self) -> list[StationEvent]:
        """Everything queued now, oldest first."""
        out = list(self._queue)
        self._queue.clear()
        self.delivered += len(out)
        return out

    async def get(self) -> StationEvent:
        """The next event; raises ``StopAsyncIteration`` once closed and empty."""
        while not self._queue:
            if self._closed:
                raise StopAsyncIteration
            waiter = asyncio.get_running_loop().create_future()
            self._waiters.append(waiter)
            try:
                await waiter
            finally:
                if waiter in self._waiters:
                    self._waiters.remove(waiter)
        self.delivered += 1
        return self._queue.popleft()

    def __aiter__(self) -> Subscription:
        return self

    async def __anext__(self) -> StationEvent:
        return await self.get()


class Fanout:
    """Subscriptions, and ``offer(event)`` that gives an event to each of them in turn."""

    def __init__(self) -> None:
        self.subscriptions: list[Subscription] = []

    def offer(self, event: StationEvent) -> None:
        for sub in self.subscriptions:
            sub.offer(event)
