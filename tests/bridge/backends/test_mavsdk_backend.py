"""The MAVSDK backend flies the simulator's px4 flavour: the mission's commands in, events out.

MAVSDK runs in real time, so the simulator runs in a subprocess at a modest speed-up with a
short GPS start-up, spool-up and a quicker landing. Arm, take off to 10 m, offboard, a moving
set-point followed, offboard loss when the set-points stop, land.
"""

from __future__ import annotations

import asyncio
import math
import socket
from collections.abc import Callable
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.backends import (
    ArmedEvent,
    BackendError,
    BackendEvent,
    CommandDone,
    CommandFailed,
    HealthEvent,
    HomeEvent,
    ModeEvent,
    OffboardLost,
    PositionEvent,
)
from bridge.backends.mavsdk_backend import MavsdkBackend
from bridge.guidance.setpoint import SetPoint
from bridge.mission.commands import Arm, Land, MotorInterlock, SendSetPoint, SetMode, Takeoff
from protocol.geodesy import flat_earth_offset, flat_earth_point

HOME = (32.0356, 118.8146, 10.0)
SPEED_M_S = 1.5


class Log:
    """Every event the backend reports, and a way to wait for one."""

    def __init__(self, backend: MavsdkBackend) -> None:
        self.events: list[BackendEvent] = []
        self._changed = asyncio.Event()
        self.task = asyncio.get_running_loop().create_task(self._pump(backend))

    async def _pump(self, backend: MavsdkBackend) -> None:
        async for event in backend.events():
            self.events.append(event)
            self._changed.set()

    async def wait(
        self, cond: Callable[[BackendEvent], bool], timeout_s: float, start: int = 0
    ) -> Any:
        async def scan() -> BackendEvent:
            i = start
            while True:
                while i < len(self.events):
                    if cond(self.events[i]):
                        return self.events[i]
                    i += 1
                self._changed.clear()
                await self._changed.wait()

        return await asyncio.wait_for(scan(), timeout_s)


def moving(t0: float, now: float) -> SetPoint:
    """A point going east from 4 m north of home at 1.5 m/s, 10 m up."""
    east = SPEED_M_S * (now - t0)
    lat, lon = flat_earth_point(HOME[0], HOME[1], 4.0, east)
    return SetPoint(now, lat, lon, HOME[2] + 10.0, 0.0, SPEED_M_S, 0.0, 90.0)


async def arm(backend: MavsdkBackend, log: Log) -> None:
    """PX4 refuses to arm while its estimator settles: ask again until it accepts."""
    for _ in range(30):
        mark = len(log.events)
        await backend.execute(Arm())
        done = await log.wait(lambda e: isinstance(e, CommandDone | CommandFailed), 10, mark)
        if isinstance(done, CommandDone):
            return
        await asyncio.sleep(0.5)
    raise AssertionError("PX4 never armed")


async def stream(backend: MavsdkBackend, log: Log, seconds: float) -> SetPoint:
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    sp = moving(t0, t0)
    await backend.execute(SendSetPoint(sp))
    await backend.execute(SetMode("guided"))
    await log.wait(lambda e: isinstance(e, ModeEvent) and e.mode == "OFFBOARD", 10)
    while loop.time() - t0 < seconds:
        sp = moving(t0, loop.time())
        await backend.execute(SendSetPoint(sp))
        await asyncio.sleep(0.05)  # the platform's 20 Hz
    return sp


