"""The platform as a MAVLink vehicle: a ground station on an endpoint sees system 17, a
GROUND_ROVER, moving at the platform's speed, a position per TARGETS frame (virtual clock)."""

from __future__ import annotations

import asyncio
import itertools
import math
import socket
from typing import Any

from demo_helpers import run_virtual, wait_for
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions

M = mavlink


def test_the_platform_beacon_moves_at_the_platforms_speed() -> None:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setblocking(False)
    got: list[tuple[float, Any]] = []  # (loop time, message) from system 17

    async def listen() -> None:
        loop = asyncio.get_running_loop()
        reader = M.MAVLink(None)
        reader.robust_parsing = True
        while True:
            data = await loop.sock_recv(sock, 4096)
            got.extend(
                (loop.time(), m) for m in reader.parse_buffer(data) or []
                if m.get_type() != "BAD_DATA" and m.get_srcSystem() == 17
            )  # fmt: skip

    t0 = math.inf

    def positions() -> list[tuple[float, Any]]:
        return [(t, m) for t, m in got if m.get_type() == "GLOBAL_POSITION_INT"]

    async def script(ctx: DemoContext) -> None:
        task = asyncio.create_task(listen())
        await wait_for(ctx, lambda: bool(positions()) and _speed(positions()[-1][1]) > 2.95)
        nonlocal t0
        t0 = positions()[-1][0]  # the platform at its speed (it starts from rest)
        await wait_for(ctx, lambda: positions()[-1][0] - t0 >= 10.0)
        task.cancel()

    options = DemoOptions(
        out=(f"udpout:127.0.0.1:{sock.getsockname()[1]}?name=gcs",), speed_m_s=3.0
    )
    until = DemoRun(script=script, autostart=False, duration_s=120)
    run_virtual(options, until)
    sock.close()
    beats = [m for _, m in got if m.get_type() == "HEARTBEAT"]
    assert beats and all(b.type == M.MAV_TYPE_GROUND_ROVER for b in beats)
    assert beats[0].autopilot == M.MAV_AUTOPILOT_INVALID  # no ground station takes it to fly
    pos = [(t, m) for t, m in positions() if t >= t0]
    path_m = sum(_metres(a, b) for (_, a), (_, b) in itertools.pairwise(pos))
    speed = path_m / ((pos[-1][1].time_boot_ms - pos[0][1].time_boot_ms) / 1000)
    assert abs(speed - 3.0) < 0.15, speed  # the path, at the platform's speed
    assert abs(_speed(pos[-1][1]) - 3.0) < 0.15
    rate = (len(pos) - 1) / (pos[-1][0] - pos[0][0])
    assert 18.0 < rate < 21.0, rate  # the TARGETS rate, 20 Hz


def _metres(a: Any, b: Any) -> float:
    north = math.radians((b.lat - a.lat) / 1e7) * 6_378_137.0
    east = math.radians((b.lon - a.lon) / 1e7) * 6_378_137.0 * math.cos(math.radians(b.lat / 1e7))
    return math.hypot(north, east)


def _speed(m: Any) -> float:
    return math.hypot(m.vx, m.vy) / 100
