"""A mission flying in the demo (virtual clock) fed hostile input, and what the pilot sent.

``run_hostile(injections)`` flies the demo to its first leg, then hands each ``Injection`` to
the station with ``station.feed`` (as if it had arrived on the platform or the vehicle link,
beside the simulators' genuine traffic), waits ``settle_s`` and returns an ``Outcome``: every
set-point the pilot put on the vehicle link (parsed from the outgoing bytes the station
publishes) checked to be finite and inside the geofence around the mission's take-off point,
the heartbeats sent meanwhile, and the alarms. ``check(outcome)`` asserts the properties.
A component of the demo that raises makes ``run_hostile`` raise.

Shared by tests/integration/test_hostile_inputs.py (hypothesis) and the atheris harness
tests/fuzz/fuzz_station.py; ``platform_frame`` builds CRC-valid frames with any payload.
"""

from __future__ import annotations

import asyncio
import math
import struct
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from demo_helpers import run_virtual, wait_for
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from bridge.guidance.gates import FENCE_SLACK_M
from bridge.mission import Record
from bridge.mission.phases import LEG_PHASES
from bridge.station.station import RawChunk
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions
from protocol.crc import crc16_ccitt_false
from protocol.geodesy import local_offset

SETPOINT = "SET_POSITION_TARGET_GLOBAL_INT"
#: Metres a set-point on the wire may sit past the fence (the wire rounds to 1e-7 degrees).
WIRE_SLACK_M = FENCE_SLACK_M + 0.05


def platform_frame(msg_id: int, payload: bytes, seq: int = 0) -> bytes:
    """A platform-link envelope with a valid CRC around any payload."""
    body = bytes((msg_id & 0xFF, seq & 0xFF, len(payload) & 0xFF)) + payload
    return b"\xeb\x90" + body + struct.pack("<H", crc16_ccitt_false(body))


#: What to feed: bytes, or a function of the running demo that makes them then.
Data = bytes | Callable[[DemoContext], bytes]


@dataclass(frozen=True, slots=True)
class Injection:
    """Bytes fed on ``link`` ("platform" or "vehicle") ``delay_s`` after the one before."""

    delay_s: float
    link: str
    data: Data


@dataclass(slots=True)
class Outcome:
    setpoints: int = 0
    bad_setpoints: list[str] = field(default_factory=list)
    feed_errors: list[str] = field(default_factory=list)
    records: list[Record] = field(default_factory=list)
    window_s: float = 0.0
    heartbeats: int = 0
    started: bool = False

    def alarms(self, name: str) -> list[str]:
        return [r.detail for r in self.records if r.kind == "alarm" and r.name == name]


def setpoint_problem(msg: Any, home: Any, radius_m: float, height_m: float) -> str:
    """Why a SET_POSITION_TARGET_GLOBAL_INT off the wire is bad ("" when it is fine)."""
    values = (msg.lat_int, msg.lon_int, msg.alt, msg.vx, msg.vy, msg.vz, msg.yaw)
    if not all(math.isfinite(v) for v in values):
        return f"not finite: {values}"
    if home is None:
        return ""
    dn, de = local_offset(home.lat_deg, home.lon_deg, msg.lat_int / 1e7, msg.lon_int / 1e7)
    if math.hypot(dn, de) > radius_m + WIRE_SLACK_M:
        return f"{math.hypot(dn, de):.2f} m from take-off"
    if msg.alt - home.alt_m > height_m + WIRE_SLACK_M:
        return f"{msg.alt - home.alt_m:.2f} m above take-off"
    if msg.alt - home.alt_m < -height_m - WIRE_SLACK_M:  # the guard's floor
        return f"{home.alt_m - msg.alt:.2f} m below take-off"
    return ""


async def _watch(ctx: DemoContext, out: Outcome) -> None:
    """Check every set-point the station sends on the vehicle link."""
    pilot = ctx.system.pilot
    cfg = pilot.mission.cfg
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    sub = ctx.system.station.subscribe("hostile watch", maxsize=100_000, kinds=[RawChunk],
                                       links=["vehicle"], drop="newest")  # fmt: skip
    async for chunk in sub:
        assert isinstance(chunk, RawChunk)
        if not chunk.outgoing:
            continue
        for msg in parser.parse_buffer(chunk.data) or []:
            if msg.get_type() != SETPOINT:
                continue
            out.setpoints += 1
            problem = setpoint_problem(msg, pilot.mission.home, cfg.fence_radius_m,
                                       cfg.fence_height_m)  # fmt: skip
            if problem:
                out.bad_setpoints.append(problem)


def _feed(ctx: DemoContext, item: Injection, out: Outcome) -> None:
    data = item.data if isinstance(item.data, bytes) else item.data(ctx)
    try:
        ctx.system.station.feed(item.link, data)
    except Exception as exc:  # the property: nothing raises; kept to be asserted on
        out.feed_errors.append(f"{type(exc).__name__}: {exc}")


def run_hostile(
    injections: Sequence[Injection], settle_s: float = 2.0, options: DemoOptions | None = None
) -> Outcome:
    """Fly to the first leg, feed the injections, wait ``settle_s``; what came of it."""
    out = Outcome()
    done: dict[str, bool] = {}

    async def script(ctx: DemoContext) -> None:
        watch = asyncio.create_task(_watch(ctx, out))
        pilot, loop = ctx.system.pilot, asyncio.get_running_loop()
        pilot.add_listener(out.records.append)
        try:
            await wait_for(ctx, lambda: pilot.mission.phase in LEG_PHASES, 120)
            out.started = True
            t0, beats = loop.time(), pilot.sent.get("HEARTBEAT", 0)
            for item in injections:
                await asyncio.sleep(item.delay_s)
                _feed(ctx, item, out)
            await asyncio.sleep(settle_s)
            out.window_s = loop.time() - t0
            out.heartbeats = pilot.sent.get("HEARTBEAT", 0) - beats
            await asyncio.sleep(0.05)  # the last outgoing chunks reach the watch
        finally:
            done["yes"] = True
            watch.cancel()

    run_virtual(options or DemoOptions(), DemoRun(script=script, until=lambda c: "yes" in done))
    return out


def check(out: Outcome) -> None:
    """Nothing raised, every set-point was finite and inside the fence, the heartbeat went on."""
    assert out.started, "the mission never reached its first leg"
    assert not out.feed_errors, out.feed_errors
    assert not out.bad_setpoints, out.bad_setpoints[:5]
    assert out.heartbeats >= math.floor(out.window_s) - 1, (out.heartbeats, out.window_s)
