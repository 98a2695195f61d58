"""One link of the station: its decoder, statistics, vehicle state, and what it takes in.

``Channel.received(data, t)`` is the link's intake, called by the link with each chunk and its
arrival stamp: the chunk is published as a ``RawChunk``; a platform link's decoder yields the
messages to publish (refused ones are told as ``invalid`` LinkEvents, at most one a second); a
vehicle link checks each MAVLink message's values, then its identity (the pinned vehicle, or
``foreign``), and the vehicle state interprets the trusted ones; an endpoint link (another
ground station, ``bridge.router``) is decoded the same way and never trusted.
``Channel.send(data)`` writes to the link and publishes the bytes as outgoing;
``Channel.forward(data, t)`` writes without publishing (the router's copies of what the vehicle
link recorded already), counted as sent. The ``Station`` owns the channels.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any

from bridge.links import Link, LinkEvent
from bridge.linkstats import LinkStats, LinkStatsSnapshot
from bridge.station.events import PlatformMessage, RawChunk, StationEvent, VehicleMessage
from bridge.station.link_spec import LinkSpec
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.vehicle_checks import invalid_reason
from bridge.station.vehicle_state import VehicleState, VehicleUpdate
from protocol import Decoder

#: ``invalid`` LinkEvents are published at most this often per link (the count is exact).
INVALID_EVENT_PERIOD_S = 1.0


class Channel:
    """One link with its decoder, statistics and (vehicle links) state."""

    def __init__(
        self,
        spec: LinkSpec,
        link: Link,
        stats_window_s: float,
        hb_s: float,
        vehicle_system: int | None = None,
        publish: Callable[[StationEvent], None] = lambda _e: None,
    ) -> None:
        self.publish = publish
        self.spec = spec
        self.link = link
        self.stats = LinkStats(spec.name, spec.role, stats_window_s)
        self.platform = Decoder() if spec.role == "platform" else None
        self.mavlink = MavlinkParser() if spec.role in ("vehicle", "endpoint") else None
        self.vehicle = (
            VehicleState(vehicle_system, heartbeat_timeout_s=hb_s)
            if spec.role == "vehicle"
            else None
        )
        self.invalid_values = 0  # vehicle messages refused for their values
        self.foreign_systems: set[int] = set()  # each raised its one ``foreign`` event
        self.last_rx: float | None = None
        self.silent = False
        self.link_foreign = 0  # the link's foreign count already added to the statistics
        self.invalid_told_s = float("-inf")  # when the last ``invalid`` LinkEvent went out
        self.invalid_held = 0  # refusals since then, not told one by one
        self.tx_seq = 0  # the platform protocol's seq of the next message sent on this link

    def send(self, data: bytes) -> bool:
        """Write without blocking (False if the link cannot take the bytes now); what is sent
        is published as an outgoing ``RawChunk``."""
        if not self.link.send(data):
            return False
        now = asyncio.get_running_loop().time()
        self.publish(RawChunk(self.spec.name, now, bytes(data), outgoing=True))
        return True

    def forward(self, data: bytes, now: float) -> bool:
        """Write without publishing (the bytes are recorded where they came in); counted."""
        if not self.link.send(data):
            return False
        self.stats.on_sent(now)
        return True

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
            self.stats.signature_refused = (
                m.unsigned_rejected + m.badsig_rejected + m.mavlink1_rejected
            )

    def stream_ended(self, t: float) -> None:
        """A dropped connection ends the byte stream: a message cut off by it is truncated.

        A TCP server link's clients share one decoder, so a client leaving ends the stream
        too (a server link is meant for one platform or vehicle with reconnecting clients).
        """
        if self.platform is not None:
            for msg in self.platform.finish():
                self.stats.on_message(msg.name, t)
                self.publish(PlatformMessage(self.spec.name, t, msg))
            self._refused(t)
        elif self.mavlink is not None:
            self.mavlink.reset()
        self.sync_errors()

    def received(self, data: bytes, t: float) -> None:
        name = self.spec.name
        if self.silent:
            self.silent = False
            gap = t - self.last_rx if self.last_rx is not None else 0.0
            self.publish(LinkEvent(name, t, "active", f"data again after {gap:.1f} s", gap))
        self.last_rx = t
        self.stats.on_bytes(len(data), t)
        publish = self.publish
        publish(RawChunk(name, t, data))
        if self.platform is not None:
            for msg in self.platform.feed(data):
                self.stats.on_message(msg.name, t)
                publish(PlatformMessage(name, t, msg))
            self._refused(t)
            self.sync_errors()
        elif self.mavlink is not None:
            for m in self.mavlink.feed(data):
                src = (m.get_srcSystem(), m.get_srcComponent())
                self.stats.on_message(m.get_type(), t, src, m.get_seq())
                trusted, update = self._take_vehicle(m, t)
                publish(VehicleMessage(name, t, m, trusted, update))
            self.sync_errors()

    def _refused(self, t: float) -> None:
        """An ``invalid`` LinkEvent for a message the decoder refused for its values.

        At most one a second per link (``INVALID_EVENT_PERIOD_S``): a flood of forged frames is
        counted in full (``invalid_values``) but told once a second, with how many it stands
        for, so it cannot flood the events table or the log.
        """
        assert self.platform is not None
        for detail in self.platform.take_invalid():
            self._tell_invalid(t, detail)

    def _tell_invalid(self, t: float, detail: str) -> None:
        if t - self.invalid_told_s < INVALID_EVENT_PERIOD_S:
            self.invalid_held += 1
            return
        held, self.invalid_held = self.invalid_held, 0
        self.invalid_told_s = t
        more = f" (and {held} more refused since the last)" if held else ""
        self.publish(LinkEvent(self.spec.name, t, "invalid", detail + more))

    def _take_vehicle(self, m: Any, t: float) -> tuple[bool, VehicleUpdate | None]:
        """Values, then identity: whether ``m`` is the pinned vehicle's and was taken as data,
        and the part of the vehicle state it changed (an endpoint's: never trusted)."""
        vehicle = self.vehicle
        if vehicle is None:
            return False, None
        name = self.spec.name
        bad = invalid_reason(m)
        if bad is not None:
            self.invalid_values += 1
            self._tell_invalid(t, bad)
            return False, None
        origin = vehicle.origin(m)
        if origin == "foreign":
            self.stats.on_foreign()
            system = int(m.get_srcSystem())
            if system not in self.foreign_systems:
                self.foreign_systems.add(system)
                detail = f"another system {system} on the vehicle link"
                self.publish(LinkEvent(name, t, "foreign", detail))
            return False, None
        if origin != "vehicle":
            return False, None
        return True, vehicle.update(m, t)
