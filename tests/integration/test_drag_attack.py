"""The drag attack on the whole system (issue 11), on the virtual clock.

Into the running demo's platform link come well-formed TARGETS frames at 150 Hz, each 0.4 m
further north of the true points than the last, beside the platform's own 20 Hz stream. The
gate must not be walked: one alarm, no descent, the hold, and no set-point further from the
true point than the platform could have moved.
"""

from __future__ import annotations

import asyncio
import math

import pytest
from demo_helpers import names, phase_is, run_virtual, wait_for

from bridge.mission import Record
from gcs.demo.run import DemoContext, DemoRun
from gcs.demo.system import DemoOptions
from protocol.geodesy import local_offset

pytestmark = pytest.mark.timeout(120)

MAX_SPEED = 5.0  # the platform's maximum speed (GuidanceConfig.max_platform_speed_m_s)
PLATFORM_SPEED = 2.2  # the demo platform's 2 m/s, with its speed controller's overshoot
BAND_M = 0.8  # the gate's margin (0.5 m) and the helicopter's tracking of the point


def test_a_drag_attack_beside_the_genuine_stream_ends_in_a_hold() -> None:
    records: list[Record] = []
    seen: dict[str, float] = {}
    samples: list[tuple[float, float]] = []

    async def script(ctx: DemoContext) -> None:
        pilot, system = ctx.system.pilot, ctx.system
        loop = asyncio.get_running_loop()
        await wait_for(ctx, phase_is(ctx, "descend"))
        await asyncio.sleep(1.0)
        began = loop.time()
        seen["began"], seen["at"] = began, len(records)
        shift = 0.0
        while loop.time() - began < 8.0:
            shift += 0.4
            system.spoof_targets(north_m=shift)
            await asyncio.sleep(1 / 150)
            sp, leg = pilot.setpoint, pilot.mission.leg
            if sp is not None and leg is not None:
                lat, lon = system.platform.sim.point_positions()[leg.point - 1]
                d = math.hypot(*local_offset(lat, lon, sp.lat_deg, sp.lon_deg))
                samples.append((loop.time() - began, d))
        seen["phase"] = pilot.mission.phase.value  # type: ignore[assignment]

    run_virtual(DemoOptions(), DemoRun(script=script, until=lambda c: "phase" in seen), records)
    after = records[int(seen["at"]) :]
    states = names(after, "state")
    assert states[0] == "align" and not {"descend", "grab"} & set(states)
    assert seen["phase"] == "hold"  # type: ignore[comparison-overlap]
    assert names(after, "alarm").count("target jump") == 1
    alarms = names(after, "alarm")
    assert alarms.index("targets stale") < alarms.index("targets missing")
    assert len(samples) > 1000
    # never further than the platform could have moved since the attack began...
    assert all(d <= BAND_M + MAX_SPEED * t for t, d in samples)
    # ...and in practice no further than the platform drove away from the held helicopter
    assert all(d <= BAND_M + PLATFORM_SPEED * t for t, d in samples)
