"""Loopback MAVLink peers for the router's tests: a vehicle or a ground station on its own UDP
socket (``Peer``, signed with ``key`` if given), the conditions the tests await, and
``routed``: a station and router between a helicopter peer and ground-station peers."""

from __future__ import annotations

import asyncio
import contextlib
import socket
from collections.abc import AsyncIterator, Callable, Sequence
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.router.endpoint import EndpointSpec
from bridge.router.router import Router
from bridge.signing import sign_outgoing
from bridge.station.link_spec import LinkSpec
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.station import Station

M = mavlink


class Peer:
    """A MAVLink sender and receiver on its own loopback UDP socket; with ``key``, it signs
    what it sends and takes only what verifies (the rest is counted in ``refused``)."""

    def __init__(
        self,
        system: int,
        component: int,
        to: tuple[str, int] | None = None,
        key: bytes | None = None,
    ) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.to = to
        self.mav = M.MAVLink(None, system, component)
        self.reader = M.MAVLink(None)
        self.reader.robust_parsing = True
        if key is not None:
            sign_outgoing(self.mav, key)
            sign_outgoing(self.reader, key)
            self.reader.signing.sign_outgoing = False
        self.refused = 0
        self.got: list[Any] = []
        self.cursor = 0  # what ``until`` has returned so far

    def send(self, msg: Any) -> None:
        assert self.to is not None
        self.sock.sendto(msg.pack(self.mav), self.to)
        self.mav.seq = (self.mav.seq + 1) % 256

    def heartbeat(self, mav_type: int = M.MAV_TYPE_GCS) -> None:
        autopilot = M.MAV_AUTOPILOT_INVALID if mav_type == M.MAV_TYPE_GCS else 3
        self.send(self.mav.heartbeat_encode(mav_type, autopilot, 1, 4, M.MAV_STATE_ACTIVE))

    async def until(self, match: Callable[[Any], bool]) -> list[Any]:
        """Receive until a message matches; everything received before it (with it last)."""
        loop = asyncio.get_running_loop()
        start = self.cursor
        while True:
            for i, m in enumerate(self.got[start:], start):
                if match(m):
                    self.cursor = i + 1
                    return self.got[start : i + 1]
            data, addr = await asyncio.wait_for(loop.sock_recvfrom(self.sock, 4096), 20)
            if self.to is None:
                self.to = addr  # a listener's peer: reply to where the bytes came from
            for m in self.reader.parse_buffer(data) or []:
                if m.get_type() == "BAD_DATA":
                    self.refused += 1
                else:
                    self.got.append(m)


async def counted(router: Router, link: str, what: str, n: int) -> None:
    """Await the router's count of ``what`` on ``link`` reaching ``n``."""
    while router.counts[link, what] < n:
        await asyncio.sleep(0.005)


def types_from(got: list[Any], system: int) -> list[str]:
    """The types of the messages in ``got`` that ``system`` sent."""
    return [m.get_type() for m in got if m.get_srcSystem() == system]


def kind(name: str, **fields: int) -> Callable[[Any], bool]:
    return lambda m: m.get_type() == name and all(getattr(m, k) == v for k, v in fields.items())


@contextlib.asynccontextmanager
async def routed(
    peers: dict[str, Peer], specs: Sequence[EndpointSpec], heli_key: bytes | None = None
) -> AsyncIterator[tuple[Station, Router, dict[str, Peer]]]:
    """A station with a vehicle link and one endpoint link per spec (each a ground-station peer
    of that name), its router started, and ``peers["heli"]`` on the vehicle link; each ground
    station has heard the helicopter and been heard. With ``heli_key`` the helicopter signs and
    the vehicle link requires it, as the pilot does with --signing-key. Closes everything."""
    links = [LinkSpec("vehicle", "udp:127.0.0.1:0", "vehicle")]
    links += [LinkSpec(s.name, s.url, "endpoint") for s in specs]
    station = Station(links, silence_s=None)
    if heli_key is not None:
        parser = station.decoder("vehicle")
        assert isinstance(parser, MavlinkParser)
        parser.require_signing(heli_key)
    router = Router(station, "vehicle", specs, vehicle_key=heli_key)
    await station.start()
    router.start()
    address = station.links["vehicle"].local_address
    assert address is not None
    ground = [s.name for s in specs]
    peers["heli"] = Peer(1, 1, ("127.0.0.1", address[1]), key=heli_key)
    peers["heli"].heartbeat(M.MAV_TYPE_HELICOPTER)
    for name in ground:  # each hears the vehicle, then says who it is
        await peers[name].until(kind("HEARTBEAT", type=M.MAV_TYPE_HELICOPTER))
        peers[name].heartbeat()
        await counted(router, name, "from", 1)
    try:
        yield station, router, peers
    finally:
        await router.stop()
        await station.stop()
        for p in peers.values():
            p.sock.close()
