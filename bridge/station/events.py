"""The station's events: frozen values, each stamped with its arrival time ``t`` (loop time).

``t`` is taken once, at the link, when the chunk the event came from arrived; every message
decoded from that chunk carries the same stamp. ``Station.wall_time(t)`` turns it into epoch
seconds for the recorder.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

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
