"""MAVSDK (the native v4 binding) flies the px4 flavour: telemetry, arm, take-off, offboard.

MAVSDK runs in real time, so the simulator runs at a modest speed-up in a subprocess, with a
short GPS start-up and spool-up so the test stays quick.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator, Callable
from typing import Any, TypeVar

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync, PositionNedYaw
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

HOME = (32.0356, 118.8146, 10.0)
T = TypeVar("T")


async def first(stream: AsyncIterator[T], cond: Callable[[T], bool], timeout_s: float) -> T:
    async def scan() -> T:
        async for item in stream:
            if cond(item):
                return item
        raise AssertionError("stream ended")

    return await asyncio.wait_for(scan(), timeout_s)


async def test_mavsdk_flies_the_px4_flavour(sim_heli: Any, udp_port: int) -> None:
    sim_heli(
        "--flavor", "px4", "--mavlink", f"udpout:127.0.0.1:{udp_port}", "--speedup", "2",
        "--home", ",".join(map(str, HOME)),
        "--param", "SIM_GPS_DELAY=2", "--param", "COM_SPOOLUP_TIME=2",
    )  # fmt: skip
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(f"udpin://127.0.0.1:{udp_port}")
        system = await mavsdk.first_autopilot(timeout_s=20.0)
        assert system is not None
        telemetry, action = TelemetryAsync(system), ActionAsync(system)
        pos = await first(telemetry.subscribe_position(), lambda p: p.latitude_deg != 0.0, 20)
        assert abs(pos.latitude_deg - HOME[0]) < 1e-5 and abs(pos.longitude_deg - HOME[1]) < 1e-5
        await first(telemetry.subscribe_health(), lambda h: h.is_global_position_ok, 20)

        await action.set_takeoff_altitude(10.0)
        deadline = time.monotonic() + 20
        while True:  # the estimator may still be settling: PX4 refuses to arm until then
            try:
                await action.arm()
                break
            except Exception:
                if time.monotonic() > deadline:
                    raise
                await asyncio.sleep(0.5)
        await action.takeoff()
        top = await first(telemetry.subscribe_position(), lambda p: p.relative_altitude_m > 9.5, 40)
        assert top.relative_altitude_m < 11.0
        await first(telemetry.subscribe_in_air(), lambda a: a, 5)

        offboard = OffboardAsync(system)
        await offboard.set_position_ned(PositionNedYaw(6.0, -4.0, -10.0, 90.0))
        await offboard.start()
        assert await offboard.is_active()
        there = await first(
            telemetry.subscribe_position_velocity_ned(),
            lambda pv: abs(pv.position.north_m - 6.0) < 0.3 and abs(pv.position.east_m + 4.0) < 0.3,
            40,
        )
        assert abs(there.position.down_m + 10.0) < 0.5
        mode = await first(telemetry.subscribe_flight_mode(), lambda m: True, 5)
        assert mode.name == "OFFBOARD"
        await offboard.stop()