async def test_mavsdk_backend_flies_px4(sim_heli: Any, udp_port: int) -> None:
    sim_heli(
        "--flavor", "px4", "--mavlink", f"udpout:127.0.0.1:{udp_port}", "--speedup", "2",
        "--home", ",".join(map(str, HOME)), "--param", "SIM_GPS_DELAY=2",
        "--param", "COM_SPOOLUP_TIME=2", "--param", "MPC_LAND_SPEED=2",
    )  # fmt: skip
    backend = MavsdkBackend()
    await backend.connect(f"udpin://127.0.0.1:{udp_port}", timeout_s=20)
    log = Log(backend)
    try:
        home = await log.wait(lambda e: isinstance(e, HomeEvent), 20)
        assert abs(home.lat_deg - HOME[0]) < 1e-6 and abs(home.alt_m - HOME[2]) < 0.1
        await log.wait(lambda e: isinstance(e, HealthEvent) and e.global_position_ok, 20)
        mark = len(log.events)
        await backend.execute(MotorInterlock(True))
        refused = await log.wait(lambda e: isinstance(e, CommandFailed), 5, mark)
        assert "interlock" in refused.reason

        await arm(backend, log)
        await log.wait(lambda e: isinstance(e, ArmedEvent) and e.armed, 10)
        await backend.execute(Takeoff(alt_m=10.0, alt_amsl_m=HOME[2] + 10.0))
        top = await log.wait(lambda e: isinstance(e, PositionEvent) and e.rel_alt_m > 9.5, 40)
        assert top.rel_alt_m < 11.0

        last = await stream(backend, log, seconds=12.0)
        p = backend.pump.position
        assert p is not None
        n, e = flat_earth_offset(last.lat_deg, last.lon_deg, p.lat_deg, p.lon_deg)
        assert math.hypot(n, e) < 1.0, (n, e)  # the moving set-point is followed
        assert flat_earth_offset(HOME[0], HOME[1], p.lat_deg, p.lon_deg)[1] > 12.0
        assert abs(p.rel_alt_m - 10.0) < 0.5

        mark = len(log.events)  # the mission goes quiet: offboard must not fly a stale point
        lost = await log.wait(lambda e: isinstance(e, OffboardLost), 5, mark)
        assert "set-points stopped" in lost.reason
        held = await log.wait(lambda e: isinstance(e, ModeEvent), 10, mark)
        assert held.mode != "OFFBOARD"

        mark = len(log.events)
        await backend.execute(Land())
        await log.wait(lambda e: isinstance(e, ArmedEvent) and not e.armed, 40, mark)
        p = backend.pump.position
        assert p is not None and p.rel_alt_m < 0.3
        assert not [x for x in log.events if isinstance(x, OffboardLost)][1:]  # lost once
    finally:
        log.task.cancel()
        await backend.close()


async def test_mode_changed_by_another_station_is_offboard_loss(
    sim_heli: Any, udp_port: int
) -> None:
    """A second ground station switches the vehicle to hold while offboard: loss, said once."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        other_port = probe.getsockname()[1]
    sim_heli(
        "--flavor", "px4", "--mavlink", f"udpout:127.0.0.1:{udp_port}",
        "--mavlink", f"udp:127.0.0.1:{other_port}", "--speedup", "2",
        "--home", ",".join(map(str, HOME)), "--param", "SIM_GPS_DELAY=2",
        "--param", "COM_SPOOLUP_TIME=2",
    )  # fmt: skip
    backend = MavsdkBackend()
    await backend.connect(f"udpin://127.0.0.1:{udp_port}", timeout_s=20)
    log = Log(backend)
    loop = asyncio.get_running_loop()
    feeder: asyncio.Task[None] | None = None
    try:
        await log.wait(lambda e: isinstance(e, HomeEvent), 20)
        await log.wait(lambda e: isinstance(e, HealthEvent) and e.global_position_ok, 20)
        await arm(backend, log)
        await backend.execute(Takeoff(alt_m=6.0, alt_amsl_m=HOME[2] + 6.0))
        await log.wait(lambda e: isinstance(e, PositionEvent) and e.rel_alt_m > 5.5, 40)
        hover = SetPoint(loop.time(), HOME[0], HOME[1], HOME[2] + 6.0)
        await backend.execute(SendSetPoint(hover))
        await backend.execute(SetMode("guided"))
        await log.wait(lambda e: isinstance(e, ModeEvent) and e.mode == "OFFBOARD", 10)

        async def feed() -> None:
            while True:
                await backend.execute(SendSetPoint(hover))
                await asyncio.sleep(0.05)

        feeder = loop.create_task(feed())
        mark = len(log.events)
        gcs = mavlink.MAVLink(None, 254, 190)
        msg = gcs.command_long_encode(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 4, 3, 0, 0, 0, 0)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.sendto(msg.pack(gcs), ("127.0.0.1", other_port))
        lost = await log.wait(lambda e: isinstance(e, OffboardLost), 10, mark)
        assert lost.reason == "flight mode changed to HOLD"
        feeder.cancel()
        await asyncio.sleep(1.0)  # the set-points stop too: no second loss for an ended mode
        assert len([e for e in log.events if isinstance(e, OffboardLost)]) == 1
        await backend.execute(Land())
    finally:
        if feeder is not None:
            feeder.cancel()
        log.task.cancel()
        await backend.close()


def test_signing_key_refused_in_one_line() -> None:
    with pytest.raises(BackendError, match="no MAVLink signing"):
        MavsdkBackend(signing_key=bytes(32))
