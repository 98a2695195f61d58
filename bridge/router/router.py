"""The router: the vehicle's traffic to other ground stations, theirs to the vehicle.

``Router(station, vehicle_link, endpoints, own=(255, 190), guard=None)`` is a consumer of the
station like the pilot and the recorder: each endpoint is a station link of role ``endpoint``
(decoded once by its channel, recorded by link name, its figures in the link statistics), and
the router subscribes to the vehicle messages of the vehicle link and the endpoints. What the
vehicle sends goes to every endpoint that accepts it (``bridge.router.routing``:
mavlink-router's rules; the endpoint's ``types=`` filter), as the bytes came in (a signature
stays intact), written without being recorded again (``Station.forward``). What an endpoint
sends goes to the vehicle link (``Station.send``: recorded as outgoing there) and to the other
endpoints, by the same rules, unless the endpoint is ``readonly`` (everything dropped and
counted; its commands told) or the safety rule refuses it: while the mission flies
(``guard.flying()``) a message that would move, disarm or change the mode of the helicopter
(``bridge.router.safety``) passes only from a ``control`` endpoint, and when such an endpoint's
mode change leaves the mission's mode the guard is told (``taken_over``: the mission holds and
says who did it). Refusals are counted per endpoint (``LinkStatsSnapshot.refused``) and told to
the guard at most once a second per endpoint. What an endpoint addresses to a system that
deckhand serves itself (``serve``: the platform's, ``bridge.router.beacon``) goes to that
system's handler and nowhere else.

Signing is per link (``bridge.router.signer``): an endpoint with a key (``key=FILE``) has its
parser verify everything it sends (unsigned, MAVLink 1, wrong key or replayed: dropped there
and counted, ``LinkStatsSnapshot.signature_refused``) and gets every frame signed again with
its key; the vehicle link, when the pilot signs it (``vehicle_key``), gets the endpoints' and
the beacon's frames signed with the vehicle's key, on a link id of their own
(``VEHICLE_LINK_ID``: the pilot's stream keeps its timestamps). An unsigned link gets frames as
they came, so an unsigned ground station weakens neither the vehicle link nor a signed one.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections import Counter
from collections.abc import Callable, Iterable
from typing import Any, Protocol

from bridge.router.endpoint import EndpointSpec
from bridge.router.routing import Routes, target_of
from bridge.router.safety import moves_vehicle, requested_mode
from bridge.router.signer import FrameSigner
from bridge.station.events import VehicleMessage
from bridge.station.mavlink_parser import MavlinkParser
from bridge.station.station import Station

#: A refusal is told to the guard at most this often per endpoint (all are counted).
REFUSAL_TOLD_S = 1.0
#: The signing link id of the router's frames to the vehicle (the pilot signs on link 0).
VEHICLE_LINK_ID = 1


class MissionGuard(Protocol):
    """What the router asks of the mission (``bridge.router.pilot_guard.PilotGuard``)."""

    @property
    def flavor(self) -> str: ...

    def flying(self) -> bool: ...

    def mission_mode(self) -> str: ...

    def taken_over(self, endpoint: str, what: str) -> None: ...

    def refused(self, endpoint: str, what: str) -> None: ...


class Router:
    """Forwards between the vehicle link and the endpoints; ``run()`` until the station stops."""

    def __init__(
        self,
        station: Station,
        vehicle_link: str,
        endpoints: Iterable[EndpointSpec],
        *,
        own: tuple[int, int] = (255, 190),
        guard: MissionGuard | None = None,
        vehicle_key: bytes | None = None,
    ) -> None:
        self.station = station
        self.vehicle_link = vehicle_link
        self.endpoints = {e.name: e for e in endpoints}
        self.guard = guard
        self.routes = Routes(vehicle_link, own)
        #: What happened to messages, by (link, what): ``to``, ``from``, ``readonly``,
        #: ``refused``, ``filtered``, ``unsent``, ``no_route``.
        self.counts: Counter[tuple[str, str]] = Counter()
        self._told: dict[str, float] = {}
        self._sub = station.subscribe(
            "router", maxsize=8192, kinds=[VehicleMessage],
            links=[vehicle_link, *self.endpoints],
        )  # fmt: skip
        self._task: asyncio.Task[None] | None = None
        self._served: dict[int, Callable[[Any, float], None]] = {}
        self._signers: dict[str, FrameSigner] = {}
        if vehicle_key is not None:
            self._signers[vehicle_link] = FrameSigner(vehicle_key, VEHICLE_LINK_ID)
        for e in self.endpoints.values():
            if e.signing_key is not None:
                self._signers[e.name] = FrameSigner(e.signing_key)
                parser = station.decoder(e.name)
                assert isinstance(parser, MavlinkParser)
                parser.require_signing(e.signing_key)
        #: The links whose frames the router signs (the vehicle's when ``vehicle_key``).
        self.signed_links = frozenset(self._signers)

    async def run(self) -> None:
        """Route every vehicle message of the subscription until it ends."""
        while True:
            try:
                first = await self._sub.get()
            except StopAsyncIteration:
                return
            for event in (first, *self._sub.drain()):
                if isinstance(event, VehicleMessage):
                    self.route(event)

    def start(self) -> None:
        """Run on the current loop (``stop`` ends it)."""
        self._task = asyncio.get_running_loop().create_task(self.run(), name="router")

    async def stop(self) -> None:
        self._sub.close()
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
            self._task = None

    # --- routing ---------------------------------------------------------------------------

    def route(self, event: VehicleMessage) -> None:
        """One message from the vehicle link or an endpoint, to where it goes."""
        msg, link = event.msg, event.link
        source = (int(msg.get_srcSystem()), int(msg.get_srcComponent()))
        self.routes.heard(link, source)
        if link == self.vehicle_link:
            self._out(link, msg, source, event.t)
            return
        self.counts[link, "from"] += 1
        spec = self.endpoints[link]
        what = moves_vehicle(msg)
        if spec.readonly:
            self._refuse(spec, "readonly", what)
            return
        served = self._served.get(target_of(msg)[0])
        if served is not None:  # for a system of deckhand's own (the platform): only there
            self.counts[link, "to_served"] += 1
            served(msg, event.t)
            return
        flying = self.guard is not None and self.guard.flying()
        if what is not None and flying and not spec.control:
            self._refuse(spec, "refused", what)
            return
        if self.routes.accepts(self.vehicle_link, source, target_of(msg)):
            self._to_vehicle(link, msg)
        self._out(link, msg, source, event.t)
        if what is not None and flying and self.guard is not None:
            self._watch_mode(spec, msg, what, self.guard)

    def serve(self, system_id: int, handler: Callable[[Any, float], None]) -> None:
        """Give ``handler`` what endpoints address to ``system_id`` (a system of deckhand's
        own, the platform's: ``bridge.router.beacon``), instead of routing it; read-only
        endpoints stay refused."""
        if not 0 < system_id < 256:
            raise ValueError(f"system id must be 1..255, not {system_id}")
        self._served[system_id] = handler

    def originate(self, msg: Any, t: float, *, to_vehicle: bool = False) -> None:
        """A message of deckhand's own (packed: the platform beacon's) to every endpoint that
        accepts it, and to the vehicle link when asked."""
        source = (int(msg.get_srcSystem()), int(msg.get_srcComponent()))
        self._out("", msg, source, t)
        if to_vehicle:
            self._to_vehicle("beacon", msg)

    def _out(self, origin: str, msg: Any, source: tuple[int, int], t: float) -> None:
        """To every endpoint but ``origin`` that accepts the message."""
        target = target_of(msg)
        kind = msg.get_type()
        data = msg.get_msgbuf()
        sent = False
        for name, spec in self.endpoints.items():
            if name == origin or not self.routes.accepts(name, source, target):
                continue
            if spec.types is not None and kind not in spec.types:
                self.counts[name, "filtered"] += 1
                continue
            frame = self._framed(name, data)
            if frame is None:
                continue
            if self.station.forward(name, frame, t):
                self.counts[name, "to"] += 1
                sent = True
            else:
                self.counts[name, "unsent"] += 1
        if not sent and target[0] > 0 and origin == self.vehicle_link:
            self.counts[origin, "no_route"] += 1

    def _framed(self, link: str, data: bytes) -> bytes | None:
        """The frame as ``link`` takes it: signed with its key, or as it came."""
        signer = self._signers.get(link)
        if signer is None:
            return bytes(data)
        frame = signer.sign(bytes(data))
        if frame is None:
            self.counts[link, "unsignable"] += 1
        return frame

    def _to_vehicle(self, origin: str, msg: Any) -> None:
        frame = self._framed(self.vehicle_link, msg.get_msgbuf())
        if frame is not None and self.station.send(self.vehicle_link, frame):
            self.counts[origin, "to_vehicle"] += 1
        else:
            self.counts[origin, "unsent_vehicle"] += 1

    def _refuse(self, spec: EndpointSpec, why: str, what: str | None) -> None:
        """Dropped and counted; a command that would have moved the helicopter is told."""
        self.counts[spec.name, why] += 1
        self.station.refused(spec.name)
        if self.guard is None or what is None:
            return
        now = self.station.now()
        if now - self._told.get(spec.name, float("-inf")) < REFUSAL_TOLD_S:
            return
        self._told[spec.name] = now
        reason = "read-only endpoint" if why == "readonly" else "the mission flies"
        self.guard.refused(spec.name, f"{what} dropped ({reason})")

    def _watch_mode(self, spec: EndpointSpec, msg: Any, what: str, guard: MissionGuard) -> None:
        """A control endpoint's mode change that leaves the mission's mode: a take-over."""
        mode = requested_mode(msg, guard.flavor)
        if mode is not None and mode != guard.mission_mode():
            guard.taken_over(spec.name, f"{what}: mode {mode}")
