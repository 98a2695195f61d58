"""Test data: platform messages and real pymavlink messages, as a link would deliver them."""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol import Status, Targets

LAT0, LON0 = 32.0355716666667, 118.814568333333


def targets(k: int) -> Targets:
    lat = LAT0 + k * 1e-7
    pts = tuple((lat + i * 1.1e-5, LON0 - i * 2.3e-6) for i in range(8))
    return Targets(pts, 1.5, -0.25, ((k * 0.37) % 360.0) - 180.0, k % 256)


def status(k: int) -> Status:
    hdop = None if k % 5 == 0 else 0.9
    return Status(LAT0, LON0, 12.5, LAT0 - 1e-4, LON0, 1000 * k, 6, 17, hdop, 3, 4, k % 256)


def mav() -> Any:
    return mavlink.MAVLink(None, srcSystem=1, srcComponent=1)


def mav_bytes(conn: Any, k: int) -> bytes:
    """One of HEARTBEAT / GLOBAL_POSITION_INT / ATTITUDE, packed as the helicopter sends it."""
    kind = k % 3
    if kind == 0:
        msg = conn.heartbeat_encode(4, 3, 81, 4, 4)
    elif kind == 1:
        msg = conn.global_position_int_encode(
            10 * k, 320355716, 1188145683, 25000, 5000, 150, -25, -10, 9000 if k % 2 else 65535
        )
    else:
        msg = conn.attitude_encode(10 * k, 0.01, -0.02, math.pi / 4, 0.1, 0.2, float("nan"))
    return bytes(msg.pack(conn))


def parse(data: bytes) -> list[Any]:
    return mavlink.MAVLink(None).parse_buffer(data) or []
