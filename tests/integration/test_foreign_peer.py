"""A stranger spraying the bridge's vehicle port mid-flight: the helicopter gets every set-point.

Before links were pinned, a UDP listener replied to whoever sent last, and random datagrams
cut the set-points reaching the helicopter from 20 Hz to under 1 Hz without an alarm.
"""

from __future__ import annotations

import asyncio
import contextlib
import random
import socket
from typing import Any

import pytest
from demo_helpers import run_virtual, wait_for
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from bridge.mission import Record
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions

pytestmark = pytest.mark.timeout(120)

SETPOINT = "SET_POSITION_TARGET_GLOBAL_INT"
SPRAY_S = 20.0


def _count_setpoints(ctx: DemoContext) -> dict[str, int]:
    """Count the set-points that reach the simulated helicopter (it parses them itself too)."""
    link = ctx.system.heli.links[0]
    inner = link.on_data
    assert inner is not None
    parser = mavlink2.MAVLink(None)
    parser.robust_parsing = True
    got = {"n": 0}

    def counting(data: bytes, now: float) -> None:
        got["n"] += sum(m.get_type() == SETPOINT for m in parser.parse_buffer(data) or [])
        inner(data, now)

    link.on_data = counting
    return got


async def _spray(port: int, sent: dict[str, int], got: dict[str, int]) -> None:
    """Datagrams to the bridge's vehicle port from another address: junk and a heartbeat."""
    rng = random.Random(11)
    fake = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    heartbeat = bytes(fake.heartbeat_encode(3, 3, 0, 0, 4).pack(fake))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        s.setblocking(False)
        while True:
            junk = rng.randbytes(rng.randint(1, 280))
            for data in (junk, heartbeat):
                s.sendto(data, ("127.0.0.1", port))
                sent["n"] += 1
            with contextlib.suppress(BlockingIOError):
                while s.recv(2048):
                    got["n"] += 1
            await asyncio.sleep(0.01)


def test_spraying_the_vehicle_port_neither_thins_nor_steals_the_set_points() -> None:
    records: list[Record] = []
    seen: dict[str, Any] = {}

    async def script(ctx: DemoContext) -> None:
        try:
            await attack(ctx)
        except Exception as exc:
            seen["error"] = repr(exc)
            raise
        finally:
            seen["ended"] = True  # the run ends with the script, even when it fails

    async def attack(ctx: DemoContext) -> None:
        pilot, station = ctx.system.pilot, ctx.system.station
        at_heli = _count_setpoints(ctx)
        before = pilot.sent.get(SETPOINT, 0)
        await wait_for(ctx, lambda: pilot.sent.get(SETPOINT, 0) - before >= 20)
        addr = station.links["vehicle"].local_address
        assert addr is not None
        sprayed, stolen = {"n": 0}, {"n": 0}
        start = pilot.sent.get(SETPOINT, 0)
        spray = asyncio.get_running_loop().create_task(_spray(addr[1], sprayed, stolen))
        await asyncio.sleep(SPRAY_S)
        spray.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await spray
        seen["during"] = pilot.sent.get(SETPOINT, 0) - start
        seen["sprayed"], seen["stolen"] = sprayed["n"], stolen["n"]
        # every datagram sprayed was counted, and everything the pilot sent reached the
        # helicopter (awaited: the last ones may still be in flight)
        await wait_for(ctx, lambda: station.link_stats("vehicle").foreign == sprayed["n"], 10)
        await wait_for(ctx, lambda: at_heli["n"] == pilot.sent.get(SETPOINT, 0) - before, 10)
        seen["at_heli"], seen["sent"] = at_heli["n"], pilot.sent.get(SETPOINT, 0) - before
        seen["foreign"] = station.link_stats("vehicle").foreign

    run_virtual(
        DemoOptions(),
        DemoRun(script=script, until=lambda c: "ended" in seen),
        records,
    )
    assert "error" not in seen, seen
    assert seen["at_heli"] == seen["sent"]
    assert seen["during"] >= 0.9 * 20 * SPRAY_S  # the nominal 20 Hz, kept while sprayed
    assert seen["stolen"] == 0
    assert seen["sprayed"] > 1000 and seen["foreign"] == seen["sprayed"]
    alarms = [r for r in records if r.kind == "alarm" and r.name == "foreign traffic"]
    assert len(alarms) == 1 and "dropped (pinned to 127.0.0.1:" in alarms[0].detail
