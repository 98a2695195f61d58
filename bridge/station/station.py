"""The station runtime: owns the links, decodes each once, fans events out to consumers.

Each link has a role. A ``platform`` link feeds a ``protocol.Decoder``; a ``vehicle`` link
feeds the pymavlink dialect parser (``MavlinkParser``) and the ``VehicleState``; a ``raw``
link is only recorded. Every chunk is stamped once with its arrival time (``loop.time()`` at
the link) and everything decoded from it carries that stamp. Consumers subscribe::

    station = Station([LinkSpec("platform", "udp::14600", "platform"),
                       LinkSpec("heli", "udp::14550", "vehicle")])
    async with station:                      # opens every link; LinkOpenError if one cannot
        sub = station.subscribe("recorder", maxsize=10_000)
        async for event in sub:              # RawChunk, PlatformMessage, VehicleMessage,
            ...                              # LinkEvent (choose with kinds=...)

Queues are bounded and never block a link: a slow consumer loses its oldest events and
``sub.dropped`` counts them. ``station.stats()`` gives per-link ``LinkStatsSnapshot``s,
``station.vehicle()`` the vehicle state, ``station.wall_time(t)`` epoch seconds for a stamp,
``station.send(name, data)`` writes to a link without blocking (``station.send_platform(name,
message)`` encodes a platform message with that link's one sequence counter),
``station.feed(name, data, t)`` injects bytes as if they had arrived (replay, tests).

Values are checked where they enter. A platform message whose CRC is good but whose values are
not (protocol.values) is never published: the link's ``invalid_values`` counts it and an
``invalid`` LinkEvent describes it (the raw chunk is still published; ``invalid`` events go out
at most once a second per link, saying how many they stand for). A vehicle link checks what it
decodes, values first, then identity: a message with a non-finite or out-of-range value
(``bridge.station.vehicle_checks``) is counted in the link's ``invalid_values`` and told the
same way;
the link's ``VehicleState`` pins the one vehicle it follows (system and component, from the
first autopilot HEARTBEAT or ``vehicle_system``), and a message from any other system is counted
in ``foreign``, with one ``LinkEvent`` ``foreign`` per system ("another system N on the vehicle
link"). Every message is still published as a ``VehicleMessage`` (the recorder keeps them all),
but only the pinned vehicle's valid ones have ``trusted`` set and reach the vehicle state, which
interprets each once: the message carries the part it changed (``VehicleMessage.update``). The
pilot and the recorder's typed tables take only trusted messages, and the pilot and the console
read ``update`` rather than the wire fields. A link without bytes for ``silence_s`` (default
2 s) gets a ``silent`` LinkEvent, and ``active`` when bytes come back (both with ``gap_s``):
that is how a gap shows on a UDP link, which has no connection to lose. This is the one silence
detector: it sees every chunk with its arrival stamp and checks on the same clock, so a virtual
clock that jumps while a consumer is busy does not fake a gap.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Iterable, Mapping
from types import MappingProxyType
from typing import Any

from bridge.links import Backoff, Link, LinkEvent, LinkOpenError, make_link
from bridge.linkstats import LinkStats, LinkStatsSnapshot
from bridge.station.events import PlatformMessage, RawChunk, StationEvent, VehicleMessage
from bridge.station.link_spec import ROLES, LinkSpec, Role
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.subscription import DropPolicy, Subscription
from bridge.station.vehicle_checks import invalid_reason
from bridge.station.vehicle_state import HEARTBEAT_TIMEOUT_S, VehicleState, VehicleUpdate
from protocol import Decoder, Message, encode

__all__ = [
    "ROLES",
    "DropPolicy",
    "LinkEvent",
    "LinkSpec",
    "LinkStatsSnapshot",
    "MavlinkParser",
    "PlatformMessage",
    "RawChunk",
    "Role",
    "Station",
    "StationEvent",
    "Subscription",
    "VehicleMessage",
    "VehicleState",
]


#: ``invalid`` LinkEvents are published at most this often per link (the count is exact).
INVALID_EVENT_PERIOD_S = 1.0


class _Channel:
    """One link with its decoder, statistics and (vehicle links) state."""

    def __init__(
        self,
        spec: LinkSpec,
        link: Link,
        stats_window_s: float,
        hb_s: float,
        vehicle_system: int | None = None,
    ) -> None:
        self.spec = spec
        self.link = link
        self.stats = LinkStats(spec.name, spec.role, stats_window_s)
        self.platform = Decoder() if spec.role == "platform" else None
        self.mavlink = MavlinkParser() if spec.role == "vehicle" else None
        self.vehicle = (
            VehicleState(vehicle_system, heartbeat_timeout_s=hb_s) if self.mavlink else None
        )
        self.invalid_values = 0  # vehicle messages refused for their values
        self.foreign_systems: set[int] = set()  # each raised its one ``foreign`` event
        self.last_rx: float | None = None
        self.silent = False
        self.link_foreign = 0  # the link's foreign count already added to the statistics
        self.invalid_told_s = float("-inf")  # when the last ``invalid`` LinkEvent went out
        self.invalid_held = 0  # refusals since then, not told one by one
        self.tx_seq = 0  # the platform protocol's seq of the next message sent on this link

    def snapshot(self, now: float) -> LinkStatsSnapshot:
        """The statistics, with what the link dropped as foreign since the last snapshot."""
        new = self.link.counters.foreign - self.link_foreign
        if new > 0:
            self.stats.on_foreign(new)
            self.link_foreign += new
        return self.stats.snapshot(now, up=self.link.is_up)

    def sync_errors(self) -> None:
        if self.platform is not None:
            s = self.platform.stats
            self.stats.set_errors(
                crc_errors=s.crc_errors,
                bad_headers=s.bad_headers,
                bytes_discarded=s.bytes_discarded,
                seq_lost=s.seq_gaps,
                invalid_values=s.invalid_values,
            )
        elif self.mavlink is not None:
            m = self.mavlink.stats
            self.stats.set_errors(
                crc_errors=m.crc_errors,
                bad_headers=m.bad_headers + m.unknown,
                bytes_discarded=m.bytes_discarded,
                invalid_values=self.invalid_values,
            )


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
        self._channels: dict[str, _Channel] = {}
        self._subs: list[Subscription] = []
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
        channel = _Channel(spec, link, self._window_s, self._hb_s, self._vehicle_system)
        link.on_data = lambda data, now: self._received(channel, data, now)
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

    def _channel(self, name: str) -> _Channel:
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

    def _publish(self, event: StationEvent) -> None:
        for sub in self._subs:
            sub.offer(event)

    # --- data -------------------------------------------------------------------------------

    def send(self, link_name: str, data: bytes) -> bool:
        """Write to a link without blocking; False if the link cannot take the bytes now."""
        channel = self._channel(link_name)
        if not channel.link.send(data):
            return False
        self._publish(RawChunk(link_name, self.now(), bytes(data), outgoing=True))
        return True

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
        self._received(channel, bytes(data), self.now() if t is None else t)

    def _link_event(self, channel: _Channel, event: LinkEvent) -> None:
        if event.kind in ("down", "peer_down"):
            self._stream_ended(channel, event.t)
        self._publish(event)

    def _stream_ended(self, channel: _Channel, t: float) -> None:
        """A dropped connection ends the byte stream: a message cut off by it is truncated.

        A TCP server link's clients share one decoder, so a client leaving ends the stream
        too (a server link is meant for one platform or vehicle with reconnecting clients).
        """
        if channel.platform is not None:
            for msg in channel.platform.finish():
                channel.stats.on_message(msg.name, t)
                self._publish(PlatformMessage(channel.spec.name, t, msg))
            self._refused(channel, t)
        elif channel.mavlink is not None:
            channel.mavlink.reset()
        channel.sync_errors()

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

    def _received(self, channel: _Channel, data: bytes, t: float) -> None:
        name = channel.spec.name
        if channel.silent:
            channel.silent = False
            gap = t - channel.last_rx if channel.last_rx is not None else 0.0
            self._publish(LinkEvent(name, t, "active", f"data again after {gap:.1f} s", gap))
        channel.last_rx = t
        channel.stats.on_bytes(len(data), t)
        publish = self._publish
        publish(RawChunk(name, t, data))
        if channel.platform is not None:
            for msg in channel.platform.feed(data):
                channel.stats.on_message(msg.name, t)
                publish(PlatformMessage(name, t, msg))
            self._refused(channel, t)
            channel.sync_errors()
        elif channel.mavlink is not None:
            for m in channel.mavlink.feed(data):
                src = (m.get_srcSystem(), m.get_srcComponent())
                channel.stats.on_message(m.get_type(), t, src, m.get_seq())
                trusted, update = self._take_vehicle(channel, m, t)
                publish(VehicleMessage(name, t, m, trusted, update))
            channel.sync_errors()

    def _refused(self, channel: _Channel, t: float) -> None:
        """An ``invalid`` LinkEvent for a message the decoder refused for its values.

        At most one a second per link (``INVALID_EVENT_PERIOD_S``): a flood of forged frames is
        counted in full (``invalid_values``) but told once a second, with how many it stands
        for, so it cannot flood the events table or the log.
        """
        assert channel.platform is not None
        for detail in channel.platform.take_invalid():
            self._tell_invalid(channel, t, detail)

    def _tell_invalid(self, channel: _Channel, t: float, detail: str) -> None:
        if t - channel.invalid_told_s < INVALID_EVENT_PERIOD_S:
            channel.invalid_held += 1
            return
        held, channel.invalid_held = channel.invalid_held, 0
        channel.invalid_told_s = t
        more = f" (and {held} more refused since the last)" if held else ""
        self._publish(LinkEvent(channel.spec.name, t, "invalid", detail + more))

    def _take_vehicle(
        self, channel: _Channel, m: Any, t: float
    ) -> tuple[bool, VehicleUpdate | None]:
        """Values, then identity: whether ``m`` is the pinned vehicle's and was taken as data,
        and the part of the vehicle state it changed."""
        vehicle = channel.vehicle
        assert vehicle is not None
        name = channel.spec.name
        bad = invalid_reason(m)
        if bad is not None:
            channel.invalid_values += 1
            self._tell_invalid(channel, t, bad)
            return False, None
        origin = vehicle.origin(m)
        if origin == "foreign":
            channel.stats.on_foreign()
            system = int(m.get_srcSystem())
            if system not in channel.foreign_systems:
                channel.foreign_systems.add(system)
                detail = f"another system {system} on the vehicle link"
                self._publish(LinkEvent(name, t, "foreign", detail))
            return False, None
        if origin != "vehicle":
            return False, None
        return True, vehicle.update(m, t)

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
