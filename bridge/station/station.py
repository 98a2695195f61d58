"""The station runtime: owns the links, decodes each once, fans events out to consumers.

Each link has a role: a ``platform`` link feeds a ``protocol.Decoder``, a ``vehicle`` link the
pymavlink parser (``MavlinkParser``) and the ``VehicleState``, a ``raw`` link is only recorded.
Every chunk is stamped once with its arrival time (``loop.time()`` at the link) and everything
decoded from it carries that stamp. Consumers ``subscribe(name, maxsize, kinds=, links=)`` to
bounded queues that never block a link (``bridge.station.events``). ``stats()``, ``vehicle()``,
``wall_time(t)``, ``send(name, data)``, ``send_platform(name, message)`` (the link's one
sequence counter) and ``feed(name, data, t)`` (replay, tests) complete it.

Values are checked where they enter: a platform message whose values are not sane
(``protocol.messages.check``) or a vehicle message with a non-finite or out-of-range value
(``bridge.station.vehicle_checks``) is counted in the link's ``invalid_values`` and told as an
``invalid`` LinkEvent, at most once a second per link. A vehicle link pins one vehicle (system
and component, the first autopilot HEARTBEAT or ``vehicle_system``); another system's messages
count as ``foreign`` (one LinkEvent per system). Every vehicle message is published as a
``VehicleMessage`` (the recorder keeps them all), but only the pinned vehicle's valid ones are
``trusted`` and reach the vehicle state, which interprets each once (``VehicleMessage.update``).
The one silence detector: a link without bytes for ``silence_s`` (default 2 s) gets a
``silent`` LinkEvent and ``active`` when bytes come back (both with ``gap_s``), on the clock the
chunks are stamped with, so a virtual clock that jumps while a consumer is busy fakes no gap.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable, Iterable, Mapping
from types import MappingProxyType

from bridge.links import Backoff, Link, LinkEvent, LinkOpenError, make_link
from bridge.linkstats import LinkStatsSnapshot
from bridge.station.channel import Channel
from bridge.station.events import (
    DropPolicy,
    Fanout,
    PlatformMessage,
    RawChunk,
    StationEvent,
    Subscription,
    VehicleMessage,
)
from bridge.station.link_spec import ROLES, LinkSpec, Role
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.vehicle_state import HEARTBEAT_TIMEOUT_S, VehicleState
from protocol import Decoder, Message, encode

__all__ = [
    "LinkEvent", "LinkSpec", "PlatformMessage", "RawChunk", "Station", "Subscription",
    "VehicleMessage",
]  # fmt: skip


class Station:
    """Links in, typed stamped events out, to any number of bounded subscriptions."""

    def __init__(
        self,
        links: Iterable[LinkSpec] = (),
        *,
        backoff: Backoff | None = None,
        stats_window_s: float = 5.0,
        heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S,
        serial_watch_s: float = 1.0,
        silence_s: float | None = 2.0,
        vehicle_system: int | None = None,
    ) -> None:
        self._backoff = backoff
        self._vehicle_system = vehicle_system
        self._silence_s = silence_s
        self._watch: asyncio.TimerHandle | None = None
        self._window_s = stats_window_s
        self._hb_s = heartbeat_timeout_s
        self._serial_watch_s = serial_watch_s
        self._channels: dict[str, Channel] = {}
        self._fanout = Fanout()
        self._subs = self._fanout.subscriptions
        self._publish = self._fanout.offer
        self._loop: asyncio.AbstractEventLoop | None = None
        self._wall_offset = 0.0
        self._running = False
        for spec in links:
            self.add_link(spec)

    # --- links ------------------------------------------------------------------------------

    def add_link(self, spec: LinkSpec) -> Link:
        """Add a link (opened by ``start``, or by ``open_link`` once running)."""
        if spec.name in self._channels:
            raise ValueError(f"duplicate link name {spec.name!r}")
        if spec.role not in ROLES:
            raise ValueError(f"link {spec.name!r}: role must be one of {', '.join(ROLES)}")
        link = make_link(
            spec.url,
            name=spec.name,
            baud=spec.baud,
            backoff=self._backoff,
            serial_watch_s=self._serial_watch_s,
        )
        channel = Channel(
            spec, link, self._window_s, self._hb_s, self._vehicle_system, self._publish
        )
        link.on_data = channel.received
        link.on_event = lambda event: self._link_event(channel, event)
        self._channels[spec.name] = channel
        return link

    async def open_link(self, spec: LinkSpec) -> Link:
        """Add and open a link while the station runs."""
        link = self.add_link(spec)
        try:
            await link.open()
        except LinkOpenError:
            del self._channels[spec.name]
            raise
        return link

    @property
    def links(self) -> Mapping[str, Link]:
        return MappingProxyType({name: ch.link for name, ch in self._channels.items()})

    @property
    def specs(self) -> tuple[LinkSpec, ...]:
        """The links' specs (name, URL, role, baud), in the order they were added."""
        return tuple(ch.spec for ch in self._channels.values())

    def role(self, name: str) -> Role:
        return self._channel(name).spec.role

    def _channel(self, name: str) -> Channel:
        try:
            return self._channels[name]
        except KeyError:
            raise KeyError(f"no link named {name!r}") from None

    # --- life cycle -------------------------------------------------------------------------

    async def start(self) -> None:
        """Open every link; on a ``LinkOpenError`` close the ones opened and re-raise."""
        self._loop = asyncio.get_running_loop()
        self._wall_offset = time.time() - self._loop.time()
        self._running = True
        for channel in self._channels.values():
            channel.last_rx, channel.silent = self._loop.time(), False
        opened: list[Link] = []
        try:
            for channel in self._channels.values():
                await channel.link.open()
                opened.append(channel.link)
        except BaseException:
            for link in opened:
                await link.close()
            self._running = False
            raise
        self._schedule_watch()

    async def stop(self) -> None:
        """Close every link, then end every subscription (queued events stay readable)."""
        if self._watch is not None:
            self._watch.cancel()
            self._watch = None
        for channel in self._channels.values():
            await channel.link.close()
        self._running = False
        for sub in list(self._subs):
            sub.close()

    async def __aenter__(self) -> Station:
        await self.start()
        return self

    async def __aexit__(self, *_exc: object) -> None:
        await self.stop()

    # --- time -------------------------------------------------------------------------------

    def now(self) -> float:
        """The station's clock (its loop's time)."""
        loop = self._loop or asyncio.get_running_loop()
        return loop.time()

    def wall_time(self, t: float) -> float:
        """Epoch seconds of a loop-time stamp (offset taken at ``start``)."""
        return t + self._wall_offset

    # --- consumers --------------------------------------------------------------------------

    def subscribe(
        self,
        name: str,
        *,
        maxsize: int = 1024,
        kinds: Iterable[type] | None = None,
        links: Iterable[str] | None = None,
        drop: DropPolicy = "oldest",
    ) -> Subscription:
        """A new bounded queue of the events chosen by type (``kinds``) and link name."""
        sub = Subscription(name, maxsize, kinds, links, drop, on_close=self._unsubscribe)
        self._subs.append(sub)
        return sub

    def _unsubscribe(self, sub: Subscription) -> None:
        if sub in self._subs:
            self._subs.remove(sub)

    @property
    def subscriptions(self) -> tuple[Subscription, ...]:
        return tuple(self._subs)

    def publish(self, event: StationEvent) -> None:
        """Offer an event to every subscription (links do this; so may other components)."""
        self._publish(event)

    # --- data -------------------------------------------------------------------------------

    def send(self, link_name: str, data: bytes) -> bool:
        """Write to a link without blocking; False if the link cannot take the bytes now."""
        return self._channel(link_name).send(data)

    def forward(self, link_name: str, data: bytes, now: float) -> bool:
        """Write to a link without publishing the bytes (the router's copies of messages the
        station recorded where they came in), counted in the link's ``sent``."""
        return self._channel(link_name).forward(data, now)

    def refused(self, link_name: str) -> None:
        """Count a message from the link that was dropped or refused (the router's)."""
        self._channel(link_name).stats.on_refused()

    def sender(self, link_name: str) -> Callable[[bytes], bool]:
        """The link's ``send(data)``, for a component that sends on it at a high rate."""
        return self._channel(link_name).send

    def send_platform(self, link_name: str, message: Message) -> int | None:
        """Encode ``message`` with the link's own sequence number and send it.

        Every sender on a platform link (the survey service, a tool, a test) goes through
        here, so the link has one counter, +1 for every message sent (SPEC: per sender and
        link). Returns the seq used, or None (the counter unchanged) if the link could not take
        the bytes now.
        """
        channel = self._channel(link_name)
        if channel.spec.role != "platform":
            raise ValueError(f"link {link_name!r} is not a platform link")
        seq = channel.tx_seq
        if not self.send(link_name, encode(message, seq)):
            return None
        channel.tx_seq = (seq + 1) & 0xFF
        return seq

    def feed(self, link_name: str, data: bytes, t: float | None = None) -> None:
        """Handle bytes as if they had arrived on a link at loop time ``t`` (default now)."""
        channel = self._channel(link_name)
        channel.received(bytes(data), self.now() if t is None else t)

    def _link_event(self, channel: Channel, event: LinkEvent) -> None:
        if event.kind in ("down", "peer_down"):
            channel.stream_ended(event.t)
        self._publish(event)

    def _schedule_watch(self) -> None:
        if self._silence_s is not None and self._loop is not None and self._running:
            self._watch = self._loop.call_later(min(0.5, self._silence_s / 4), self._check_silence)

    def _check_silence(self) -> None:
        """Publish ``silent`` for a link that has had no bytes for ``silence_s``."""
        assert self._loop is not None and self._silence_s is not None
        now = self._loop.time()
        for name, ch in self._channels.items():
            last = ch.last_rx
            if not ch.silent and last is not None and now - last > self._silence_s:
                ch.silent = True
                quiet = now - last
                self._publish(LinkEvent(name, now, "silent", f"no data for {quiet:.1f} s", quiet))
        self._schedule_watch()

    # --- state ------------------------------------------------------------------------------

    def stats(self, now: float | None = None) -> dict[str, LinkStatsSnapshot]:
        """Every link's statistics as of ``now`` (default the loop's time)."""
        t = self.now() if now is None else now
        return {name: ch.snapshot(t) for name, ch in self._channels.items()}

    def link_stats(self, name: str, now: float | None = None) -> LinkStatsSnapshot:
        ch = self._channel(name)
        return ch.snapshot(self.now() if now is None else now)

    def decoder(self, name: str) -> Decoder | MavlinkParser | None:
        """The link's decoder (a platform Decoder, a MavlinkParser, or None for raw links)."""
        ch = self._channel(name)
        return ch.platform if ch.platform is not None else ch.mavlink

    def vehicle(self, name: str | None = None) -> VehicleState:
        """The vehicle state of a vehicle link (the first one if no name is given)."""
        if name is not None:
            state = self._channel(name).vehicle
            if state is None:
                raise KeyError(f"link {name!r} is not a vehicle link")
            return state
        for ch in self._channels.values():
            if ch.vehicle is not None:
                return ch.vehicle
        raise KeyError("the station has no vehicle link")
