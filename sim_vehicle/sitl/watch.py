"""A second ground station that only listens: a vehicle's telemetry recorded in a thread.

``Watch(url)`` connects to a MAVLink port of the vehicle (``tcp:HOST:PORT``, the SITL's
SERIAL1; or ``udpin:HOST:PORT``, where a ``deckhand sim heli --mavlink udpout:...`` sends),
as system 250, asks for the position (10 Hz) and EXTRA1 (50 Hz: ATTITUDE and SIMSTATE, the
simulator's true position) streams, and keeps every message of ``KEPT`` in arrival order with
its arrival time (``time.monotonic``). It never commands the vehicle, and it asks again every
5 s (a vehicle may boot late; the sim heli's streams are re-phased together). ``latest(type)``
is the newest message of a type, ``wait_for(predicate, timeout_s)`` waits on it.
"""

from __future__ import annotations

import contextlib
import select
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

KEPT = frozenset(
    {"ATTITUDE", "SIMSTATE", "GLOBAL_POSITION_INT", "HEARTBEAT", "STATUSTEXT", "SERVO_OUTPUT_RAW"}
)
#: What a SITL port is asked for (ArduPilot's streams are per link, so the bridge's are not
#: touched). ``deckhand sim heli`` has one set of streams for all its links: ask it only for
#: EXTRA1 (``ONLY_TRUTH``), the bridge's GLOBAL_POSITION_INT reaching every link anyway.
STREAMS = (
    (mavlink.MAV_DATA_STREAM_POSITION, 10),
    (mavlink.MAV_DATA_STREAM_EXTRA1, 50),
    (mavlink.MAV_DATA_STREAM_RC_CHANNELS, 10),
)
ONLY_TRUTH = ((mavlink.MAV_DATA_STREAM_EXTRA1, 50),)
VEHICLE_SYSID = 1
OUR_SYSID, OUR_COMPID = 250, 190


class Watch:
    """The vehicle's telemetry on one port, recorded until ``close``."""

    def __init__(
        self, url: str, streams: tuple[tuple[int, int], ...] = STREAMS,
        connect_timeout_s: float = 30.0,
    ) -> None:  # fmt: skip
        self._streams = streams
        kind, host, port = url.split(":")
        self._udp = kind == "udpin"
        if self._udp:
            self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self._sock.bind((host, int(port)))
            self._peer: tuple[str, int] | None = None
        else:
            self._sock = socket.create_connection((host, int(port)), timeout=connect_timeout_s)
        self._mav = mavlink.MAVLink(None, OUR_SYSID, OUR_COMPID)
        self._mav.robust_parsing = True
        self.heard: list[tuple[float, str, Any]] = []
        self._latest: dict[str, Any] = {}
        self._cond = threading.Condition()
        self._stop = False
        self._asked_at = 0.0
        self._thread = threading.Thread(target=self._run, name="watch", daemon=True)
        self._thread.start()

    def latest(self, kind: str) -> Any:
        with self._cond:
            return self._latest.get(kind)

    def wait_for(self, predicate: Callable[[Watch], bool], timeout_s: float) -> bool:
        """Until ``predicate(self)`` holds (re-checked on every message); False on timeout."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not predicate(self):
                left = deadline - time.monotonic()
                if left <= 0 or self._stop:
                    return False
                self._cond.wait(min(left, 0.5))
        return True

    def close(self) -> list[tuple[float, str, Any]]:
        """Stop listening; everything heard."""
        self._stop = True
        self._thread.join(timeout=5)
        with contextlib.suppress(OSError):
            self._sock.close()
        return self.heard

    # --- the thread ---------------------------------------------------------------------------

    def _run(self) -> None:
        while not self._stop:
            now = time.monotonic()
            if now - self._asked_at > 5.0:  # again and again: a vehicle may boot late
                self._ask()
                self._asked_at = now
            ready, _, _ = select.select([self._sock], [], [], 0.2)
            if not ready:
                continue
            try:
                data, peer = self._sock.recvfrom(65536)
            except OSError:
                return
            if self._udp:
                self._peer = peer
            elif not data:
                return
            self._take(time.monotonic(), data)

    def _take(self, now: float, data: bytes) -> None:
        msgs = self._mav.parse_buffer(data) or []
        with self._cond:
            for m in msgs:
                kind = m.get_type()
                if kind not in KEPT or m.get_srcSystem() != VEHICLE_SYSID:
                    continue
                self.heard.append((now, kind, m))
                self._latest[kind] = m
            self._cond.notify_all()

    def _ask(self) -> None:
        """The streams, addressed to the vehicle (no HEARTBEAT of ours: ArduPilot would route
        it to the bridge's port, where a second ground station is foreign traffic)."""
        out = b"".join(
            self._mav.request_data_stream_encode(VEHICLE_SYSID, 1, sid, hz, 1).pack(self._mav)
            for sid, hz in self._streams
        )
        with contextlib.suppress(OSError):
            if not self._udp:
                self._sock.sendall(out)
            elif self._peer is not None:
                self._sock.sendto(out, self._peer)
