"""The platform as a MAVLink vehicle: a ground station on an endpoint sees system 17, a
GROUND_ROVER, moving at the platform's speed, a position per TARGETS frame (virtual clock)."""

from __future__ import annotations

import asyncio
import itertools
import math
import socket
from typing import Any

from demo_helpers import gpi_apart_m, gpi_speed_m_s, run_virtual, wait_for
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions

M = mavlink


def test_the_platform_beacon_moves_at_the_platformsgpi_speed_m_s() -> None:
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
        await wait_for(ctx, lambda: bool(positions()) and gpi_speed_m_s(positions()[-1][1]) > 2.95)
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
    path_m = sum(gpi_apart_m(a, b) for (_, a), (_, b) in itertools.pairwise(pos))
    speed = path_m / ((pos[-1][1].time_boot_ms - pos[0][1].time_boot_ms) / 1000)
    assert abs(speed - 3.0) < 0.15, speed  # the path, at the platform's speed
    assert abs(gpi_speed_m_s(pos[-1][1]) - 3.0) < 0.15
    rate = (len(pos) - 1) / (pos[-1][0] - pos[0][0])
    assert 18.0 < rate < 21.0, rate  # the TARGETS rate, 20 Hz


def test_a_ground_station_downloads_the_moving_platforms_points() -> None:
    """The rally set (the eight bucket points) by the mission protocol from system 17 while the
    platform drives at 3 m/s, and the named values once a second, through an endpoint."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setblocking(False)
    got: list[tuple[float, Any]] = []  # (loop time, message) from system 17
    deckhand: list[Any] = []  # where the endpoint's datagrams come from
    gcs = M.MAVLink(None, 255, 190)

    async def listen() -> None:
        loop = asyncio.get_running_loop()
        reader = M.MAVLink(None)
        reader.robust_parsing = True
        while True:
            data, addr = await loop.sock_recvfrom(sock, 4096)
            deckhand[:] = [addr]
            got.extend(
                (loop.time(), m) for m in reader.parse_buffer(data) or []
                if m.get_type() != "BAD_DATA" and m.get_srcSystem() == 17
            )  # fmt: skip

    def send(msg: Any) -> None:
        sock.sendto(msg.pack(gcs), deckhand[0])
        gcs.seq = (gcs.seq + 1) % 256

    def last(name: str, seq: int | None = None) -> Any:
        found = [m for _, m in got if m.get_type() == name and (seq is None or m.seq == seq)]
        return found[-1] if found else None

    items: list[Any] = []
    window: list[float] = []

    async def script(ctx: DemoContext) -> None:
        task = asyncio.create_task(listen())
        gpi = "GLOBAL_POSITION_INT"
        await wait_for(ctx, lambda: last(gpi) is not None and gpi_speed_m_s(last(gpi)) > 2.95)
        window.append(asyncio.get_running_loop().time())
        send(gcs.mission_request_list_encode(17, 1, M.MAV_MISSION_TYPE_RALLY))
        await wait_for(ctx, lambda: last("MISSION_COUNT") is not None)
        items.append(last("GLOBAL_POSITION_INT"))  # the antenna as the download starts
        for seq in range(last("MISSION_COUNT").count):
            send(gcs.mission_request_int_encode(17, 1, seq, M.MAV_MISSION_TYPE_RALLY))
            await wait_for(ctx, lambda s=seq: last("MISSION_ITEM_INT", s) is not None)
            items.append(last("MISSION_ITEM_INT", seq))
        send(gcs.mission_ack_encode(17, 1, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_RALLY))
        await asyncio.sleep(10.0)  # ten seconds of the platform's named values (loop time)
        window.append(asyncio.get_running_loop().time())
        task.cancel()

    options = DemoOptions(
        out=(f"udpout:127.0.0.1:{sock.getsockname()[1]}?name=gcs",), speed_m_s=3.0
    )
    run_virtual(options, DemoRun(script=script, autostart=False, duration_s=120))
    sock.close()
    antenna, points = items[0], items[1:]
    assert len(points) == 8 and {p.command for p in points} == {M.MAV_CMD_NAV_RALLY_POINT}
    ll = [(p.x / 1e7, p.y / 1e7) for p in points]
    for i in range(4):  # one snapshot: point i+4 is point i moved straight across the car
        assert abs(_apart(ll[i], ll[i + 4]) - 12.0) < 0.05
    for p in ll:  # around the antenna as it was (6 m to either side of the car)
        assert 5.5 < _apart((antenna.lat / 1e7, antenna.lon / 1e7), p) < 6.7
    named = [(t, m) for t, m in got if m.get_type() == "NAMED_VALUE_FLOAT"]
    pt1 = [m for t, m in named if m.name == "PT1_N" and window[0] <= t <= window[1]]
    assert 9 <= len(pt1) <= 11, len(pt1)  # once a second
    assert {m.name for _, m in named} >= {"PT8_E", "PICK_N", "DROP_E"}


def _apart(a: tuple[float, float], b: tuple[float, float]) -> float:
    north = math.radians(b[0] - a[0]) * 6_378_137.0
    east = math.radians(b[1] - a[1]) * 6_378_137.0 * math.cos(math.radians(b[0]))
    return math.hypot(north, east)
